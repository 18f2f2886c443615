"""When to stop experimenting: nothing left to distinguish, or too little to learn."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from learning.errors import InvalidParameter
from learning.pools import AffordanceBelief
from learning.selection import candidate_table, select_experiments

__all__ = ["StopDecision", "should_stop", "MIN_GAIN", "distinguishable"]

#: Default minimum information gain (bits) for an experiment to be worth running.
MIN_GAIN = 0.01
_DECIDED = 1e-9


@dataclass(frozen=True)
class StopDecision:
    stop: bool
    reason: str
    best_gain: float


def distinguishable(belief: AffordanceBelief, objects: np.ndarray) -> bool:
    """Whether the surviving hypotheses still disagree on some available experiment."""
    _, _, vote = candidate_table(belief, objects)
    return bool(np.any((vote > _DECIDED) & (vote < 1 - _DECIDED)))


def should_stop(beliefs: Mapping[str, AffordanceBelief], objects: np.ndarray,
                min_gain: float = MIN_GAIN) -> StopDecision:
    """Stop when every pool holds one distinguishable class on the available objects, or
    when the best experiment would teach less than ``min_gain`` bits."""
    if not (isinstance(min_gain, (int, float)) and min_gain >= 0):
        raise InvalidParameter(f"min_gain must be ≥ 0, not {min_gain!r}", field="min_gain")
    if not any(distinguishable(b, objects) for b in beliefs.values()):
        return StopDecision(True, "one distinguishable class per pool", 0.0)
    best = select_experiments(beliefs, objects, 1)
    gain = best[0].gain if best else 0.0
    if gain < min_gain:
        return StopDecision(True, f"best gain {gain:.4f} bits is below {min_gain}", gain)
    return StopDecision(False, "experiments left to learn from", gain)
