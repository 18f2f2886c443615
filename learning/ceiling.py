"""The expressibility ceiling: the best score any single model of the hypothesis language
reaches on an environment's own labels.

A learner scored on an environment can fall short for two reasons: it did not find the
right model, or no model of its language says what the labels say. The ceiling separates
the two. A case (an object, or an ordered pair for stack and insert) is a vector of group
values: the categories of the tool, for pairs also those of the affected object and the
relations (0 smaller, 1 equal, 2 larger) of the ordinal categories. A model allows a set of
values per group (an unconstrained group allows them all) and accepts a case iff every
group's value is allowed: the model class of :mod:`learning.space` and of the two-role
posterior. The ceiling is the best accuracy (or balanced accuracy) over *all* such
models, fitted to the environment's labels themselves, found exactly by a small
mixed-integer programme (scipy's HiGHS):

- binary ``x[g, v]``: value ``v`` allowed in group ``g``, only for values that occur;
- binary ``u`` per distinct tool object, affected object and relation tuple: that role's
  model accepts it, tied to its values by ``u <= x[g, v]`` for each of its groups and
  ``u >= sum_g x[g, v] - (groups - 1)``;
- for pairs, ``y[p]`` in [0, 1] per case, tied to its three roles the same way (a case
  whose weight is positive needs only the upper bounds, one whose weight is negative only
  the lower one; at the optimum ``y`` is the conjunction, so it need not be integer);
  identical cases are merged and their labels summed, so duplicates with conflicting
  labels count as they are;
- maximise ``sum_p w[p] accepted[p]`` with ``w`` = +1 / -1 per label (accuracy) or
  ``+n_neg`` / ``-n_pos`` (balanced accuracy, scaled to integers).

Factoring by role keeps the branching on the few object-level variables (13 + 13 + at
most 27 for 13 objects), which solves 156 pairs in well under a second where the flat
form over 21 groups takes seconds.

Colour, material and shape have a dozen values each and nearly name single objects, so
on a dozen objects they can fit much of any labelling: the ceiling says what the language
can express on these objects, not what would generalise. Among the optimal models the one
reported does without those nominal categories where an equally good one does (each is
held open in turn and its role's model solved again, the other roles kept), and is then
simplified (groups unconstrained, allowed values dropped, where that costs nothing). The
score never changes: it is one optimal model, not the only one.

A group in which every value of the category occurs must allow one of them: a model never
allows the empty set (that would be "no constraint"). So "no" everywhere is expressible
only where some value is absent or some combination of values never occurs together (a
model that requires it), as for a model a learner brings from another environment.

The ceiling bounds single models. The learner predicts by a weighted vote over its pool,
which can express a disjunction of models, so its accuracy can exceed the ceiling; an
SVM's can too. :func:`pool_ceiling` is the same best score over one
generated pool (every model enumerated): below the ceiling, the demonstrations' hard
constraints left the best model out of the pool.

Examples
--------
"Exactly one of light and small" is no conjunction of allowed values; the best model gets
three of the four objects right:

>>> u = Universe.of({"weight": ["light", "heavy"], "size": ["small", "large"]})
>>> objects = np.array([[0, 0], [0, 1], [1, 0], [1, 1]])
>>> best = ceiling(u, objects, np.array([False, True, True, False]))
>>> best.accuracy, best.confusion
(0.75, Confusion(tp=1, fp=0, tn=2, fn=1))
>>> ceiling(u, objects, np.array([True, False, False, False])).logic("carry")
'weight=light ∧ size=small ⇒ carry'
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from math import prod

import numpy as np
from scipy import sparse
from scipy.optimize import Bounds, LinearConstraint, milp

from learning.errors import InvalidParameter, LearningError, PoolTooLarge, UnknownValue
from learning.metrics import Confusion, confusion
from learning.space import CausalModel, OptionSpace
from learning.universe import RELATIONS, Category, Universe

__all__ = ["OBJECTIVES", "PAIR_ROLES", "POOL_LIMIT", "Ceiling", "ceiling", "ceilings",
           "pool_ceiling", "joint_logic"]

#: What a ceiling maximises.
OBJECTIVES = ("accuracy", "balanced_accuracy")
#: The roles of a two-role model: tool, affected object and their relations.
PAIR_ROLES = ("tool", "affected", "relation")
#: The most models :func:`pool_ceiling` enumerates (a pair pool is tool x affected x
#: relation models).
POOL_LIMIT = 4_000_000

#: A relation's allowed values as the comparison they mean.
_COMPARISONS = {("smaller",): "<", ("equal",): "=", ("larger",): ">",
                ("smaller", "equal"): "≤", ("equal", "larger"): "≥",
                ("smaller", "larger"): "≠"}
assert all(v in RELATIONS for key in _COMPARISONS for v in key)


@dataclass(frozen=True)
class Ceiling:
    """The best model found for one objective, and its confusion on the labelled cases.

    ``models`` holds one :class:`~learning.space.CausalModel` per role (``tool``, or
    ``tool``, ``affected`` and ``relation``); ``searched`` is the number of models of the
    pool enumerated, or ``None`` for the whole language.
    """

    objective: str
    confusion: Confusion
    models: Mapping[str, CausalModel]
    searched: int | None = None

    @property
    def accuracy(self) -> float:
        return self.confusion.accuracy

    @property
    def balanced_accuracy(self) -> float:
        return self.confusion.balanced_accuracy

    def logic(self, affordance: str) -> str:
        """The best model in logic form (pairs: see :func:`joint_logic`)."""
        if tuple(self.models) == ("tool",):
            return self.models["tool"].logic(affordance)
        return joint_logic(self.models, affordance)

    def as_dict(self, affordance: str) -> dict:
        return {**self.confusion.as_dict(), "objective": self.objective,
                "logic": self.logic(affordance), "searched": self.searched,
                "models": {role: dict(m.constraints) for role, m in self.models.items()}}


def joint_logic(models: Mapping[str, CausalModel], affordance: str) -> str:
    """A two-role model in logic form, every term naming its role and relations written as
    comparisons of the two objects' values:
    ``tool.weight=light ∧ affected.concavity=high ∧ tool.size < affected.size ⇒ insert``."""
    terms = []
    for role in PAIR_ROLES:
        for category, values in models[role].constraints.items():
            if role == "relation":
                symbol = _COMPARISONS.get(tuple(values))
                terms.append(f"tool.{category} {symbol} affected.{category}" if symbol else
                             "(" + " ∨ ".join(f"tool.{category} {_COMPARISONS[(v,)]} "
                                              f"affected.{category}" for v in values) + ")")
                continue
            disjunction = " ∨ ".join(f"{role}.{category}={v}" for v in values)
            terms.append(f"({disjunction})" if len(values) > 1 else disjunction)
    return (" ∧ ".join(terms) if terms else "⊤") + f" ⇒ {affordance}"


def _groups(universe: Universe, two_role: bool) -> list[tuple[str, Category]]:
    groups = [("tool", c) for c in universe.categories]
    if two_role:
        groups += [("affected", c) for c in universe.categories]
        groups += [("relation", c) for c in universe.relational().categories]
    return groups


def _cases(universe: Universe, tools: np.ndarray, labels: np.ndarray,
           affected: np.ndarray | None) -> tuple[list[tuple[str, Category]], np.ndarray,
                                                 np.ndarray]:
    """Checked inputs as (groups, group codes ``(n, G)``, labels)."""
    width = len(universe.categories)
    labels = np.asarray(labels)
    if labels.ndim != 1 or len(labels) == 0:
        raise InvalidParameter("a ceiling needs a non-empty vector of labels", field="labels")
    labels = labels.astype(bool)
    roles = {"tools": tools} if affected is None else {"tools": tools, "affected": affected}
    checked = {}
    for name, codes in roles.items():
        codes = np.asarray(codes, dtype=np.int64)
        if codes.shape != (len(labels), width):
            raise InvalidParameter(f"{name} must be {len(labels)} x {width} codes, not "
                                   f"{codes.shape}", field=name)
        if ((codes < 0) | (codes >= np.array(universe.sizes))).any():
            raise UnknownValue(f"{name} hold a code outside its category", field=name)
        checked[name] = codes
    codes = checked["tools"]
    if affected is not None:
        codes = np.hstack([codes, checked["affected"],
                           universe.relate(codes, checked["affected"])])
    return _groups(universe, affected is not None), codes, labels


def _check_objective(objective: str) -> str:
    if objective not in OBJECTIVES:
        raise InvalidParameter(f"objective must be one of {', '.join(OBJECTIVES)}, not "
                               f"{objective!r}", field="objective")
    return objective


def _weights(labels: np.ndarray, objective: str) -> np.ndarray:
    """Integer weight of accepting each case: the objective is their sum plus a constant."""
    positives, negatives = int(labels.sum()), int((~labels).sum())
    if objective == "balanced_accuracy" and positives and negatives:
        return np.where(labels, negatives, -positives).astype(np.int64)
    # One class only: balanced accuracy is the score on that class, so plain accuracy.
    return np.where(labels, 1, -1).astype(np.int64)


class _Rows:
    """Sparse constraint rows ``lower <= A v <= upper``, gathered block by block."""

    def __init__(self) -> None:
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.coefs: list[np.ndarray] = []
        self.lower: list[np.ndarray] = []
        self.upper: list[np.ndarray] = []
        self.count = 0

    def at_most_each(self, left: np.ndarray, right: np.ndarray) -> None:
        """``v[left[i]] <= v[right[i, j]]`` for every i, j."""
        left = np.repeat(left, right.shape[1])
        right = right.reshape(-1)
        r = self.count + np.arange(len(left))
        self._add(np.r_[r, r], np.r_[left, right],
                  np.r_[np.ones(len(left)), -np.ones(len(left))], -np.inf, 0.0, len(left))

    def at_least_all(self, left: np.ndarray, right: np.ndarray) -> None:
        """``v[left[i]] >= sum_j v[right[i, j]] - (J - 1)``: at least their conjunction."""
        k, width = right.shape
        r = self.count + np.arange(k)
        self._add(np.r_[np.repeat(r, width), r], np.r_[right.reshape(-1), left],
                  np.r_[np.ones(k * width), -np.ones(k)], -np.inf, width - 1.0, k)

    def at_least_one(self, groups: list[np.ndarray]) -> None:
        """``sum v[group] >= 1`` for every group."""
        r = self.count + np.concatenate([np.full(len(g), i) for i, g in enumerate(groups)])
        cols = np.concatenate(groups)
        self._add(r, cols, np.ones(len(cols)), 1.0, np.inf, len(groups))

    def _add(self, rows, cols, coefs, lower, upper, count) -> None:
        self.rows.append(rows)
        self.cols.append(cols)
        self.coefs.append(coefs)
        self.lower.append(np.full(count, lower))
        self.upper.append(np.full(count, upper))
        self.count += count

    def constraint(self, width: int) -> LinearConstraint:
        matrix = sparse.coo_matrix(
            (np.concatenate(self.coefs), (np.concatenate(self.rows), np.concatenate(self.cols))),
            shape=(self.count, width)).tocsr()
        return LinearConstraint(matrix, np.concatenate(self.lower), np.concatenate(self.upper))


def _solve(codes: np.ndarray, weights: np.ndarray, parts: list[np.ndarray],
           sizes: list[int], opened: frozenset[int] = frozenset()
           ) -> tuple[list[np.ndarray], int]:
    """Allowed occurring values per group of a model maximising ``sum w * accepted``.

    The programme is factored by role (``parts``: the group columns of each role): a
    binary per distinct tool object, affected object and relation says whether that
    role's model accepts it, and a pair is accepted when its three are. Branching on those
    few object-level variables is what keeps 156 pairs well under a second; the flat
    form over 21 groups has a far weaker relaxation.
    """
    n_groups = codes.shape[1]
    values = [np.unique(codes[:, g]) for g in range(n_groups)]
    offsets = np.cumsum([0] + [len(v) for v in values])
    nx = int(offsets[-1])
    rows = _Rows()
    units, start = [], nx
    for part in parts:  # one binary per distinct object (or relation) of each role
        distinct, inverse = np.unique(codes[:, part], axis=0, return_inverse=True)
        xcol = np.stack([offsets[g] + np.searchsorted(values[g], distinct[:, j])
                         for j, g in enumerate(part)], axis=1)
        ucol = start + np.arange(len(distinct))
        rows.at_most_each(ucol, xcol)
        rows.at_least_all(ucol, xcol)
        units.append(ucol[inverse.reshape(-1)])
        start += len(distinct)
    keys = np.stack(units, axis=1)
    cases, inverse = np.unique(keys, axis=0, return_inverse=True)
    w = np.bincount(inverse.reshape(-1), weights=weights, minlength=len(cases))
    cases, w = cases[w != 0], w[w != 0]
    cost = np.zeros(start)
    if len(parts) == 1:  # a single role: its object variables are the cases
        np.add.at(cost, cases[:, 0], -w)
        width = start
    else:  # y per case in [0, 1]: integral at the optimum, as the conjunction of its roles
        ycol = start + np.arange(len(cases))
        positive, negative = w > 0, w < 0
        if positive.any():
            rows.at_most_each(ycol[positive], cases[positive])
        if negative.any():
            rows.at_least_all(ycol[negative], cases[negative])
        cost = np.r_[cost, -w.astype(np.float64)]
        width = start + len(cases)
    full = [np.arange(offsets[g], offsets[g + 1]) for g in range(n_groups)
            if len(values[g]) == sizes[g]]
    if full:  # a group whose every value occurs allows at least one of them
        rows.at_least_one(full)
    integrality = np.zeros(width)
    integrality[:start] = 1
    lower = np.zeros(width)
    for g in opened:  # groups held unconstrained
        lower[offsets[g]:offsets[g + 1]] = 1
    result = milp(cost, integrality=integrality, bounds=Bounds(lower, 1),
                  constraints=rows.constraint(width), options={"mip_rel_gap": 0.0})
    if result.status != 0 or result.x is None:
        raise LearningError(f"the ceiling's programme was not solved: {result.message}")
    x = result.x[:nx] > 0.5
    masks = [x[offsets[g]:offsets[g + 1]].copy() for g in range(n_groups)]
    return masks, _score(codes, weights, values, masks)


def _score(codes: np.ndarray, weights: np.ndarray, values: list[np.ndarray],
           masks: list[np.ndarray]) -> int:
    """``sum w * accepted`` of the model allowing ``values[g][masks[g]]`` in each group."""
    accepted = np.ones(len(codes), dtype=bool)
    for g, (seen, mask) in enumerate(zip(values, masks)):
        accepted &= mask[np.searchsorted(seen, codes[:, g])]
    return int(weights[accepted].sum())


def _simplify(codes: np.ndarray, weights: np.ndarray, values: list[np.ndarray],
              masks: list[np.ndarray], sizes: list[int]) -> list[np.ndarray]:
    """Among models as good, a simpler one: each group unconstrained where that costs
    nothing (the categories with most values first), then each allowed value dropped where
    that costs nothing (a group keeps at least one). The score never changes, so the model
    stays optimal; the order is fixed, so the answer is the same on every run."""
    masks = [m.copy() for m in masks]
    best = _score(codes, weights, values, masks)
    for g in sorted(range(len(masks)), key=lambda g: -sizes[g]):
        if masks[g].all():
            continue
        kept = masks[g].copy()
        masks[g][:] = True
        if _score(codes, weights, values, masks) < best:
            masks[g] = kept
    for g, mask in enumerate(masks):
        if mask.all():
            continue
        for v in np.flatnonzero(mask):
            if mask.sum() == 1:
                break
            mask[v] = False
            if _score(codes, weights, values, masks) < best:
                mask[v] = True
    return masks


def _open_nominal(groups: list[tuple[str, Category]], codes: np.ndarray,
                  weights: np.ndarray, parts: list[np.ndarray], sizes: list[int],
                  values: list[np.ndarray], masks: list[np.ndarray], best: int
                  ) -> list[np.ndarray]:
    """An equally good model without a nominal category, where one is found: colour,
    material and shape nearly name single objects, so a model that does without them
    says more about the physics. Each constrained nominal group is held open in turn and
    its role's model solved again with the other roles' models kept (a programme over
    that role's objects alone, so it is fast); the new model is kept when the optimum
    stays. This picks among optimal models; it never changes the score."""
    masks = [m.copy() for m in masks]
    opened: set[int] = set()
    for part in parts:
        for local, g in enumerate(part):
            if groups[g][1].ordinal or masks[g].all():
                continue
            others = np.ones(len(codes), dtype=bool)
            for h, (seen, mask) in enumerate(zip(values, masks)):
                if h not in part:
                    others &= mask[np.searchsorted(seen, codes[:, h])]
            if not others.any():
                return masks
            sub = codes[others][:, part]
            hold = frozenset(i for i, h in enumerate(part) if h in opened or h == g)
            trial, _ = _solve(sub, weights[others], [np.arange(len(part))],
                              [sizes[h] for h in part], hold)
            candidate = [m.copy() for m in masks]
            for i, h in enumerate(part):  # values only other roles' rejections see: allowed
                seen = np.unique(sub[:, i])
                candidate[h] = np.ones(len(values[h]), dtype=bool)
                candidate[h][np.searchsorted(values[h], seen)] = trial[i]
            if _score(codes, weights, values, candidate) == best:
                masks = candidate
                opened.add(g)
    return masks


def _models(groups: list[tuple[str, Category]], allowed: list[np.ndarray],
            occurring: list[np.ndarray], roles: tuple[str, ...]) -> dict[str, CausalModel]:
    """Per role, the model allowing ``allowed`` of each group; a group allowing every
    occurring value is unconstrained, one allowing none requires a value that is absent."""
    constraints: dict[str, dict[str, tuple[str, ...]]] = {role: {} for role in roles}
    for (role, category), keep, seen in zip(groups, allowed, occurring):
        if len(keep) == len(seen):
            continue
        if len(keep) == 0:
            keep = np.setdiff1d(np.arange(len(category.values)), seen)[:1]
        constraints[role][category.name] = tuple(category.values[int(v)] for v in keep)
    return {role: CausalModel(c) for role, c in constraints.items()}


def _accepted(groups: list[tuple[str, Category]], models: Mapping[str, CausalModel],
              codes: np.ndarray) -> np.ndarray:
    """Which cases ``models`` accept, read from their constraints (names, not indices)."""
    accepted = np.ones(len(codes), dtype=bool)
    for g, (role, category) in enumerate(groups):
        values = models[role].constraints.get(category.name)
        if values is not None:
            accepted &= np.isin(codes[:, g], [category.values.index(v) for v in values])
    return accepted


def ceiling(universe: Universe, tools: np.ndarray, labels: np.ndarray,
            affected: np.ndarray | None = None, *, objective: str = "accuracy") -> Ceiling:
    """The best ``objective`` any single model of the language reaches on labelled cases.

    Parameters
    ----------
    universe
        The categories (relations are derived from its ordinal ones).
    tools
        ``(n, categories)`` codes of each case's object (the tool of a pair).
    labels
        ``n`` booleans: does the case afford.
    affected
        For two-role affordances, ``(n, categories)`` codes of each case's affected object.
    objective
        ``accuracy`` or ``balanced_accuracy``.
    """
    _check_objective(objective)
    groups, codes, labels = _cases(universe, tools, labels, affected)
    occurring = [np.unique(codes[:, g]) for g in range(codes.shape[1])]
    roles = ("tool",) if affected is None else PAIR_ROLES
    parts = [np.array([g for g, (r, _) in enumerate(groups) if r == role]) for role in roles]
    parts = [p for p in parts if len(p)]
    weights = _weights(labels, objective)
    sizes = [len(c.values) for _, c in groups]
    masks, best = _solve(codes, weights, parts, sizes)
    masks = _open_nominal(groups, codes, weights, parts, sizes, occurring, masks, best)
    masks = _simplify(codes, weights, occurring, masks, sizes)
    allowed = [seen[mask] for seen, mask in zip(occurring, masks)]
    models = _models(groups, allowed, occurring, roles)
    return Ceiling(objective, confusion(labels, _accepted(groups, models, codes)), models)


def ceilings(universe: Universe, tools: np.ndarray, labels: np.ndarray,
             affected: np.ndarray | None = None) -> dict[str, Ceiling]:
    """:func:`ceiling` for every objective."""
    return {o: ceiling(universe, tools, labels, affected, objective=o) for o in OBJECTIVES}


def _acceptance(space: OptionSpace, rows: np.ndarray) -> np.ndarray:
    """``(models, rows)`` acceptance of every model of ``space``, flat index order."""
    accept = np.ones((1, len(rows)), dtype=bool)
    for a, column in zip(space.accept, rows.T):
        accept = (accept[:, None, :] & (a[:, column] > 0)[None, :, :]).reshape(-1, len(rows))
    return accept


def pool_ceiling(spaces: Mapping[str, OptionSpace], tools: np.ndarray, labels: np.ndarray,
                 affected: np.ndarray | None = None, *, objective: str = "accuracy",
                 limit: int = POOL_LIMIT) -> Ceiling:
    """The best ``objective`` over the models of one pool, every model enumerated.

    ``spaces`` maps ``tool`` to a single-role pool, or ``tool``, ``affected`` and
    ``relation`` to a two-role one (its models are every triple). Raises
    :class:`~learning.errors.PoolTooLarge` above ``limit`` models.
    """
    _check_objective(objective)
    roles = ("tool",) if affected is None else PAIR_ROLES
    if set(spaces) != set(roles):
        raise InvalidParameter(f"spaces must be given for {', '.join(roles)}, not "
                               f"{', '.join(spaces) or 'none'}", field="spaces")
    universe = spaces["tool"].universe
    groups, codes, labels = _cases(universe, tools, labels, affected)
    size = prod(spaces[r].size for r in roles)
    if size > limit:
        raise PoolTooLarge(f"the pool has {size:,} models, more than {limit:,} to enumerate",
                           size=size, field="spaces")
    width = len(universe.categories)
    parts = {"tool": codes[:, :width], "affected": codes[:, width:2 * width],
             "relation": codes[:, 2 * width:]}
    factors, indices = [], []
    for role in roles:
        rows, inverse = np.unique(parts[role], axis=0, return_inverse=True)
        factors.append(_acceptance(spaces[role], rows).astype(np.float64))
        indices.append(inverse.reshape(-1))
    # Cases accepted by every model, split by label: a contraction over the factors.
    counts = []
    for mask in (labels, ~labels):
        tensor = np.zeros([f.shape[1] for f in factors])
        np.add.at(tensor, tuple(i[mask] for i in indices), 1.0)
        if len(factors) == 1:
            counts.append(factors[0] @ tensor)
        else:
            counts.append(np.einsum("ti,aj,rk,ijk->tar", *factors, tensor, optimize=True))
    tp, fp = (np.rint(c).astype(np.int64).reshape(-1) for c in counts)
    positives, negatives = int(labels.sum()), int((~labels).sum())
    if objective == "balanced_accuracy" and positives and negatives:
        score = tp * negatives - fp * positives
    else:
        score = tp - fp
    best = np.unravel_index(int(np.argmax(score)), [spaces[r].size for r in roles])
    models = {role: spaces[role].model(int(i)) for role, i in zip(roles, best)}
    return Ceiling(objective, confusion(labels, _accepted(groups, models, codes)), models,
                   searched=size)

