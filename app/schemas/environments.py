"""Schemas of environments."""

from __future__ import annotations

from datetime import datetime

from app.schemas.common import Name, ReadSchema, Schema, Text, UpdateSchema

__all__ = ["EnvironmentCreate", "EnvironmentUpdate", "EnvironmentRead"]


class EnvironmentCreate(Schema):
    name: Name
    description: Text = ""


class EnvironmentUpdate(UpdateSchema):
    name: Name | None = None
    description: Text | None = None


class EnvironmentRead(ReadSchema):
    id: int
    name: str
    description: str
    created_at: datetime
    updated_at: datetime
