"""When to stop experimenting: nothing left to distinguish, or too little to learn."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from learning.errors import InvalidParameter
from learning.pools import AffordanceBelief
from learning.selection import Excluded, candidate_table, select_experiments

__all__ = ["StopDecision", "should_stop", "MIN_GAIN", "MAX_TRIALS", "distinguishable"]

#: Default minimum information gain (bits) for an experiment to be worth running.
MIN_GAIN = 0.01
#: Default cap on how often one case (affordance, tool, affected) is tried: as often as
#: ``akg calibrate`` tries each case for the ground truth. A case's information gain sees
#: only the vote on it, so where the posterior stays split on it (no hypothesis fits the
#: evidence) it never falls however often the case was tried.
MAX_TRIALS = 3
_DECIDED = 1e-9


@dataclass(frozen=True)
class StopDecision:
    stop: bool
    reason: str
    best_gain: float


def distinguishable(belief: AffordanceBelief, objects: np.ndarray,
                    excluded: np.ndarray | None = None) -> bool:
    """Whether the surviving hypotheses still disagree on some available experiment (not
    among the ``excluded`` cases)."""
    _, _, vote = candidate_table(belief, objects, excluded)
    return bool(np.any((vote > _DECIDED) & (vote < 1 - _DECIDED)))


def should_stop(beliefs: Mapping[str, AffordanceBelief], objects: np.ndarray,
                min_gain: float = MIN_GAIN, exclude: Excluded | None = None) -> StopDecision:
    """Stop when every pool holds one distinguishable class on the available objects, or
    when the best experiment would teach less than ``min_gain`` bits (cases in
    ``exclude`` are not available)."""
    if not (isinstance(min_gain, (int, float)) and min_gain >= 0):
        raise InvalidParameter(f"min_gain must be ≥ 0, not {min_gain!r}", field="min_gain")
    exclude = exclude or {}
    if not any(distinguishable(b, objects, exclude.get(name)) for name, b in beliefs.items()):
        return StopDecision(True, "one distinguishable class per pool", 0.0)
    best = select_experiments(beliefs, objects, 1, exclude)
    gain = best[0].gain if best else 0.0
    if gain < min_gain:
        return StopDecision(True, f"best gain {gain:.4f} bits is below {min_gain}", gain)
    return StopDecision(False, "experiments left to learn from", gain)
