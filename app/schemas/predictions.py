"""Schemas of predictions: certainty, label and explanation per affordance."""

from __future__ import annotations

from pydantic import Field, model_validator

from app.bounds import MAX_RANKED_PAIRS
from app.schemas.common import Name, ReadSchema, Schema
from app.schemas.objects import ObjectAttributes, Overrides
from learning import DEFAULT_THRESHOLD

__all__ = ["AdHocObject", "PredictIn", "ObjectPrediction", "PairPrediction",
           "AffordancePrediction", "PredictRead", "MAX_OBJECTS", "MAX_TOP_PAIRS",
           "MAX_RANKED_PAIRS"]

#: Ad-hoc objects one request may give.
MAX_OBJECTS = 1000
#: Pairs one request may list per two-role affordance.
MAX_TOP_PAIRS = 1000


class AdHocObject(Schema):
    """An object unknown to the store, given by its properties and, optionally, the physical
    attributes of an object's create: the embodiment-relative values they decide (size,
    weight, height, base, top) are then derived where left out and checked where given, as
    for a stored object. Without attributes, ``base`` and ``top``, when left out, are
    derived from the shape alone (a pole rolls, a sphere too, a cube is steady and level; an
    object lying along the table needs them given or its dimensions)."""

    name: Name
    properties: dict[Name, Name]
    attributes: ObjectAttributes = Field(default_factory=ObjectAttributes)
    overrides: Overrides = Field(default_factory=list)


class PredictIn(Schema):
    environment: Name | None = Field(None, description="Predict for this environment's objects.")
    objects: list[AdHocObject] | None = Field(
        None, min_length=1, max_length=MAX_OBJECTS,
        description=f"Ad-hoc objects (at most {MAX_OBJECTS}; with a two-role affordance, "
                    f"at most {MAX_RANKED_PAIRS:,} ordered pairs of them).")
    affordances: list[Name] | None = Field(None, min_length=1)
    threshold: float = Field(DEFAULT_THRESHOLD, gt=0, le=1, allow_inf_nan=False)
    top_pairs: int = Field(20, ge=1, le=MAX_TOP_PAIRS,
                           description="Pairs listed per two-role affordance.")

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
