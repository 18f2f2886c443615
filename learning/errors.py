"""The learning core's exception tree, rooted at :class:`LearningError`."""

from __future__ import annotations

__all__ = [
    "LearningError",
    "EmptyDemonstrations",
    "UnknownValue",
    "MissingCategory",
    "InvalidParameter",
    "EmptyPool",
    "UnknownAffordance",
    "PoolTooLarge",
]


class LearningError(Exception):
    """Root of every error the learning core raises; ``field`` names the offending input."""

    def __init__(self, detail: str, *, field: str | None = None) -> None:
        super().__init__(detail)
        self.detail = detail
        self.field = field


class EmptyDemonstrations(LearningError):
    """Hypotheses cannot be generated for an affordance without demonstrations."""


class UnknownValue(LearningError):
    """An object names a category or value the universe does not have."""


class MissingCategory(LearningError):
    """An object lacks a value for one of the universe's categories."""


class InvalidParameter(LearningError):
    """A numeric parameter (noise, threshold, k, ...) is outside its range."""


class EmptyPool(LearningError):
    """Every hypothesis has been ruled out (all posterior weight is gone)."""


class UnknownAffordance(LearningError):
    """An experiment or query names an affordance the belief does not hold."""


class PoolTooLarge(LearningError):
    """A pool has more models than an enumeration over it may visit; ``size`` says how many."""

    def __init__(self, detail: str, *, size: int, field: str | None = None) -> None:
        super().__init__(detail, field=field)
        self.size = size
