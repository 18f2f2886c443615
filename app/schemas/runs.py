"""Schemas of background learning runs."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import Field

from app.schemas.common import Name, ReadSchema, Schema
from learning.executors import EXECUTORS, MAX_POSE_NOISE
from learning.stopping import MAX_TRIALS
from learning.strategies import STRATEGIES

__all__ = ["RunIn", "RunRead"]


class RunIn(Schema):
    environment: Name
    actor: Name = Field("pr2", description="The robot the run's experiments are recorded for.")
    strategy: Literal[STRATEGIES] = "info_gain"  # type: ignore[valid-type]
    executor: Literal[EXECUTORS] = Field(  # type: ignore[valid-type]
        "table", description="table: stored ground truth; sim: the simulated PR2, a fresh "
        "scene per experiment; sim-scene: the simulated PR2 in one persistent scene, each "
        "experiment preceded by its set-up plan.")
    max_experiments: int = Field(50, ge=1, le=100_000)
    min_gain: float = Field(0.01, ge=0, le=1, allow_inf_nan=False)
    max_trials: int | None = Field(
        MAX_TRIALS, ge=1, le=100_000,
        description="How often one case (affordance, tool, affected) may be tried, outcomes "
        "recorded before the run included; null: no cap. Where no hypothesis fits the "
        "evidence, information gain can stay high on a few cases for good.")
    noise: float = Field(0.0, ge=0, le=0.5, allow_inf_nan=False,
                         description="table: probability of flipping an outcome; sim: pose "
                                     "noise of the objects' start positions in metres "
                                     f"(≤ {MAX_POSE_NOISE}).")
    seed: int = Field(0, ge=0, le=2**31 - 1)
    pace_seconds: float = Field(0.0, ge=0, le=60, allow_inf_nan=False)
    ideal_objects: bool = Field(
        False, description="sim executor only: when the ideal object (the property "
        "values whose experiment would teach most, whether or not such an object exists) "
        "would teach more than any available object, build an object with those values and "
        "physically consistent attributes (drawn from sim.rooms' priors), add it to the "
        "environment and try it; the stopping rule then counts the ideal object's gain.")


class RunRead(ReadSchema):
    id: int
    environment: str
    actor: str
    strategy: str
    executor: str
    max_experiments: int
    min_gain: float
    max_trials: int | None
    noise: float
    seed: int
    ideal_objects: bool
    status: str
    cancel_requested: bool
    experiments_done: int
    last_gain: float | None
    result: dict[str, Any] | None
    error: str | None
    created_at: datetime
    updated_at: datetime
