"""Schemas of task plans (the tray task) and their execution."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import Field

from app.schemas.common import Name, ReadSchema, Schema
from app.schemas.equivalences import UnavailableIn
from learning.equivalence import THETA
from learning.voting import DEFAULT_THRESHOLD
from planner.options import DEFAULT_ENGINE, ENGINES, MAX_TIMEOUT

__all__ = ["Override", "PlanIn", "PlanRead", "PddlRead", "ExecuteIn", "MAX_OVERRIDES"]

MAX_OVERRIDES = 200


class Override(Schema):
    """A certainty the plan uses instead of the vote (to force or forbid a predicate)."""

    affordance: Literal["carry", "place", "stack", "insert"]
    tool: Name
    affected: Name | None = Field(None, description="stack and insert: the affected object.")
    certainty: float = Field(ge=0, le=1, allow_inf_nan=False)


class PlanIn(Schema):
    environment: Name
    goal: Literal["tray"] = Field("tray", description="tray: every object the robot can "
                                                       "handle ends on the tray.")
    planner: Literal[ENGINES] = DEFAULT_ENGINE  # type: ignore[valid-type]
    trust: float = Field(DEFAULT_THRESHOLD, gt=0, le=1, allow_inf_nan=False,
                         description="Certainty a prediction needs to become a predicate.")
    slots: int | None = Field(None, ge=0, le=100, description="Free slots of the tray; "
                              "derived from the tray's and the objects' footprints if absent.")
    room: Literal["cells", "packed"] = Field(
        "packed", description="Without slots: packed: each tower's own rectangle (the "
        "object and the open hand releasing it), packed on the tray beside what stands "
        "there; cells: equal cells as large as the largest footprint to be placed.")
    tray: Name | None = Field(None, description="The environment's object used as the tray "
                              "(default: one named Tray, else a 45 × 32 cm tray beside the "
                              "table's objects).")
    partial: bool = Field(True, description="true: the largest set of the objects the robot "
                          "can handle that fits on the tray (the others are left out for "
                          "want of room); false: all of them, or status unsolvable.")
    max_tower: int | None = Field(2, ge=1, le=100, description="Objects in one tower at "
                                  "most (one in a slot, the others stacked on or inserted "
                                  "into the one below); null for no limit. The default, 2, is "
                                  "what the predictions measure: stacks and inserts onto an "
                                  "object resting on the table.")
    timeout_seconds: float = Field(30.0, gt=0, le=MAX_TIMEOUT, allow_inf_nan=False)
    overrides: list[Override] = Field(default_factory=list, max_length=MAX_OVERRIDES)
    actor: Name = Field("pr2", description="Who carries the plan out.")
    unavailable: UnavailableIn = Field(
        default_factory=UnavailableIn,
        description="Actors (by name or embodiment), actions and objects that cannot be "
                    "used: an unavailable actor's steps go to an equivalent actor for the "
                    "same effect (paper 000), and each such step says which equivalence.")
    theta: float = Field(THETA, gt=0, lt=1, allow_inf_nan=False,
                         description="A substitute must reach the step's effect above this "
                                     "probability.")


class PlanRead(ReadSchema):
    id: int
    environment: str
    goal: str
    planner: str
    trust: float
    status: str = Field(description="solved, unsolvable or timeout.")
    validated: bool
    seconds: float
    steps: list[dict[str, Any]]
    handled: list[str]
    already_on_tray: list[str]
    left_out: list[dict[str, Any]]
    slots: list[list[float]]
    reasons: list[str]
    tray: dict[str, Any]
    parent_id: int | None
    execution_status: str | None
    trace: dict[str, Any] | None
    pddl: str = Field(description="Where the domain and problem text are.")
    created_at: datetime


class PddlRead(ReadSchema):
    domain: str
    problem: str


class ExecuteIn(Schema):
    max_replans: int = Field(3, ge=0, le=20)
    seed: int = Field(0, ge=0, le=2**31 - 1)
    actor: Name = "pr2"
    grasps: Literal["geometric", "learned"] = Field("geometric", description=(
        "geometric: each grasp from the object's geometry (sim.grasps); learned: the "
        "approach drawn from the von Mises-Fisher density of the shape's successful "
        "grasps (GET /objects/{id}/grasp-density), the geometric grasp where the arm "
        "reaches none of the draws."))
