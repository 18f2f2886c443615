"""Entropy and information gain under the noisy outcome model.

An outcome y of an experiment is predicted by each hypothesis; P(y | m) = 1 - ε when
m predicts y and ε otherwise. The paper's gain (Eq. 2),
``H(M) - Σ_y P(y) H(M | y)``, is the mutual information I(M; Y) = H(Y) - H(Y | M), and
H(Y | M) = h(ε) for every hypothesis, so the gain depends only on the posterior
probability A that the hypotheses predict success: ``h(ε + (1 - 2ε) A) - h(ε)``.
"""

from __future__ import annotations

import numpy as np

from learning.errors import InvalidParameter

__all__ = ["binary_entropy", "entropy_bits", "gain_from_vote", "predictive", "check_epsilon"]


def check_epsilon(epsilon: float) -> float:
    """Outcome noise ε must lie in [0, 0.5)."""
    if not (isinstance(epsilon, (int, float)) and 0 <= epsilon < 0.5):
        raise InvalidParameter(f"epsilon must be in [0, 0.5), not {epsilon!r}", field="epsilon")
    return float(epsilon)


def binary_entropy(p: np.ndarray | float) -> np.ndarray:
    """h(p) in bits, with h(0) = h(1) = 0."""
    p = np.clip(np.asarray(p, dtype=np.float64), 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = -(p * np.log2(p)) - ((1 - p) * np.log2(1 - p))
    return np.nan_to_num(terms, nan=0.0)


def entropy_bits(weights: np.ndarray, counts: np.ndarray | None = None) -> float:
    """Entropy of a distribution given by (unnormalised) per-item weights, optionally each
    shared by ``counts`` items."""
    w = np.asarray(weights, dtype=np.float64).reshape(-1)
    c = np.ones_like(w) if counts is None else np.asarray(counts, dtype=np.float64).reshape(-1)
    total = float(w @ c)
    if total <= 0:
        return 0.0
    p = w / total
    live = p > 0
    return float(-(c[live] * p[live] * np.log2(p[live])).sum())


def predictive(vote: np.ndarray | float, epsilon: float) -> np.ndarray:
    """P(success) of an experiment whose success the hypotheses predict with probability ``vote``."""
    return epsilon + (1 - 2 * epsilon) * np.asarray(vote, dtype=np.float64)


def gain_from_vote(vote: np.ndarray | float, epsilon: float) -> np.ndarray:
    """Information gain in bits of an experiment with posterior success vote ``vote``.

    Examples
    --------
    A perfect split of two equally weighted models teaches one bit; agreement teaches nothing:

    >>> float(gain_from_vote(0.5, 0.0)), float(gain_from_vote(1.0, 0.0))
    (1.0, 0.0)
    """
    gain = binary_entropy(predictive(vote, epsilon)) - binary_entropy(epsilon)
    return np.maximum(gain, 0.0)
