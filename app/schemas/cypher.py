"""Schemas of the Cypher endpoint."""

from __future__ import annotations

from typing import Any

from pydantic import Field, JsonValue, field_validator

from app.schemas.common import ReadSchema, Schema

__all__ = ["CypherIn", "CypherRead", "AsOf", "ProjectionRead", "MAX_QUERY_CHARS",
           "MAX_PARAMETERS", "MAX_PARAMETER_VALUES", "MAX_PARAMETER_DEPTH"]

MAX_QUERY_CHARS = 20_000
MAX_PARAMETERS = 100
#: Values (list elements, map entries and scalars) all parameters together may hold, and
#: how deep lists and maps may nest in them: the engine converts them before the query's
#: timeout starts (a million-element list took 10 s).
MAX_PARAMETER_VALUES = 100_000
MAX_PARAMETER_DEPTH = 16


def _bounded(parameters: Any) -> Any:
    """``parameters`` unchanged if within the bounds; a ValueError naming the bound
    otherwise (walked without recursion, stopping at the first excess)."""
    if not isinstance(parameters, dict):
        return parameters   # the type check says what is wrong
    count, stack = 0, [(v, 1) for v in parameters.values()]
    while stack:
        value, depth = stack.pop()
        count += 1
        if count > MAX_PARAMETER_VALUES:
            raise ValueError(f"the parameters hold more than {MAX_PARAMETER_VALUES:,} "
                             "values (MAX_PARAMETER_VALUES)")
        if isinstance(value, (list, dict)):
            if depth >= MAX_PARAMETER_DEPTH:
                raise ValueError(f"the parameters nest lists and maps more than "
                                 f"{MAX_PARAMETER_DEPTH} deep (MAX_PARAMETER_DEPTH)")
            items = value.values() if isinstance(value, dict) else value
            if count + len(items) > MAX_PARAMETER_VALUES:
                raise ValueError(f"the parameters hold more than {MAX_PARAMETER_VALUES:,} "
                                 "values (MAX_PARAMETER_VALUES)")
            stack.extend((v, depth + 1) for v in items)
    return parameters


class CypherIn(Schema):
    query: str = Field(min_length=1, max_length=MAX_QUERY_CHARS,
                       description="A read-only openCypher query; `$name` refers to a "
                                   "parameter.",
                       examples=["MATCH (o:Object)-[:IN]->(:Environment {name: $env}) "
                                 "WHERE o.certainty_stack > 0.5 RETURN o.name"])
    parameters: dict[str, JsonValue] = Field(
        default_factory=dict, max_length=MAX_PARAMETERS,
        description="Values of the query's `$parameters`: always values, never Cypher text; "
                    f"at most {MAX_PARAMETER_VALUES:,} values in all, lists and maps nested "
                    f"at most {MAX_PARAMETER_DEPTH} deep.",
        examples=[{"env": "breakfast"}])

    @field_validator("parameters", mode="before")
    @classmethod
    def _within_bounds(cls, value: Any) -> Any:
        return _bounded(value)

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
