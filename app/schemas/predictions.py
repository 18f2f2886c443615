"""Schemas of predictions: certainty, label and explanation per affordance."""

from __future__ import annotations

from pydantic import Field, model_validator

from app.schemas.common import Name, ReadSchema, Schema

__all__ = ["AdHocObject", "PredictIn", "ObjectPrediction", "PairPrediction",
           "AffordancePrediction", "PredictRead"]


class AdHocObject(Schema):
    """An object unknown to the store, given by its properties."""

    name: Name
    properties: dict[Name, Name]


class PredictIn(Schema):
    environment: Name | None = Field(None, description="Predict for this environment's objects.")
    objects: list[AdHocObject] | None = Field(None, min_length=1, max_length=1000)
    affordances: list[Name] | None = Field(None, min_length=1)
    threshold: float = Field(0.33, gt=0, le=1, allow_inf_nan=False)
    top_pairs: int = Field(20, ge=1, le=10_000, description="Pairs listed per two-role affordance.")

    @model_validator(mode="after")
    def _one_source(self) -> "PredictIn":
        if (self.environment is None) == (self.objects is None):
            raise ValueError("give exactly one of environment and objects")
        return self


class ObjectPrediction(ReadSchema):
    name: str
    object_id: int | None
    certainty: float
    affords: bool
    explanation: str


class PairPrediction(ReadSchema):
    tool: str
    affected: str
    certainty: float
    affords: bool
    explanation: str


class AffordancePrediction(ReadSchema):
    affordance: str
    roles: list[str]
    objects: list[ObjectPrediction] = Field(
        description="Single-role: each object. Two-role: each object's certainty as a tool.")
    pairs: list[PairPrediction] = Field(default_factory=list)


class PredictRead(ReadSchema):
    threshold: float
    affordances: list[AffordancePrediction]
