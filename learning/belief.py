"""Exact posteriors over hypothesis pools.

:class:`RoleBelief` holds the posterior of a single-role pool (carry, place).
:class:`PairBelief` holds the joint posterior of a two-role affordance (stack, insert)
over (tool model, affected model, relational model) triples: a failure is explained by
any of the three.

The prior is uniform and each outcome multiplies a hypothesis's weight by 1 - ε when it
predicted the outcome and by ε when it did not, so after n outcomes a hypothesis that
mispredicted d of them has weight (1 - ε)^(n - d) ε^d ∝ r^d with r = ε / (1 - ε). The
posterior is therefore stored exactly as one integer per hypothesis, its **mistake
count**: nothing can underflow, nothing is ever dropped, and a replay of the same
evidence gives the same integers. Floating-point weights relative to the best
hypothesis (r^(d - d_min), which is 1 for the best) are derived from the counts when
needed. A pair's models are grouped by their prediction signature per role and the
mistake counts form a dense tensor over group triples.

``floor`` (default 1e-12) only decides which models a listing shows as alive (pool
``size``): a model whose weight is below ``floor`` times the heaviest is hidden there,
but still counts in every vote and can come back. With ε = 0 (the paper's hard pruning)
a mistaken hypothesis has weight exactly 0 for good, so its groups are dropped; that is
exact.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from learning.contraction import grid_votes, votes
from learning.errors import EmptyPool, InvalidParameter
from learning.information import check_epsilon, entropy_bits
from learning.space import OptionSpace

if TYPE_CHECKING:
    from scipy import sparse

__all__ = ["RoleBelief", "PairBelief", "RoleGroups", "PRUNE_FLOOR", "likelihoods",
           "relative_weights", "visible"]

#: Listing floor, relative to the heaviest hypothesis: models below it are shown as
#: ruled out (pool sizes) but are never dropped from the posterior.
PRUNE_FLOOR = 1e-12
_COUNT = np.int32


def _check_floor(floor: float) -> float:
    if not (isinstance(floor, (int, float)) and 0 <= floor < 1):
        raise InvalidParameter(f"floor must be in [0, 1), not {floor!r}", field="floor")
    return float(floor)


def likelihoods(success: bool, epsilon: float) -> tuple[float, float]:
    """(P(y | hypothesis rejects), P(y | hypothesis accepts)) for the observed outcome y."""
    return (epsilon, 1 - epsilon) if success else (1 - epsilon, epsilon)


def relative_weights(mistakes: np.ndarray, epsilon: float) -> np.ndarray:
    """Weights relative to the best hypothesis, r^(d - d_min) with r = ε / (1 - ε).

    Examples
    --------
    >>> relative_weights(np.array([2, 0, 1]), 0.2).round(6).tolist()
    [0.0625, 1.0, 0.25]
    """
    mistakes = np.asarray(mistakes)
    if mistakes.size == 0:
        return np.zeros(mistakes.shape)
    excess = mistakes - mistakes.min()
    top = int(excess.max())
    if epsilon == 0:
        return (excess == 0).astype(np.float64)
    ratio = epsilon / (1 - epsilon)
    # r^k for every k that occurs: one gather instead of a power per hypothesis. From
    # ``last`` on, r^k is below the smallest float64 (0), and so is every larger k.
    last = int(np.ceil(1075 / -np.log2(ratio)))
    table = ratio ** np.arange(min(top, last) + 1, dtype=np.float64)
    if top > last:
        table = np.append(table, 0.0)
        excess = np.minimum(excess, last + 1)
    return table[excess]


def _derived(mistakes: np.ndarray, epsilon: float) -> np.ndarray:
    """The read-only weights a belief caches: derived from its counts, never edited."""
    weights = relative_weights(mistakes, epsilon)
    weights.flags.writeable = False
    return weights


def visible(weights: np.ndarray, floor: float) -> np.ndarray:
    """Hypotheses a listing shows: weight at least ``floor`` times the heaviest."""
    if weights.size == 0:
        return np.zeros(weights.shape, dtype=bool)
    top = weights.max()
    return weights > 0 if floor == 0 else weights >= floor * top


@dataclass
class RoleBelief:
    """Posterior over one role's pool: one mistake count per model."""

    space: OptionSpace
    epsilon: float = 0.05
    floor: float = PRUNE_FLOOR
    mistakes: np.ndarray = field(default=None)  # type: ignore[assignment]
    _weights: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.epsilon = check_epsilon(self.epsilon)
        self.floor = _check_floor(self.floor)
        if self.mistakes is None:
            self.mistakes = np.zeros(self.space.shape, dtype=_COUNT)
        else:
            self.mistakes = np.asarray(self.mistakes, dtype=_COUNT).reshape(self.space.shape)

    def copy(self) -> "RoleBelief":
        return RoleBelief(self.space, self.epsilon, self.floor, self.mistakes.copy())

    @property
    def weights(self) -> np.ndarray:
        """Each model's weight relative to the heaviest (read-only, derived from the counts)."""
        if self._weights is None:
            self._weights = _derived(self.mistakes, self.epsilon)
        return self._weights

    @property
    def total(self) -> float:
        return float(self.weights.sum())

    @property
    def size(self) -> int:
        """Number of models a listing shows (weight at least ``floor`` of the heaviest)."""
        return int(np.count_nonzero(visible(self.weights, self.floor)))

    def posterior(self) -> np.ndarray:
        return self.weights / self.total

    def entropy(self) -> float:
        return entropy_bits(self.weights)

    def update(self, codes: np.ndarray, success: bool) -> None:
        """Bayes' rule for one outcome of the role's action on an object."""
        wrong = self.space.accepts(codes) != float(bool(success))
        mistakes = self.mistakes + wrong.astype(_COUNT)
        if self.epsilon == 0 and not np.any(mistakes == 0):
            # Nothing is changed: the outcome contradicts every hypothesis (ε = 0).
            raise EmptyPool("the outcome contradicts every remaining hypothesis", field="outcome")
        self.mistakes = mistakes
        self._weights = None

    def vote(self, objects: np.ndarray) -> np.ndarray:
        """Posterior probability that the hypotheses accept each object."""
        return votes(self.weights, self.space.accept, objects) / self.total

    def grid(self) -> np.ndarray:
        """:meth:`vote` of every value combination, shape ``universe.sizes``."""
        return grid_votes(self.weights, self.space.accept) / self.total

    def model_weights(self) -> np.ndarray:
        """Per-model posterior, in the shape of the space (for explanations)."""
        return self.posterior()


@dataclass
class RoleGroups:
    """One role's models grouped by their prediction signature in a :class:`PairBelief`."""

    space: OptionSpace
    labels: np.ndarray  # group of each model (flat), -1 when ruled out for good (ε = 0)
    counts: np.ndarray  # models per group

    @classmethod
    def single_group(cls, space: OptionSpace) -> "RoleGroups":
        return cls(space, np.zeros(space.size, dtype=np.int64), np.array([space.size]))

    @property
    def n_groups(self) -> int:
        return len(self.counts)

    def split(self, codes: np.ndarray) -> tuple[np.ndarray, np.ndarray, "RoleGroups"]:
        """Split every group by acceptance of one object: (parent, accepts, new groups)."""
        bit = self.space.accepts(codes).reshape(-1).astype(np.int64)
        live = self.labels >= 0
        keys = np.where(live, self.labels * 2 + bit, -1)
        uniq, inverse = np.unique(keys[live], return_inverse=True)
        labels = np.full_like(self.labels, -1)
        labels[live] = inverse
        counts = np.bincount(inverse, minlength=len(uniq))
        return uniq // 2, uniq % 2, RoleGroups(self.space, labels, counts)

    def keep(self, alive: np.ndarray) -> "RoleGroups":
        """Drop the groups where ``alive`` is false and renumber the rest."""
        remap = np.full(len(alive), -1, dtype=np.int64)
        remap[alive] = np.arange(int(alive.sum()))
        labels = np.where(self.labels >= 0, remap[np.maximum(self.labels, 0)], -1)
        return RoleGroups(self.space, labels, self.counts[alive])

    def onehot(self) -> "sparse.csr_matrix":
        from scipy import sparse  # here: importing scipy costs every service process 0.4 s

        live = np.flatnonzero(self.labels >= 0)
        return sparse.csr_matrix(
            (np.ones(len(live)), (live, self.labels[live])),
            shape=(self.space.size, self.n_groups))

    def accepted_counts(self, objects: np.ndarray) -> np.ndarray:
        """``(N, groups)``: how many models of each group accept each object."""
        objects = np.asarray(objects, dtype=np.int64)
        objects = objects.reshape(len(objects), len(self.space.shape))
        if len(objects) == 0:
            return np.zeros((0, self.n_groups))
        acc = np.ones((len(objects), self.space.size))
        index = np.unravel_index(np.arange(self.space.size), self.space.shape) if self.space.shape else ()
        for c, a in enumerate(self.space.accept):
            acc *= a[index[c]][:, objects[:, c]].T
        return np.asarray(acc @ self.onehot())

    def grid_counts(self) -> np.ndarray:
        """``(groups, n_1, ..., n_C)``: accepted counts for every value combination."""
        dense = self.onehot().toarray().reshape(*self.space.shape, self.n_groups)
        return grid_votes(dense, self.space.accept)


@dataclass
class PairBelief:
    """Joint posterior of a two-role affordance over (tool, affected, relational) models:
    one mistake count per triple of prediction groups."""

    tool: RoleGroups
    affected: RoleGroups
    relation: RoleGroups
    epsilon: float = 0.05
    floor: float = PRUNE_FLOOR
    mistakes: np.ndarray = field(default=None)  # type: ignore[assignment]
    _joint: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    ROLES = ("tool", "affected", "relation")

    def __post_init__(self) -> None:
        self.epsilon = check_epsilon(self.epsilon)
        self.floor = _check_floor(self.floor)
        shape = (self.tool.n_groups, self.affected.n_groups, self.relation.n_groups)
        if self.mistakes is None:
            self.mistakes = np.zeros(shape, dtype=_COUNT)
        else:
            self.mistakes = np.asarray(self.mistakes, dtype=_COUNT).reshape(shape)

    @classmethod
    def of(cls, tool: OptionSpace, affected: OptionSpace, relation: OptionSpace,
           epsilon: float = 0.05, floor: float = PRUNE_FLOOR) -> "PairBelief":
        return cls(RoleGroups.single_group(tool), RoleGroups.single_group(affected),
                   RoleGroups.single_group(relation), epsilon, floor)

    def copy(self) -> "PairBelief":
        return PairBelief(self.tool, self.affected, self.relation, self.epsilon, self.floor,
                          self.mistakes.copy())

    @property
    def joint(self) -> np.ndarray:
        """Weight of each group triple relative to the heaviest (read-only, derived)."""
        if self._joint is None:
            self._joint = _derived(self.mistakes, self.epsilon)
        return self._joint

    def roles(self) -> dict[str, RoleGroups]:
        return {"tool": self.tool, "affected": self.affected, "relation": self.relation}

    def _marginal(self, role: str) -> np.ndarray:
        """Per-model (unnormalised) weight of each group of ``role``."""
        t, a, r = (g.counts.astype(np.float64) for g in (self.tool, self.affected, self.relation))
        if role == "tool":
            return np.einsum("gak,a,k->g", self.joint, a, r)
        if role == "affected":
            return np.einsum("gak,g,k->a", self.joint, t, r)
        return np.einsum("gak,g,a->k", self.joint, t, a)

    @property
    def total(self) -> float:
        return float(self._marginal("tool") @ self.tool.counts)

    def role_vote(self, role: str, objects: np.ndarray) -> np.ndarray:
        """Marginal certainty that ``role``'s model accepts each object (or relation): each
        model weighted by its group's marginal, contracted category by category
        (:func:`votes`), never an ``(objects x models)`` acceptance matrix."""
        groups = self.roles()[role]
        objects = np.asarray(objects, dtype=np.int64).reshape(-1, len(groups.space.shape))
        marginal = self._marginal(role)
        weights = np.where(groups.labels >= 0, marginal[np.maximum(groups.labels, 0)], 0.0)
        return votes(weights.reshape(groups.space.shape), groups.space.accept,
                     objects) / self.total

    def size(self, role: str) -> int:
        """Models of ``role`` a listing shows: marginal at least ``floor`` of the heaviest."""
        groups = self.roles()[role]
        return int(groups.counts[visible(self._marginal(role), self.floor)].sum())

    def entropy(self, role: str) -> float:
        return entropy_bits(self._marginal(role), self.roles()[role].counts)

    def joint_entropy(self) -> float:
        counts = np.einsum("g,a,k->gak", self.tool.counts, self.affected.counts,
                           self.relation.counts)
        return entropy_bits(self.joint, counts)

    def model_weights(self, role: str) -> np.ndarray:
        """Marginal posterior of every model of ``role``, in the shape of its space."""
        groups = self.roles()[role]
        marginal = self._marginal(role) / self.total
        flat = np.where(groups.labels >= 0, marginal[np.maximum(groups.labels, 0)], 0.0)
        return flat.reshape(groups.space.shape)

    def update(self, tool: np.ndarray, affected: np.ndarray, relation: np.ndarray,
               success: bool) -> None:
        """Bayes' rule for one outcome on a (tool, affected) pair with the given relations."""
        pt, bt, tool_groups = self.tool.split(tool)
        pa, ba, affected_groups = self.affected.split(affected)
        pr, br, relation_groups = self.relation.split(relation)
        predicted = (bt[:, None, None] & ba[None, :, None] & br[None, None, :]).astype(bool)
        mistakes = self.mistakes[np.ix_(pt, pa, pr)] + (predicted != bool(success)).astype(_COUNT)
        groups = [tool_groups, affected_groups, relation_groups]
        if self.epsilon == 0:
            alive = mistakes == 0
            if not alive.any():
                raise EmptyPool("the outcome contradicts every remaining hypothesis",
                                field="outcome")
            # A mistaken triple has weight exactly 0 for good when ε = 0: dropping the
            # groups without a live triple changes no vote.
            keep = [alive.any(axis=(1, 2)), alive.any(axis=(0, 2)), alive.any(axis=(0, 1))]
            mistakes = mistakes[np.ix_(*keep)]
            groups = [g.keep(k) for g, k in zip(groups, keep)]
        self.tool, self.affected, self.relation = groups
        self.mistakes = mistakes
        self._joint = None

    def vote_pairs(self, tool_counts: np.ndarray, affected_counts: np.ndarray,
                   relation_counts: np.ndarray) -> np.ndarray:
        """Posterior success of pairs from per-group accepted counts.

        ``tool_counts`` is ``(N, Gt)``, ``affected_counts`` ``(M, Ga)`` and
        ``relation_counts`` ``(N, M, Gr)`` (the relation of each pair). Returns ``(N, M)``.
        """
        q = np.einsum("ng,gak->nak", tool_counts, self.joint, optimize=True)
        p = np.einsum("nak,ma->nmk", q, affected_counts, optimize=True)
        return np.einsum("nmk,nmk->nm", p, relation_counts) / self.total
