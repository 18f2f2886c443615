"""Schemas of the Cypher endpoint."""

from __future__ import annotations

from typing import Any

from pydantic import Field, JsonValue

from app.schemas.common import ReadSchema, Schema

__all__ = ["CypherIn", "CypherRead", "AsOf", "ProjectionRead", "MAX_QUERY_CHARS",
           "MAX_PARAMETERS"]

MAX_QUERY_CHARS = 20_000
MAX_PARAMETERS = 100


class CypherIn(Schema):
    query: str = Field(min_length=1, max_length=MAX_QUERY_CHARS,
                       description="A read-only openCypher query; `$name` refers to a "
                                   "parameter.",
                       examples=["MATCH (o:Object)-[:IN]->(:Environment {name: $env}) "
                                 "WHERE o.certainty_stack > 0.5 RETURN o.name"])
    parameters: dict[str, JsonValue] = Field(
        default_factory=dict, max_length=MAX_PARAMETERS,
        description="Values of the query's `$parameters`: always values, never Cypher text.",
        examples=[{"env": "breakfast"}])
    limit: int | None = Field(None, ge=1, description="At most this many rows (default and "
                              "largest: the row cap, AKG_CYPHER_MAX_ROWS); more sets "
                              "`truncated`.")
    timeout_ms: int | None = Field(None, ge=1, description="Time limit (default "
                                   "AKG_CYPHER_TIMEOUT_MS, at most AKG_CYPHER_MAX_TIMEOUT_MS).")


class AsOf(ReadSchema):
    version: int = Field(description="The projection's snapshot number (rises with changes).")
    store: str = Field(description="Digest of the store state the snapshot reflects.")
    built_at: str


class CypherRead(ReadSchema):
    columns: list[str]
    rows: list[list[Any]] = Field(description="Nodes as {id, labels, properties}; "
                                  "relationships as {id, type, start, end, properties}; "
                                  "paths as {nodes, relationships}.")
    truncated: bool
    as_of: AsOf
    elapsed_ms: float


class ProjectionRead(ReadSchema):
    as_of: AsOf
    kind: str = Field(description="full: rebuilt; update: changed in place.")
    elapsed_ms: float = Field(description="Time the last build or update took.")
    counts: dict[str, int] = Field(description="Nodes per label, relationships per type.")
    changes: dict[str, int] = Field(description="An update's size: objects whose certainty "
                                    "moved, actions, experiments and models re-written.")
    models: dict[str, list[int]] = Field(
        description="Per pool: [models projected, models in the pool].")
    certainty_columns: dict[str, str] = Field(
        description="The Object property holding each affordance's certainty.")
    model_floor: float
    model_cap: int
