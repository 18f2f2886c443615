"""Causal explanations read off the posterior, not templated per object.

For a rejected object, the property values whose rejection carries most of the model
weight ("cannot carry: size=large is rejected by 97% of model weight"); for an accepted
one, the heaviest models that accept it and the constraints it meets in them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from learning.contraction import marginals
from learning.generation import check_threshold
from learning.pools import AffordanceBelief
from learning.voting import DEFAULT_THRESHOLD

__all__ = [
    "Reason",
    "Explanation",
    "PairExplanation",
    "explain",
    "explain_many",
    "explain_texts",
    "explain_pair",
    "explain_pair_texts",
]


@dataclass(frozen=True)
class Reason:
    """A property value (or relation) and the share of model weight that rejects/requires it."""

    category: str
    value: str
    weight: float


@dataclass(frozen=True)
class Explanation:
    affordance: str
    role: str
    certainty: float
    affords: bool
    rejected_by: tuple[Reason, ...]
    satisfied: tuple[Reason, ...]
    models: tuple[tuple[str, float], ...]
    text: str


def explain(
    belief: AffordanceBelief,
    codes: np.ndarray,
    *,
    role: str = "tool",
    threshold: float = DEFAULT_THRESHOLD,
    top: int = 3,
) -> Explanation:
    """Why ``role``'s pool of ``belief`` accepts or rejects the object (or relation) ``codes``."""
    return explain_many(belief, np.asarray(codes)[None], role=role, threshold=threshold,
                        top=top)[0]


#: Above this many (objects x models), heaviest models are found one object at a time.
_DENSE_LIMIT = 4_000_000


def explain_many(
    belief: AffordanceBelief,
    objects: np.ndarray,
    *,
    role: str = "tool",
    threshold: float = DEFAULT_THRESHOLD,
    top: int = 3,
) -> list[Explanation]:
    """:func:`explain` for many objects at once: the posterior's per-category marginals are
    computed once and every object's shares come from one matrix product per category."""
    check_threshold(threshold)
    space = belief.space(role)
    objects = np.asarray(objects, dtype=np.int64).reshape(-1, len(space.shape))
    weights = belief.model_weights(role)
    weights = weights / weights.sum()
    rejecting, requiring = _shares(space, weights, objects)
    flat = weights.reshape(-1)
    if len(objects) * len(flat) <= _DENSE_LIMIT:
        accepted = _acceptance(space, objects) * flat[None, :]
    else:
        accepted = None
    logic: dict[int, str] = {}
    out = []
    for i, codes in enumerate(objects):
        row = accepted[i] if accepted is not None else (weights * space.accepts(codes)).reshape(-1)
        out.append(_explanation(belief, role, space, codes, row, threshold, top, logic,
                                [r[i] for r in rejecting], [q[i] for q in requiring]))
    return out


def explain_texts(
    belief: AffordanceBelief,
    objects: np.ndarray,
    certainty: np.ndarray,
    *,
    role: str = "tool",
    threshold: float = DEFAULT_THRESHOLD,
    top: int = 3,
) -> list[str]:
    """The ``text`` of :func:`explain_many` alone, for objects whose ``certainty`` (their
    vote) the caller has: the shares are sorted for all objects at once and no model is
    looked up, so this is what a prediction for many objects uses."""
    check_threshold(threshold)
    space = belief.space(role)
    objects = np.asarray(objects, dtype=np.int64).reshape(-1, len(space.shape))
    weights = belief.model_weights(role)
    weights = weights / weights.sum()
    rejecting, requiring = (np.array(shares).reshape(len(space.shape), len(objects))
                            for shares in _shares(space, weights, objects))
    categories = space.universe.categories
    by_name = np.argsort(np.argsort([c.name for c in categories], kind="stable"))
    names = np.broadcast_to(by_name[:, None], rejecting.shape)
    # Heaviest share first, ties by category name: the order explain_many sorts reasons in.
    rejecting_order = np.lexsort((names, -rejecting), axis=0)[:top]
    requiring_order = np.lexsort((names, -requiring), axis=0)[:top]
    what = f"{belief.name} ({role})" if belief.two_role else belief.name
    texts = []
    for i, codes in enumerate(objects.tolist()):
        affords = certainty[i] >= threshold
        shares, order = (requiring, requiring_order) if affords else (rejecting, rejecting_order)
        reasons = [(categories[c].name, categories[c].values[codes[c]], float(shares[c, i]))
                   for c in order[:, i].tolist() if shares[c, i] > _NEGLIGIBLE]
        texts.append(_text(what, float(certainty[i]), affords, reasons))
    return texts


#: Shares of model weight at or below this are not reasons.
_NEGLIGIBLE = 1e-12


def _shares(space, weights: np.ndarray, objects: np.ndarray) -> tuple[list, list]:
    """Per category, each object's share of model weight that rejects its value, and the
    share that constrains the category and accepts the value."""
    per_category = marginals(weights) if weights.ndim else []
    rejecting, requiring = [], []
    for c, (accept, marginal) in enumerate(zip(space.accept, per_category)):
        allows = accept[:, objects[:, c]]  # (options, N)
        constrains = (accept.sum(axis=1) < accept.shape[1]).astype(np.float64)
        rejecting.append(marginal @ (1 - allows))
        requiring.append((marginal * constrains) @ allows)
    return rejecting, requiring


def _text(what: str, certainty: float, affords: bool, reasons) -> str:
    """The sentence of an explanation; ``reasons`` are (category, value, share), heaviest
    first: the constraints met if it affords, else the rejections."""
    if affords:
        needs = ", ".join(f"{c}={v}" for c, v, _ in reasons) or "no constraint"
        return f"can {what} ({certainty:.0%}): meets {needs}"
    because = "; ".join(f"{c}={v} is rejected by {w:.0%} of model weight" for c, v, w in reasons)
    return f"cannot {what} ({certainty:.0%}): {because or 'no single value explains it'}"


def _acceptance(space, objects: np.ndarray) -> np.ndarray:
    """``(N, models)`` acceptance of each object by each model."""
    index = np.unravel_index(np.arange(space.size), space.shape) if space.shape else ()
    result = np.ones((len(objects), space.size))
    for c, a in enumerate(space.accept):
        result *= a[index[c]][:, objects[:, c]].T
    return result


def _explanation(belief, role, space, codes, accepting, threshold, top, logic, rejecting,
                 requiring) -> Explanation:
    rejected, satisfied = [], []
    for c, category in enumerate(space.universe.categories):
        value = category.values[int(codes[c])]
        if rejecting[c] > _NEGLIGIBLE:
            rejected.append(Reason(category.name, value, float(rejecting[c])))
        if requiring[c] > _NEGLIGIBLE:
            satisfied.append(Reason(category.name, value, float(requiring[c])))
    rejected.sort(key=lambda r: (-r.weight, r.category))
    satisfied.sort(key=lambda r: (-r.weight, r.category))
    k = min(top, int(np.count_nonzero(accepting)))
    heaviest = np.argsort(-accepting, kind="stable")[:k]
    for i in heaviest:
        if int(i) not in logic:
            logic[int(i)] = space.model(int(i)).logic(belief.name)
    models = tuple((logic[int(i)], float(accepting[i])) for i in heaviest)
    certainty = float(accepting.sum())
    affords = certainty >= threshold
    what = f"{belief.name} ({role})" if belief.two_role else belief.name
    reasons = satisfied if affords else rejected
    text = _text(what, certainty, affords, [(r.category, r.value, r.weight) for r in reasons[:top]])
    return Explanation(belief.name, role, certainty, affords, tuple(rejected), tuple(satisfied),
                       models, text)


@dataclass(frozen=True)
class PairExplanation:
    """Why a (tool, affected) pair would or would not succeed, across the three pools."""

    affordance: str
    certainty: float
    affords: bool
    rejected_by: tuple[tuple[str, Reason], ...]
    roles: dict[str, Explanation]
    text: str


def explain_pair(
    belief: AffordanceBelief,
    tool: np.ndarray,
    affected: np.ndarray,
    *,
    threshold: float = DEFAULT_THRESHOLD,
    top: int = 3,
) -> PairExplanation:
    """Explain a two-role experiment: the joint certainty, and per pool (tool, affected,
    relation) the values whose rejection carries most of that pool's model weight."""
    check_threshold(threshold)
    tool = np.asarray(tool, dtype=np.int64)
    affected = np.asarray(affected, dtype=np.int64)
    relation = belief.universe.relate(tool, affected)
    roles = {"tool": explain(belief, tool, role="tool", threshold=threshold, top=top),
             "affected": explain(belief, affected, role="affected", threshold=threshold, top=top),
             "relation": explain(belief, relation, role="relation", threshold=threshold, top=top)}
    certainty = float(belief.vote_pairs(tool[None], affected[None])[0, 0])
    rejected = _ranked([(role, r) for role, e in roles.items() for r in e.rejected_by])
    affords = certainty >= threshold
    return PairExplanation(belief.name, certainty, affords, tuple(rejected), roles,
                           _pair_text(belief.name, certainty, affords, rejected, top))


def _ranked(rejected: list[tuple[str, Reason]]) -> list[tuple[str, Reason]]:
    return sorted(rejected, key=lambda item: (-item[1].weight, item[0], item[1].category))


def _pair_text(name: str, certainty: float, affords: bool,
               rejected: list[tuple[str, Reason]], top: int) -> str:
    if affords:
        return f"can {name} ({certainty:.0%})"
    because = "; ".join(
        f"{'relation ' if role == 'relation' else role + ' '}{r.category}={r.value} is "
        f"rejected by {r.weight:.0%} of {role} model weight" for role, r in rejected[:top])
    return f"cannot {name} ({certainty:.0%}): {because or 'no single value explains it'}"


def explain_pair_texts(belief: AffordanceBelief, tools: np.ndarray, affected: np.ndarray,
                       certainty: np.ndarray, *, threshold: float = DEFAULT_THRESHOLD,
                       top: int = 3) -> list[tuple[bool, str]]:
    """(affords, text) of :func:`explain_pair` for many pairs whose joint ``certainty`` the
    caller has. A pool's rejections depend only on the codes it sees, so they are computed
    once per distinct tool, affected object and relation (one :func:`explain_many` per
    pool) and merged per pair: explain_pair per pair cost ~2 ms each."""
    check_threshold(threshold)
    relations = belief.universe.relate(tools, affected)
    per_role = []
    for role, role_codes in (("tool", tools), ("affected", affected), ("relation", relations)):
        distinct, inverse = np.unique(role_codes, axis=0, return_inverse=True)
        reasons = [[(role, r) for r in e.rejected_by]
                   for e in explain_many(belief, distinct, role=role, threshold=threshold)]
        per_role.append((reasons, inverse.reshape(-1).tolist()))
    (tool_reasons, ti), (affected_reasons, ai), (relation_reasons, ri) = per_role
    out = []
    for i, vote in enumerate(np.asarray(certainty, dtype=np.float64).tolist()):
        affords = vote >= threshold
        rejected = [] if affords else _ranked(
            tool_reasons[ti[i]] + affected_reasons[ai[i]] + relation_reasons[ri[i]])
        out.append((affords, _pair_text(belief.name, vote, affords, rejected, top)))
    return out
