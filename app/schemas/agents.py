"""Schemas of affordances and actors."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import Field

from app.schemas.common import Name, ReadSchema, Schema, Text, UpdateSchema

__all__ = [
    "AffordanceCreate",
    "AffordanceUpdate",
    "AffordanceRead",
    "ActorCreate",
    "ActorUpdate",
    "ActorRead",
    "ActorKind",
]

Role = Literal["tool", "affected"]
Roles = list[Role]
ActorKind = Literal["human", "robot"]
_ROLES_DOC = '["tool"] (carry, place) or ["tool", "affected"] (stack, insert).'
_PRESUPPOSES_DOC = ("The single-role affordance this one's action begins with: place, stack "
                    "and insert begin by carrying the tool. A failure before the tool was let "
                    "go (effects.failure too_wide, slipped, ...) is then not evidence about "
                    "this affordance's models, and its certainty is the product of both votes.")


class AffordanceCreate(Schema):
    name: Name
    roles: Roles = Field(description=_ROLES_DOC, min_length=1, max_length=2)
    description: Text = ""
    presupposes: Name | None = Field(None, description=_PRESUPPOSES_DOC)


class AffordanceUpdate(UpdateSchema):
    nullable = frozenset({"presupposes"})

    name: Name | None = None
    roles: Roles | None = Field(None, description=_ROLES_DOC, min_length=1, max_length=2)
    description: Text | None = None
    presupposes: Name | None = Field(
        None, description=_PRESUPPOSES_DOC + " null: presuppose nothing. Changing it rebuilds "
        "the posterior from the recorded evidence.")


class AffordanceRead(ReadSchema):
    id: int
    name: str
    roles: list[str]
    description: str
    presupposes: str | None = Field(validation_alias="presupposes_name")
    created_at: datetime
    updated_at: datetime


class ActorCreate(Schema):
    name: Name
    kind: ActorKind
    embodiment: Name | Literal[""] = Field("", description="For example pr2-right-arm.")


class ActorUpdate(UpdateSchema):
    name: Name | None = None
    kind: ActorKind | None = None
    embodiment: Name | Literal[""] | None = None


class ActorRead(ReadSchema):
    id: int
    name: str
    kind: str
    embodiment: str
    created_at: datetime
    updated_at: datetime
