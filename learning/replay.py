"""Replay: the same demonstrations and outcomes always rebuild the same posterior,
pools grown where the outcomes called for it included (:mod:`learning.growth`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from learning.belief import PRUNE_FLOOR
from learning.errors import UnknownAffordance
from learning.growth import grow, should_try
from learning.pools import AffordanceBelief, Demonstration, Outcome, generate_beliefs
from learning.universe import Universe

__all__ = ["replay", "after_outcome"]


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
    """Generate the pools from ``demonstrations``, then apply ``outcomes`` in order; after
    each, a pool its best model no longer explains grows (:func:`after_outcome`)."""
    beliefs = generate_beliefs(universe, affordances, demonstrations, threshold=threshold,
                               epsilon=epsilon, floor=floor)
    applied: dict[str, list[Outcome]] = {name: [] for name in beliefs}
    shown = {name: [d for d in demonstrations if d.affordance == name] for name in beliefs}
    for i, outcome in enumerate(outcomes):
        belief = beliefs.get(outcome.affordance)
        if belief is None:
            raise UnknownAffordance(f"outcome {i} names unknown affordance {outcome.affordance!r}",
                                    field=f"outcomes.{i}.affordance")
        belief.update(outcome.tool, outcome.affected, outcome.success)
        applied[outcome.affordance].append(outcome)
        beliefs[outcome.affordance] = after_outcome(
            belief, shown[outcome.affordance], applied[outcome.affordance], threshold) or belief
    return beliefs


def after_outcome(belief: AffordanceBelief, demonstrations: Sequence[Demonstration],
                  outcomes: Sequence[Outcome], threshold: float) -> AffordanceBelief | None:
    """The grown belief when ``belief``, with ``outcomes`` (all of its affordance, in
    order) applied, is poorly explained and growing changes a pool; else None (an attempt
    is still marked on ``belief.grown_at``). The one rule both a replay and an outcome
    recorded online follow."""
    n = len(outcomes)
    if not should_try(belief, n):
        return None
    belief.grown_at = n
    grown = grow(belief, demonstrations, outcomes, threshold)
    if grown is not None:
        grown.grown_at = n
    return grown
