"""Schemas of the caller's identity."""

from __future__ import annotations

from typing import Literal

from app.schemas.common import ReadSchema

__all__ = ["WhoAmI"]


class WhoAmI(ReadSchema):
    name: str
    authenticated: bool
    #: Granted scopes, with those they imply (admin gives write, robot and read).
    scopes: list[str]
    #: The actor a robot key acts as.
    actor: str | None = None
    #: Whether reads need a key here ("key") or not ("open").
    read_access: Literal["open", "key"]
