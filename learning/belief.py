"""Exact posteriors over hypothesis pools.

:class:`RoleBelief` holds one dense weight per model of a single-role pool (carry,
place). :class:`PairBelief` holds the joint posterior of a two-role affordance (stack,
insert) over (tool model, affected model, relational model) triples: a failure is
explained by any of the three. The prior is uniform and each outcome multiplies a
triple's weight by 1 - ε or ε, so a triple's weight depends only on the three models'
prediction signatures on the experiments so far; models are grouped by signature per
role and the joint weight is a dense tensor over group triples. Both are exact.

Weights are kept relative to the largest (which is 1); a hypothesis whose weight falls
below ``floor`` (default 1e-12) is pruned for good.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from learning.contraction import grid_votes, votes
from learning.errors import EmptyPool, InvalidParameter
from learning.information import check_epsilon, entropy_bits
from learning.space import OptionSpace

__all__ = ["RoleBelief", "PairBelief", "RoleGroups", "PRUNE_FLOOR", "likelihoods"]

#: Posterior floor, relative to the heaviest hypothesis, below which one is pruned.
PRUNE_FLOOR = 1e-12


def _check_floor(floor: float) -> float:
    if not (isinstance(floor, (int, float)) and 0 <= floor < 1):
        raise InvalidParameter(f"floor must be in [0, 1), not {floor!r}", field="floor")
    return float(floor)


def likelihoods(success: bool, epsilon: float) -> tuple[float, float]:
    """(P(y | hypothesis rejects), P(y | hypothesis accepts)) for the observed outcome y."""
    return (epsilon, 1 - epsilon) if success else (1 - epsilon, epsilon)


@dataclass
class RoleBelief:
    """Posterior over one role's pool, one weight per model."""

    space: OptionSpace
    epsilon: float = 0.05
    floor: float = PRUNE_FLOOR
    weights: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.epsilon = check_epsilon(self.epsilon)
        self.floor = _check_floor(self.floor)
        if self.weights is None:
            self.weights = np.ones(self.space.shape, dtype=np.float64)

    def copy(self) -> "RoleBelief":
        return RoleBelief(self.space, self.epsilon, self.floor, self.weights.copy())

    @property
    def total(self) -> float:
        return float(self.weights.sum())

    @property
    def size(self) -> int:
        """Number of models not pruned."""
        return int(np.count_nonzero(self.weights))

    def posterior(self) -> np.ndarray:
        return self.weights / self.total

    def entropy(self) -> float:
        return entropy_bits(self.weights)

    def update(self, codes: np.ndarray, success: bool) -> None:
        """Bayes' rule for one outcome of the role's action on an object."""
        reject, accept = likelihoods(success, self.epsilon)
        weights = self.space.accepts(codes)
        weights *= accept - reject
        weights += reject
        weights *= self.weights
        top = weights.max()
        if top <= 0:
            # Nothing is changed: the outcome contradicts every hypothesis (ε = 0).
            raise EmptyPool("the outcome contradicts every remaining hypothesis", field="outcome")
        weights /= top
        weights[weights < self.floor] = 0.0
        self.weights = weights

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
    labels: np.ndarray  # group of each model (flat), -1 when pruned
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

    def onehot(self) -> sparse.csr_matrix:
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
    """Joint posterior of a two-role affordance over (tool, affected, relational) models."""

    tool: RoleGroups
    affected: RoleGroups
    relation: RoleGroups
    epsilon: float = 0.05
    floor: float = PRUNE_FLOOR
    joint: np.ndarray = field(default=None)  # type: ignore[assignment]

    ROLES = ("tool", "affected", "relation")

    def __post_init__(self) -> None:
        self.epsilon = check_epsilon(self.epsilon)
        self.floor = _check_floor(self.floor)
        if self.joint is None:
            self.joint = np.ones((1, 1, 1), dtype=np.float64)

    @classmethod
    def of(cls, tool: OptionSpace, affected: OptionSpace, relation: OptionSpace,
           epsilon: float = 0.05, floor: float = PRUNE_FLOOR) -> "PairBelief":
        return cls(RoleGroups.single_group(tool), RoleGroups.single_group(affected),
                   RoleGroups.single_group(relation), epsilon, floor)

    def copy(self) -> "PairBelief":
        return PairBelief(self.tool, self.affected, self.relation, self.epsilon, self.floor,
                          self.joint.copy())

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

    def size(self, role: str) -> int:
        """Models of ``role`` whose marginal posterior is not pruned."""
        groups = self.roles()[role]
        marginal = self._marginal(role)
        return int(groups.counts[marginal > 0].sum())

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
        reject, accept = likelihoods(success, self.epsilon)
        pt, bt, tool_groups = self.tool.split(tool)
        pa, ba, affected_groups = self.affected.split(affected)
        pr, br, relation_groups = self.relation.split(relation)
        joint = self.joint[np.ix_(pt, pa, pr)]
        predicted = np.einsum("g,a,k->gak", bt, ba, br).astype(bool)
        joint *= np.where(predicted, accept, reject)
        top = joint.max()
        if top <= 0:
            raise EmptyPool("the outcome contradicts every remaining hypothesis", field="outcome")
        joint /= top
        joint[joint < self.floor] = 0.0
        alive = [joint.any(axis=(1, 2)), joint.any(axis=(0, 2)), joint.any(axis=(0, 1))]
        self.joint = joint[np.ix_(*alive)]
        self.tool = tool_groups.keep(alive[0])
        self.affected = affected_groups.keep(alive[1])
        self.relation = relation_groups.keep(alive[2])

    def vote_pairs(self, tool_counts: np.ndarray, affected_counts: np.ndarray,
                   relation_counts: np.ndarray) -> np.ndarray:
        """Posterior success of pairs from per-group accepted counts.

        ``tool_counts`` is ``(N, Gt)``, ``affected_counts`` ``(M, Ga)`` and
        ``relation_counts`` ``(N, M, Gr)`` (the relation of each pair). Returns ``(N, M)``.
        """
        q = np.einsum("ng,gak->nak", tool_counts, self.joint, optimize=True)
        p = np.einsum("nak,ma->nmk", q, affected_counts, optimize=True)
        return np.einsum("nmk,nmk->nm", p, relation_counts) / self.total
