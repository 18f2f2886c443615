"""Evaluation metrics: confusion counts and the scores read off them, the trivial
baselines a learner must beat, and the measures of how much a pool still doubts.

Balanced accuracy (the mean of the recalls of "affords" and "does not afford") is the
fair score where labels are skewed: in the bundled environments most cases do not
afford, so predicting "no" everywhere scores a high plain accuracy and exactly 0.5
balanced accuracy.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from learning.belief import visible
from learning.errors import InvalidParameter
from learning.information import entropy_bits
from learning.pools import AffordanceBelief

__all__ = ["Confusion", "confusion", "baselines", "effective_models", "lower_bound",
           "distinguishable_classes", "mean_scores", "BASELINES", "Calibration",
           "calibration", "CALIBRATION_BINS"]

#: The trivial predictors: "no" everywhere, "yes" everywhere, and the majority label of
#: the training environment (per affordance).
BASELINES = ("all_no", "all_yes", "majority")


@dataclass(frozen=True)
class Confusion:
    """Counts of one binary prediction against the truth ("affords" is positive)."""

    tp: int
    fp: int
    tn: int
    fn: int

    @property
    def cases(self) -> int:
        return self.tp + self.fp + self.tn + self.fn

    @property
    def accuracy(self) -> float:
        return (self.tp + self.tn) / self.cases if self.cases else float("nan")

    @property
    def recall(self) -> float:
        """Of the cases that afford, the share predicted to (NaN when none does)."""
        positives = self.tp + self.fn
        return self.tp / positives if positives else float("nan")

    @property
    def specificity(self) -> float:
        negatives = self.tn + self.fp
        return self.tn / negatives if negatives else float("nan")

    @property
    def precision(self) -> float:
        """Of the cases predicted to afford, the share that do (NaN when none is)."""
        predicted = self.tp + self.fp
        return self.tp / predicted if predicted else float("nan")

    @property
    def balanced_accuracy(self) -> float:
        """Mean of recall and specificity; with one class only, the score on that class.

        Examples
        --------
        >>> Confusion(tp=1, fp=1, tn=7, fn=1).balanced_accuracy
        0.6875
        """
        scores = [s for s in (self.recall, self.specificity) if not math.isnan(s)]
        return sum(scores) / len(scores) if scores else float("nan")

    def as_dict(self) -> dict[str, float | int]:
        return {"cases": self.cases, "tp": self.tp, "fp": self.fp, "tn": self.tn,
                "fn": self.fn, "accuracy": self.accuracy,
                "balanced_accuracy": self.balanced_accuracy, "precision": self.precision,
                "recall": self.recall}

    def __add__(self, other: "Confusion") -> "Confusion":
        return Confusion(self.tp + other.tp, self.fp + other.fp, self.tn + other.tn,
                         self.fn + other.fn)


def confusion(truth: np.ndarray, predicted: np.ndarray) -> Confusion:
    """Confusion counts of ``predicted`` against ``truth`` (boolean arrays, one per case)."""
    truth = np.asarray(truth, dtype=bool)
    predicted = np.asarray(predicted, dtype=bool)
    if truth.shape != predicted.shape:
        raise InvalidParameter(f"{truth.shape} truths for {predicted.shape} predictions",
                               field="predicted")
    return Confusion(int((predicted & truth).sum()), int((predicted & ~truth).sum()),
                     int((~predicted & ~truth).sum()), int((~predicted & truth).sum()))


def baselines(truth: np.ndarray, training_truth: np.ndarray) -> dict[str, Confusion]:
    """The trivial predictors scored on ``truth``; ``majority`` predicts the label most
    frequent in ``training_truth`` (ties: "no").

    Examples
    --------
    >>> scores = baselines(np.array([True, False, False]), np.array([True, True, False]))
    >>> [round(scores[name].accuracy, 3) for name in BASELINES]
    [0.667, 0.333, 0.333]
    """
    truth = np.asarray(truth, dtype=bool)
    training_truth = np.asarray(training_truth, dtype=bool)
    majority = bool(training_truth.sum() * 2 > len(training_truth))
    return {"all_no": confusion(truth, np.zeros_like(truth)),
            "all_yes": confusion(truth, np.ones_like(truth)),
            "majority": confusion(truth, np.full_like(truth, majority))}


def effective_models(weights: np.ndarray, counts: np.ndarray | None = None) -> float:
    """2^entropy of a posterior: the number of equally likely models it is worth. With
    ε > 0 no model is ever ruled out, so counts barely move while this falls to ~1.

    Examples
    --------
    >>> effective_models(np.array([1.0, 1.0, 1.0, 1.0]))
    4.0
    >>> round(effective_models(np.array([1.0, 0.0, 0.0])), 6)
    1.0
    """
    return float(2.0 ** entropy_bits(weights, counts))


def lower_bound(classes: int) -> int:
    """The fewest binary experiments that can tell ``classes`` hypothesis classes apart:
    ⌈log2(classes)⌉.

    >>> [lower_bound(n) for n in (1, 2, 3, 8, 9)]
    [0, 1, 2, 3, 4]
    """
    if classes < 1:
        raise InvalidParameter(f"classes must be at least 1, not {classes}", field="classes")
    return math.ceil(math.log2(classes)) if classes > 1 else 0


def _signatures(accept: np.ndarray) -> int:
    """Distinct rows of a 0/1 (models x cases) matrix."""
    if accept.shape[0] == 0:
        return 0
    return len(np.unique(accept.astype(np.uint8), axis=0))


def distinguishable_classes(belief: AffordanceBelief, objects: np.ndarray,
                            role: str = "tool") -> int:
    """How many classes of ``role``'s models (among those a listing shows as alive) the
    available ``objects`` can tell apart: models that accept exactly the same objects (for
    ``relation``, the same relations of the ordered pairs of distinct objects) are one
    class, since no available experiment separates them."""
    objects = np.asarray(objects, dtype=np.int64)
    space = belief.space(role)
    if role == "relation":
        n = len(objects)
        tools, affected = np.nonzero(~np.eye(n, dtype=bool))
        cases = np.unique(belief.universe.relate(objects[tools], objects[affected]), axis=0)
    else:
        cases = objects
    weights = belief.model_weights(role).reshape(-1)
    alive = np.flatnonzero(visible(weights, (belief.single or belief.pair).floor))
    index = np.unravel_index(alive, space.shape) if space.shape else ()
    accept = np.ones((len(alive), len(cases)))
    for c, a in enumerate(space.accept):
        accept *= a[index[c]][:, cases[:, c]]
    return _signatures(accept)


def mean_scores(scores: Mapping[str, Confusion]) -> dict[str, float]:
    """Mean accuracy and balanced accuracy over several confusions (e.g. affordances)."""
    values = list(scores.values())
    return {"accuracy": float(np.mean([s.accuracy for s in values])),
            "balanced_accuracy": float(np.nanmean([s.balanced_accuracy for s in values]))}


#: Bins of the reliability diagram and of the expected calibration error.
CALIBRATION_BINS = 10


@dataclass(frozen=True)
class Calibration:
    """How far certainties are from the rates they claim.

    ``brier``: the mean squared difference between certainty and outcome (0 is perfect, a
    constant 0.5 scores 0.25). ``ece``: the expected calibration error, the mean over
    :data:`CALIBRATION_BINS` equal-width bins of certainty, weighted by their cases, of
    |mean certainty − share that afford|. ``bins``: per bin, ``[cases, mean certainty,
    share that afford]`` (``None`` for the last two in an empty bin): the reliability
    diagram.
    """

    brier: float
    ece: float
    bins: list[list[float | None]]

    def as_dict(self) -> dict[str, object]:
        return {"brier": self.brier, "ece": self.ece, "bins": self.bins}


def calibration(certainty: np.ndarray, truth: np.ndarray,
                bins: int = CALIBRATION_BINS) -> Calibration:
    """Brier score, expected calibration error and reliability bins of ``certainty`` (in
    [0, 1]) against the boolean ``truth``; certainty 1.0 falls in the last bin.

    >>> c = calibration(np.array([0.0, 1.0, 1.0, 0.5]), np.array([False, True, False, True]))
    >>> round(c.brier, 4), round(c.ece, 4)
    (0.3125, 0.375)
    """
    certainty = np.asarray(certainty, dtype=float)
    truth = np.asarray(truth, dtype=bool)
    if certainty.shape != truth.shape or certainty.size == 0:
        raise InvalidParameter("certainty and truth must be non-empty and of one length",
                               field="certainty")
    brier = float(np.mean((certainty - truth) ** 2))
    which = np.minimum((certainty * bins).astype(int), bins - 1)
    rows: list[list[float | None]] = []
    ece = 0.0
    for b in range(bins):
        inside = which == b
        n = int(inside.sum())
        if not n:
            rows.append([0, None, None])
            continue
        mean, rate = float(certainty[inside].mean()), float(truth[inside].mean())
        ece += n / certainty.size * abs(mean - rate)
        rows.append([n, round(mean, 6), round(rate, 6)])
    return Calibration(brier, float(ece), rows)
