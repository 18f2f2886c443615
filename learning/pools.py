"""Per-affordance beliefs built from demonstrations: the pools of each role and their posterior."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from learning.belief import PRUNE_FLOOR, PairBelief, RoleBelief
from learning.errors import EmptyDemonstrations, InvalidParameter, UnknownAffordance
from learning.generation import PoolCounts, check_threshold, generate_space
from learning.information import check_epsilon
from learning.space import OptionSpace
from learning.universe import Universe

__all__ = ["Demonstration", "Outcome", "AffordanceBelief", "PoolSummary", "generate_beliefs",
           "TWO_ROLES"]

TWO_ROLES = ("tool", "affected")


@dataclass(frozen=True)
class Demonstration:
    """A successful action seen in a demonstration, as value codes."""

    affordance: str
    tool: np.ndarray
    affected: np.ndarray | None = None


@dataclass(frozen=True)
class Outcome:
    """A recorded experiment outcome."""

    affordance: str
    tool: np.ndarray
    affected: np.ndarray | None
    success: bool


@dataclass(frozen=True)
class PoolSummary:
    """One pool's state: ``carry/tool``, ``stack/relation``, ..."""

    affordance: str
    role: str
    size: int
    entropy_bits: float
    counts: PoolCounts

    @property
    def name(self) -> str:
        return f"{self.affordance}/{self.role}"


@dataclass
class AffordanceBelief:
    """The hypothesis pools of one affordance and their exact posterior."""

    name: str
    roles: tuple[str, ...]
    universe: Universe
    counts: dict[str, PoolCounts]
    single: RoleBelief | None = None
    pair: PairBelief | None = None
    history: list[Outcome] = field(default_factory=list)
    #: The affordance whose action this one's begins with (place, stack and insert begin
    #: by carrying the tool), or None: see :mod:`learning.presupposition`.
    presupposes: str | None = None
    #: The outcome count at the last attempt to grow the pools (0: none yet); the next
    #: attempt waits until the count has doubled (:mod:`learning.growth`).
    grown_at: int = 0

    @property
    def two_role(self) -> bool:
        return self.pair is not None

    @property
    def epsilon(self) -> float:
        return (self.pair or self.single).epsilon  # type: ignore[union-attr]

    def pool_names(self) -> tuple[str, ...]:
        return ("tool", "affected", "relation") if self.two_role else ("tool",)

    def space(self, role: str) -> OptionSpace:
        if self.single is not None:
            return self.single.space
        return self.pair.roles()[role].space  # type: ignore[union-attr]

    def summaries(self) -> list[PoolSummary]:
        if self.single is not None:
            return [PoolSummary(self.name, "tool", self.single.size, self.single.entropy(),
                                self.counts["tool"])]
        pair = self.pair
        assert pair is not None
        return [PoolSummary(self.name, role, pair.size(role), pair.entropy(role),
                            self.counts[role]) for role in pair.ROLES]

    def model_weights(self, role: str = "tool") -> np.ndarray:
        """Marginal posterior of each model of ``role``, shaped like its space."""
        if self.single is not None:
            return self.single.model_weights()
        return self.pair.model_weights(role)  # type: ignore[union-attr]

    def update(self, tool: np.ndarray, affected: np.ndarray | None, success: bool) -> None:
        """Record one experiment outcome (exact Bayesian update of the joint posterior)."""
        tool = np.asarray(tool, dtype=np.int64)
        if self.single is not None:
            if affected is not None:
                raise InvalidParameter(f"{self.name!r} has only the tool role", field="affected")
            self.single.update(tool, success)
        else:
            if affected is None:
                raise InvalidParameter(f"{self.name!r} needs an affected object", field="affected")
            affected = np.asarray(affected, dtype=np.int64)
            relation = self.universe.relate(tool, affected)
            self.pair.update(tool, affected, relation, success)  # type: ignore[union-attr]
        self.history.append(Outcome(self.name, tool, affected, bool(success)))

    def vote(self, objects: np.ndarray) -> np.ndarray:
        """Single-role: certainty per object. Two-role: certainty per ordered pair ``(N, N)``."""
        objects = np.asarray(objects, dtype=np.int64)
        if self.single is not None:
            return self.single.vote(objects)
        return self.vote_pairs(objects, objects)

    def vote_pairs(self, tools: np.ndarray, affected: np.ndarray) -> np.ndarray:
        """Joint posterior probability of success of every (tool, affected) pair."""
        pair = self.pair
        if pair is None:
            raise UnknownAffordance(f"{self.name!r} is a single-role affordance", field="affordance")
        tools = np.asarray(tools, dtype=np.int64).reshape(-1, len(self.universe.categories))
        affected = np.asarray(affected, dtype=np.int64).reshape(-1, len(self.universe.categories))
        kt = pair.tool.accepted_counts(tools)
        ka = pair.affected.accepted_counts(affected)
        relations = self.universe.relate(tools[:, None, :], affected[None, :, :])
        shape = relations.shape[:2]
        flat = relations.reshape(shape[0] * shape[1], relations.shape[-1])
        # Pairs share few distinct relation tuples (3^ordinal at most): count those once,
        # found by their base-3 number (a 1-D unique, not a sort of rows).
        key = flat @ (3 ** np.arange(flat.shape[1], dtype=np.int64))
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
        distinct = flat[first]
        kr = pair.relation.accepted_counts(distinct)[inverse.reshape(-1)]
        return pair.vote_pairs(kt, ka, kr.reshape(*shape, -1))

    def role_vote(self, role: str, objects: np.ndarray) -> np.ndarray:
        """Marginal certainty that ``role``'s model accepts each object (or relation)."""
        if self.single is not None:
            return self.single.vote(objects)
        assert self.pair is not None
        return self.pair.role_vote(role, objects)


def _examples(demos: Sequence[Demonstration], attribute: str, universe: Universe) -> np.ndarray:
    rows = [getattr(d, attribute) for d in demos]
    return np.stack(rows) if rows else np.empty((0, len(universe.categories)), dtype=np.int64)


def generate_beliefs(
    universe: Universe,
    affordances: Mapping[str, Sequence[str]],
    demonstrations: Sequence[Demonstration],
    *,
    threshold: float = 0.2,
    epsilon: float = 0.05,
    floor: float = PRUNE_FLOOR,
) -> dict[str, AffordanceBelief]:
    """Candidate pools with uniform weights for every affordance, from its demonstrations.

    ``affordances`` maps a name to its roles: ``("tool",)`` or ``("tool", "affected")``.
    """
    check_threshold(threshold)
    check_epsilon(epsilon)
    beliefs = {}
    for name, roles in affordances.items():
        roles = tuple(roles)
        demos = [d for d in demonstrations if d.affordance == name]
        if not demos:
            raise EmptyDemonstrations(f"no demonstrations of {name!r}", field=name)
        tools = _examples(demos, "tool", universe)
        if roles == ("tool",):
            space, counts = generate_space(universe, tools, threshold)
            beliefs[name] = AffordanceBelief(name, roles, universe, {"tool": counts},
                                             single=RoleBelief(space, epsilon, floor))
            continue
        if roles != TWO_ROLES:
            raise InvalidParameter(f"roles of {name!r} must be tool or tool+affected", field=name)
        if any(d.affected is None for d in demos):
            raise InvalidParameter(f"a demonstration of {name!r} lacks the affected object",
                                   field=name)
        affected = _examples(demos, "affected", universe)
        spaces = {"tool": generate_space(universe, tools, threshold),
                  "affected": generate_space(universe, affected, threshold)}
        relational = universe.relational()
        if relational.categories:
            spaces["relation"] = generate_space(relational, universe.relate(tools, affected),
                                                threshold)
        else:
            spaces["relation"] = (OptionSpace.full(relational), PoolCounts(1, 1, 1))
        beliefs[name] = AffordanceBelief(
            name, roles, universe, {role: c for role, (_, c) in spaces.items()},
            pair=PairBelief.of(spaces["tool"][0], spaces["affected"][0], spaces["relation"][0],
                               epsilon, floor))
    return beliefs
