"""Schemas of affordance equivalences (paper 000)."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import Field, model_validator

from app.schemas.common import Name, ReadSchema, Schema
from learning.equivalence import THETA

__all__ = ["EffectIn", "UnavailableIn", "EquivalenceIn", "ConfigurationRead", "ComparisonRead",
           "PairRead", "EquivalenceRead", "NetworkIn", "NetworkVariableRead", "NetworkRead"]

Scalar = bool | float | str


class EffectIn(Schema):
    """``lower < variable < upper`` (either bound may be left out), ``variable == equals``,
    or ``affordance``: that affordance's success."""

    variable: Name | None = None
    lower: float | None = Field(None, allow_inf_nan=False)
    upper: float | None = Field(None, allow_inf_nan=False)
    equals: Scalar | None = None
    affordance: Name | None = Field(
        None, description="Shorthand: only this affordance's actions, effect success = true.")

    @model_validator(mode="after")
    def _one_kind(self) -> EffectIn:
        if (self.affordance is None) == (self.variable is None):
            raise ValueError("name a variable or an affordance, not both")
        return self


class UnavailableIn(Schema):
    actor: list[Name] = Field(default_factory=list, max_length=1000)
    embodiment: list[Name] = Field(default_factory=list, max_length=100, description=(
        "Every actor of these embodiments (a broken arm takes whoever acts through it)."))
    action: list[Name] = Field(default_factory=list, max_length=1000)
    object: list[Name] = Field(default_factory=list, max_length=1000)


class EquivalenceIn(Schema):
    effect: EffectIn
    theta: float = Field(THETA, gt=0, lt=1, allow_inf_nan=False,
                         description="A configuration reaches the effect above this probability.")
    environment: Name | None = Field(None, description="Only actions in this environment.")
    actions: list[Name] | None = Field(None, min_length=1, max_length=100,
                                       description="Only actions of these affordances.")
    actors: list[Name] | None = Field(None, min_length=1, max_length=100)
    variables: list[Name] | None = Field(
        None, min_length=1, max_length=100,
        description="The effect and feature variables of the network (default: every "
                    "property category, and every scalar effect all the actions have).")
    unavailable: UnavailableIn = Field(default_factory=UnavailableIn)
    restarts: int = Field(20, ge=0, le=200, description="Random restarts of hill climbing.")
    seed: int = Field(0, ge=0, le=2**31 - 1)


class ConfigurationRead(ReadSchema):
    actor: str
    embodiment: str
    action: str
    object: str
    features: dict[str, str]
    probability: float | None = Field(description="null where undefined: the records "
                                      "never show this combination of values.")
    trials: int = Field(description="Records with exactly this actor, action and features.")
    above: bool


class ComparisonRead(ReadSchema):
    table: int
    row: int
    differs: list[str]
    conclusion: str
    inconsistent: bool
    reason: str


class PairRead(ReadSchema):
    a: int = Field(description="Index into configurations.")
    b: int
    actor_perspective: ComparisonRead
    object_perspective: ComparisonRead


class EquivalenceRead(ReadSchema):
    effect: dict[str, Any]
    theta: float
    records: int
    variables: dict[str, list[str]]
    edges: list[tuple[str, str]]
    score: float = Field(description="MDL (BIC) score of the learned structure.")
    configurations: list[ConfigurationRead]
    pairs: list[PairRead]


class NetworkIn(EquivalenceIn):
    name: Name = Field(description="The stored network's name (unique).")


class NetworkVariableRead(ReadSchema):
    id: int
    name: str
    kind: str = Field(description="actor, action, feature or effect.")
    states: list[str]


class NetworkRead(ReadSchema):
    id: int
    name: str
    records: int
    score: float
    request: dict[str, Any]
    variables: list[NetworkVariableRead]
    edges: list[tuple[str, str]] = Field(description="(parent, child) variable names.")
    created_at: datetime
    equivalences: EquivalenceRead | None = Field(
        None, description="In the answer to its creation: what the network gives.")
