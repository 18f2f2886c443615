"""Voting (paper 001, III-d): certainty that an object affords an action, and its label.

Certainty is the posterior weight of the models that accept the object; with uniform
weights it is the paper's fraction of agreeing models. For two-role affordances it is
the joint posterior probability that the pair succeeds.
"""

from __future__ import annotations

import numpy as np

from learning import DEFAULT_THRESHOLD
from learning.generation import check_threshold
from learning.pools import AffordanceBelief

__all__ = ["DEFAULT_THRESHOLD", "certainty", "pair_certainty", "label"]



def certainty(belief: AffordanceBelief, objects: np.ndarray, role: str = "tool") -> np.ndarray:
    """Per object: posterior weight of ``role``'s models that accept it."""
    return belief.role_vote(role, np.asarray(objects, dtype=np.int64))


def pair_certainty(belief: AffordanceBelief, tools: np.ndarray, affected: np.ndarray) -> np.ndarray:
    """``(N, M)`` joint posterior probability that tool i with affected j succeeds."""
    return belief.vote_pairs(tools, affected)


def label(values: np.ndarray | float, threshold: float = DEFAULT_THRESHOLD) -> np.ndarray:
    """Certainty to a decision: affords when certainty ≥ threshold."""
    check_threshold(threshold)
    return np.asarray(values) >= threshold
