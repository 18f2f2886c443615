"""Object requests: the ideal object a person is asked to bring (issue 37, part 3)."""

from __future__ import annotations

from datetime import datetime
from typing import Literal

from pydantic import Field

from app.schemas.common import Id, ReadSchema, Schema

RequestStatus = Literal["open", "fulfilled", "cancelled"]


class RoleRequest(ReadSchema):
    values: dict[str, str] = Field(description="The ideal values, one per category.")
    alternatives: dict[str, list[str]] = Field(
        description="Per category, the values any of which teaches the same (every model "
        "of the pools accepts or rejects them alike): an object with one of each fulfils "
        "the request.")


class ObjectRequestRead(ReadSchema):
    id: int = Field(description="The ideal-object experiment the request is.")
    affordance: str
    environment_id: int | None
    roles: dict[str, RoleRequest]
    relations: dict[str, str] | None = Field(
        description="For two roles: the relations of the pair the request implies.")
    gain: float = Field(description="Expected information gain of trying it (bits).")
    p_success: float
    status: RequestStatus = Field(
        description="open: no object yet; fulfilled: objects given, the experiment is now "
        "one on available objects that robots claim with POST /experiments/next; cancelled.")
    tool_id: int | None
    affected_id: int | None
    created_at: datetime


class FulfilIn(Schema):
    tool_id: Id = Field(description="The object brought for the tool role.")
    affected_id: Id | None = Field(None, description="For two roles: the affected object.")
