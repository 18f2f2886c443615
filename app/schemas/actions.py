"""Schemas of actions: observed instances of affordances."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import Field

from app.schemas.common import Id, JSONObject, Name, ReadSchema, Schema, UpdateSchema, UTCTimestamp

__all__ = ["ActionCreate", "ActionUpdate", "ActionRead", "ActionSource"]

ActionSource = Literal["demonstration", "experiment"]


class ActionCreate(Schema):
    affordance_id: Id
    actor_id: Id
    tool_id: Id
    affected_id: Id | None = Field(None, description="Required when the affordance has that role.")
    environment_id: Id | None = Field(None, description="Defaults to the tool's environment.")
    source: ActionSource
    success: bool = True
    started_at: UTCTimestamp | None = None
    ended_at: UTCTimestamp | None = None
    effects: JSONObject = Field(default_factory=dict, description="Measured effects.")
    external_id: Name | None = Field(
        None, description="Your own unique id for this action; sending it twice answers 409."
    )


class ActionUpdate(UpdateSchema):
    nullable = frozenset({"affected_id", "started_at", "ended_at", "external_id"})

    affordance_id: Id | None = None
    actor_id: Id | None = None
    tool_id: Id | None = None
    affected_id: Id | None = None
    environment_id: Id | None = None
    source: ActionSource | None = None
    success: bool | None = None
    started_at: UTCTimestamp | None = None
    ended_at: UTCTimestamp | None = None
    effects: JSONObject | None = None
    external_id: Name | None = None


class ActionRead(ReadSchema):
    id: int
    external_id: str | None
    affordance_id: int
    affordance: str
    actor_id: int
    actor: str
    tool_id: int
    tool: str
    affected_id: int | None
    affected: str | None
    environment_id: int
    environment: str
    source: str
    success: bool
    started_at: datetime | None
    ended_at: datetime | None
    recorded_at: datetime
    effects: dict
