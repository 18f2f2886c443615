"""Schemas of the learning workflow: demonstrations, hypothesis generation, pools, models."""

from __future__ import annotations

from datetime import datetime

from pydantic import Field

from app.schemas.common import JSONObject, Name, ReadSchema, Schema

__all__ = [
    "DemonstrationIn",
    "DemonstrationBatch",
    "GenerateIn",
    "PoolRead",
    "GenerateRead",
    "ModelRead",
    "HistoryPoint",
]

Probability = float


class DemonstrationIn(Schema):
    """A successful action shown by a person, named as in the graph."""

    affordance: Name
    actor: Name
    environment: Name
    tool: Name = Field(description="Object name in the environment.")
    affected: Name | None = Field(None, description="Required for stack and insert.")
    effects: JSONObject = Field(default_factory=dict)
    external_id: Name | None = None


class DemonstrationBatch(Schema):
    items: list[DemonstrationIn] = Field(min_length=1, max_length=1000)


class GenerateIn(Schema):
    affordances: list[Name] | None = Field(
        None, min_length=1, description="Affordance names; all with demonstrations if left out.")
    threshold: float = Field(0.2, gt=0, le=1, allow_inf_nan=False,
                             description="Salience threshold on P(value | affordance).")
    epsilon: float = Field(0.05, ge=0, lt=0.5, allow_inf_nan=False,
                           description="Outcome noise: P(observation the model did not predict).")


class PoolRead(ReadSchema):
    affordance: str
    role: str
    size: int
    entropy_bits: float
    power_set: int
    salient_super_set: int
    consistent: int
    epsilon: float
    threshold: float
    evidence: int = Field(description="Outcomes folded into the posterior since generation.")
    updated_at: datetime


class GenerateRead(ReadSchema):
    pools: list[PoolRead]
    replayed_outcomes: dict[str, int]
    skipped: list[str] = Field(description="Affordances without demonstrations.")


class HistoryPoint(ReadSchema):
    at: datetime
    event: str
    experiment_id: int | None
    size: int
    entropy_bits: float


class ModelRead(ReadSchema):
    id: int
    affordance: str
    role: str
    flat_index: int
    logic: str
    requires: dict[str, list[str]]
    weight: float
    weight_history: list[float] | None = Field(
        None, description="With ?history=true: the weight after generation and each outcome.")
