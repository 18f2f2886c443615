"""Schemas of ground-truth labels and evaluations."""

from __future__ import annotations

from pydantic import Field

from app.schemas.common import Name, ReadSchema, Schema
from learning.voting import DEFAULT_THRESHOLD

__all__ = ["LabelIn", "GroundTruthIn", "LabelRead", "EvaluateIn", "AccuracyRead", "EvaluateRead"]

Rate = float


class LabelIn(Schema):
    affordance: Name
    tool: Name = Field(description="Object name in the environment.")
    affected: Name | None = None
    label: bool
    rate: float | None = Field(None, ge=0, le=1, allow_inf_nan=False,
                               description="Measured success rate behind the label.")


class GroundTruthIn(Schema):
    environment: Name
    labels: list[LabelIn] = Field(min_length=1, max_length=100_000)
    source: Name = "manual"


class LabelRead(ReadSchema):
    affordance: str
    tool: str
    affected: str | None
    label: bool
    rate: float | None
    source: str


class EvaluateIn(Schema):
    environment: Name
    affordances: list[Name] | None = Field(None, min_length=1)
    threshold: float = Field(DEFAULT_THRESHOLD, gt=0, le=1, allow_inf_nan=False)
    labels: list[LabelIn] | None = Field(
        None, min_length=1, description="Labels to score against; stored ground truth if left out.")


class AccuracyRead(ReadSchema):
    affordance: str
    environment: str
    cases: int
    correct: int
    accuracy: float
    true_positive: int
    false_positive: int
    true_negative: int
    false_negative: int
    brier: float = Field(description="Mean squared difference of certainty and label.")
    ece: float = Field(description="Expected calibration error over 10 bins of certainty.")
    reliability: list[list[float | None]] = Field(
        description="Per bin of certainty (0–0.1, …, 0.9–1): [cases, mean certainty, share "
                    "that afford]; the reliability diagram.")


class EvaluateRead(ReadSchema):
    threshold: float
    results: list[AccuracyRead]
