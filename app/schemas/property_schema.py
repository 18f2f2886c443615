"""Schemas of the property schema: categories and their ordered values."""

from __future__ import annotations

from datetime import datetime

from pydantic import Field, computed_field

from app.schemas.common import Name, ReadSchema, Schema, Text, UpdateSchema
from sim.embodiment import RULES

__all__ = [
    "PropertyValueRead",
    "PropertyCategoryCreate",
    "PropertyCategoryUpdate",
    "PropertyCategoryRead",
]

Values = list[Name]


class PropertyValueRead(ReadSchema):
    id: int
    name: str
    rank: int


class PropertyCategoryCreate(Schema):
    name: Name
    ordinal: bool = Field(False, description="Values are ordered (small < medium < large).")
    description: Text = ""
    position: int | None = Field(None, ge=0, le=10_000, description="Place in the schema.")
    values: Values = Field(min_length=1, max_length=256, description="Values, in order.")
    default_value: Name | None = Field(
        None, description="Given to every existing object; required when objects exist."
    )


class PropertyCategoryUpdate(UpdateSchema):
    name: Name | None = None
    ordinal: bool | None = None
    description: Text | None = None
    position: int | None = Field(None, ge=0, le=10_000)
    values: Values | None = Field(
        None, min_length=1, max_length=256,
        description="The new ordered list; a value that objects hold cannot be dropped.",
    )


class PropertyCategoryRead(ReadSchema):
    id: int
    name: str
    ordinal: bool
    position: int
    description: str
    values: list[PropertyValueRead]
    created_at: datetime
    updated_at: datetime

    @computed_field(description="For a category relative to the PR2's embodiment: its rule, "
                                "with thresholds, and the attributes it is derived from (a "
                                "given value that contradicts them is refused unless named in "
                                "the object's overrides); null for the others.")
    @property
    def derived_from_attributes(self) -> str | None:
        return RULES.get(self.name)
