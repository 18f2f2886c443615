"""Shared schema pieces: the base classes, constrained names and ids, JSON documents, pages."""

from __future__ import annotations

import json
import math
from datetime import datetime, timezone
from typing import Annotated, Any, ClassVar, Generic, TypeVar

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Field,
    StringConstraints,
    ValidationInfo,
    field_validator,
)
from pydantic_core import PydanticCustomError

from app.bounds import MAX_PAGE_SIZE
from graph.names import normal_name

__all__ = [
    "Schema",
    "ReadSchema",
    "UpdateSchema",
    "Name",
    "MAX_NAME_LENGTH",
    "Text",
    "Id",
    "JSONObject",
    "UTCTimestamp",
    "Page",
    "MAX_ID",
    "MAX_PAGE_SIZE",
    "MAX_JSON_BYTES",
]

MAX_NAME_LENGTH = 128
#: Ids are 32-bit on every backend.
MAX_ID = 2**31 - 1
MAX_JSON_BYTES = 256 * 1024
_MAX_DEPTH = 32


def _printable(value: str) -> str:
    if not value.isprintable():
        raise PydanticCustomError("printable", "must not contain control characters")
    return value


def _no_nul(value: str) -> str:
    # PostgreSQL refuses NUL in text; refuse it for every backend alike.
    if "\x00" in value:
        raise PydanticCustomError("no_nul", "must not contain NUL characters")
    return value


def _nfc(value: str) -> str:
    value = normal_name(value)
    # A few characters grow under NFC (their composed forms are excluded); names are
    # stored in 128 characters on every backend.
    if len(value) > MAX_NAME_LENGTH:
        raise PydanticCustomError(
            "string_too_long", "at most {max_length} characters in Unicode NFC",
            {"max_length": MAX_NAME_LENGTH})
    return value


#: A name: stripped, printable, in Unicode NFC (``Cafe\u0301`` is stored as ``Café``).
#: Names of property categories, environments, objects (in their environment),
#: affordances and actors are unique, and found, regardless of case and normalisation.
Name = Annotated[
    str,
    StringConstraints(strip_whitespace=True, min_length=1, max_length=MAX_NAME_LENGTH),
    AfterValidator(_printable),
    AfterValidator(_nfc),
]
Text = Annotated[str, StringConstraints(max_length=10_000), AfterValidator(_no_nul)]
Id = Annotated[int, Field(ge=1, le=MAX_ID)]


def _check_json(value: Any, depth: int = 0) -> None:
    if depth > _MAX_DEPTH:
        raise PydanticCustomError("json_depth", "nested deeper than {depth} levels", {"depth": _MAX_DEPTH})
    if isinstance(value, float) and not math.isfinite(value):
        raise PydanticCustomError("json_finite", "numbers must be finite (no NaN or Infinity)")
    if isinstance(value, str):
        _no_nul(value)
    elif isinstance(value, dict):
        for key, item in value.items():
            _no_nul(key)
            _check_json(item, depth + 1)
    elif isinstance(value, list):
        for item in value:
            _check_json(item, depth + 1)


def _json_document(value: dict[str, Any]) -> dict[str, Any]:
    _check_json(value)
    if len(json.dumps(value)) > MAX_JSON_BYTES:
        raise PydanticCustomError("json_size", "larger than {size} bytes", {"size": MAX_JSON_BYTES})
    return value


#: A JSON object that every backend can store: finite numbers, no NUL, bounded size.
JSONObject = Annotated[dict[str, Any], AfterValidator(_json_document)]


def _to_utc(value: datetime) -> datetime:
    try:
        if value.tzinfo is None:
            return value.replace(tzinfo=timezone.utc)
        return value.astimezone(timezone.utc)
    except OverflowError as error:
        raise PydanticCustomError("datetime_range", "outside the representable range") from error


#: A timestamp; one without a zone is taken as UTC.
UTCTimestamp = Annotated[datetime, AfterValidator(_to_utc)]


class Schema(BaseModel):
    """Base of request schemas: unknown fields are errors, so typos are named, not ignored."""

    model_config = ConfigDict(extra="forbid", from_attributes=True)


class ReadSchema(BaseModel):
    """Base of response schemas, read from ORM objects."""

    model_config = ConfigDict(from_attributes=True)


class UpdateSchema(Schema):
    """Base of PATCH schemas: a field may be left out; ``null`` only where it means something."""

    nullable: ClassVar[frozenset[str]] = frozenset()

    @field_validator("*", mode="before")
    @classmethod
    def _not_null(cls, value: Any, info: ValidationInfo) -> Any:
        if value is None and info.field_name not in cls.nullable:
            raise PydanticCustomError("not_nullable", "may be left out, but not null")
        return value

    def changes(self) -> dict[str, Any]:
        """The fields the client sent, and their values."""
        return {name: getattr(self, name) for name in self.model_fields_set}


T = TypeVar("T")


class Page(BaseModel, Generic[T]):
    """One page of a list: ``items``, the ``total`` that match, and the window asked for."""

    items: list[T]
    total: int
    limit: int
    offset: int
