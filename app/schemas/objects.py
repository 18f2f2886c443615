"""Schemas of objects: property values by category name, and physical attributes."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any

from pydantic import ConfigDict, Field, PositiveFloat, StrictBool, model_validator

from app.schemas.common import Id, Name, ReadSchema, Schema, UpdateSchema, _json_document

__all__ = ["Overrides", "ObjectAttributes", "ObjectCreate", "ObjectUpdate", "ObjectRead", "ObjectBulkCreate"]

Metres = Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)]

Properties = Annotated[
    dict[Name, Name],
    Field(description='One value per category, e.g. {"size": "small", "weight": "light"}. The '
                      'embodiment-relative ones (size, weight, height, base, top: see GET '
                      '/property-categories for their rules) may be left out where the '
                      'attributes decide them, and are then derived; a given one that '
                      'contradicts the attributes is refused unless named in overrides.',
          max_length=256),
]

Overrides = Annotated[
    list[Name],
    Field(description='Embodiment-relative categories whose given value is kept although the '
                      'attributes derive another (e.g. ["size"] for a slippery jar the PR2 '
                      'cannot hold); they are not derived again when the attributes change.',
          max_length=16),
]


class ObjectAttributes(Schema):
    """Physical attributes for the simulator; further keys are kept as given."""

    model_config = ConfigDict(extra="allow")

    dimensions_m: list[Metres] | None = Field(
        None, min_length=3, max_length=3, description="Bounding box x, y, z in metres (z up)."
    )
    mass_kg: PositiveFloat | None = Field(None, le=10_000, allow_inf_nan=False)
    filled: StrictBool | None = Field(
        None, description="A container filled to the rim (a jar of rice, a full box): the "
                          "simulator builds it solid to its outline, so nothing fits in it; "
                          "mass_kg includes the contents.")

    @model_validator(mode="after")
    def _extras_are_json(self) -> "ObjectAttributes":
        _json_document(dict(self.__pydantic_extra__ or {}))
        return self

    def as_document(self) -> dict[str, Any]:
        return self.model_dump(exclude_none=True, mode="json")


class ObjectCreate(Schema):
    name: Name
    environment_id: Id
    properties: Properties
    attributes: ObjectAttributes = Field(default_factory=ObjectAttributes)
    overrides: Overrides = Field(default_factory=list)


class ObjectBulkCreate(Schema):
    """A batch written all or nothing."""

    items: list[ObjectCreate] = Field(min_length=1, max_length=1000)


class ObjectUpdate(UpdateSchema):
    name: Name | None = None
    environment_id: Id | None = None
    properties: Properties | None = Field(
        None, description="Only the categories to change."
    )
    attributes: ObjectAttributes | None = Field(None, description="Replaces the attributes.")
    overrides: Overrides | None = Field(None, description="Replaces the overrides.")


class ObjectRead(ReadSchema):
    id: int
    name: str
    environment_id: int
    environment: str
    properties: dict[str, str]
    attributes: dict[str, Any]
    overrides: list[str] = Field(
        description="Embodiment-relative categories whose value was given against the "
                    "attributes' rule and is kept.")
    created_at: datetime
    updated_at: datetime
