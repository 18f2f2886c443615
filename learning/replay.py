"""Replay: the same demonstrations and outcomes always rebuild the same posterior."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from learning.belief import PRUNE_FLOOR
from learning.errors import UnknownAffordance
from learning.pools import AffordanceBelief, Demonstration, Outcome, generate_beliefs
from learning.universe import Universe

__all__ = ["replay"]


def replay(
    universe: Universe,
    affordances: Mapping[str, Sequence[str]],
    demonstrations: Sequence[Demonstration],
    outcomes: Sequence[Outcome],
    *,
    threshold: float = 0.2,
    epsilon: float = 0.05,
    floor: float = PRUNE_FLOOR,
) -> dict[str, AffordanceBelief]:
    """Generate the pools from ``demonstrations``, then apply ``outcomes`` in order."""
    beliefs = generate_beliefs(universe, affordances, demonstrations, threshold=threshold,
                               epsilon=epsilon, floor=floor)
    for i, outcome in enumerate(outcomes):
        belief = beliefs.get(outcome.affordance)
        if belief is None:
            raise UnknownAffordance(f"outcome {i} names unknown affordance {outcome.affordance!r}",
                                    field=f"outcomes.{i}.affordance")
        belief.update(outcome.tool, outcome.affected, outcome.success)
    return beliefs
