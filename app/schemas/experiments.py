"""Schemas of experiments: selection, claims under leases, outcomes."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import Field

from app.schemas.common import Id, JSONObject, Name, ReadSchema, Schema
from learning.stopping import MAX_TRIALS
from learning.strategies import STRATEGIES

__all__ = ["SelectIn", "ExperimentRead", "ClaimIn", "ClaimNextIn", "OutcomeIn", "OutcomeRead"]

Strategy = Literal[STRATEGIES]  # type: ignore[valid-type]


class SelectIn(Schema):
    environment: Name = Field(description="Environment whose objects are available.")
    strategy: Strategy = "info_gain"
    mode: Literal["available", "ideal"] = Field(
        "available", description="available: among the environment's objects; ideal: the "
        "property combination that would teach most, over all combinations.")
    k: int = Field(1, ge=1, le=100)
    affordances: list[Name] | None = Field(None, min_length=1)
    seed: int = Field(0, ge=0, le=2**31 - 1, description="For the random strategy.")
    max_trials: int | None = Field(
        MAX_TRIALS, ge=1, le=100_000,
        description="Leave out cases (affordance, tool, affected) with this many recorded "
        "outcomes of experiments already; null: no cap.")


class ExperimentRead(ReadSchema):
    id: int
    affordance: str
    environment_id: int | None
    tool_id: int | None
    tool: str | None
    affected_id: int | None
    affected: str | None
    ideal: dict[str, Any] | None
    strategy: str
    mode: str
    gain: float
    p_success: float
    informs: list[str]
    status: str
    claimed_by: str | None
    lease_expires_at: datetime | None
    action_id: int | None
    success: bool | None = Field(None, description="The outcome, once there is one.")
    created_at: datetime


class ClaimIn(Schema):
    actor: Name
    ttl_seconds: float = Field(60.0, gt=0, le=86_400, allow_inf_nan=False)


class ClaimNextIn(ClaimIn):
    environment: Name | None = Field(None, description="Only experiments in this environment.")


class OutcomeIn(Schema):
    actor: Name
    success: bool
    effects: JSONObject = Field(default_factory=dict)
    tool_id: Id | None = Field(None, description="For ideal-object experiments: the object used.")
    affected_id: Id | None = None


class OutcomeRead(ReadSchema):
    experiment: ExperimentRead
    action_id: int
    pools: list[dict[str, Any]]
