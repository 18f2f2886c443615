"""SQLAlchemy models of the knowledge graph: every table is a node label or a relationship.

The mapping to the graph vocabulary of ARCHITECTURE.md is direct:

- ``property_category``, ``property_value``, ``environment``, ``object``,
  ``affordance``, ``actor`` and ``action`` are nodes;
- foreign keys are relationships, named by the column: ``property_value.category_id``
  is ``OF_CATEGORY``, ``object.environment_id`` is ``IN``, ``action.affordance_id``
  is ``INSTANCE_OF``, ``action.tool_id`` is ``TOOL``, ``action.affected_id`` is
  ``AFFECTED``, ``action.actor_id`` is ``PERFORMED_BY``, ``action.environment_id``
  is ``IN``;
- the table ``has_value`` is the ``HAS_VALUE`` relationship. Its primary key
  (object, category) allows at most one value per category, and its composite
  foreign key to (value, category) makes the category it records the value's own.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    BigInteger,
    CheckConstraint,
    ForeignKey,
    ForeignKeyConstraint,
    Index,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Text,
    UniqueConstraint,
    false,
    text,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship, validates

from graph.names import name_key, normal_name
from graph.types import BigCount, JSONDocument, UTCDateTime, utcnow

__all__ = [
    "Base",
    "PropertyCategory",
    "PropertyValue",
    "Environment",
    "Object",
    "HasValue",
    "Affordance",
    "Actor",
    "Action",
    "ACTOR_KINDS",
    "ACTION_SOURCES",
    "ROLES",
    "Belief",
    "Pool",
    "Model",
    "PoolHistory",
    "Experiment",
    "Snapshot",
    "IdempotencyKey",
    "POOL_ROLES",
    "EXPERIMENT_STATUSES",
    "GroundTruth",
    "Run",
    "RUN_STATUSES",
    "Event",
    "SchemaRevision",
    "ApiKey",
    "SCOPES",
]

NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_N_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}

ACTOR_KINDS = ("human", "robot")
ACTION_SOURCES = ("demonstration", "experiment")
#: The roles an object can play in an action, in the order an affordance lists them.
ROLES = ("tool", "affected")

NAME = String(128)
#: Room for a name's key: case folding can triple a name's length (``ΐ`` folds to three
#: code points).
NAME_KEY = String(512)


class Base(DeclarativeBase):
    """Declarative base with a naming convention, so migrations name constraints stably."""

    metadata = MetaData(naming_convention=NAMING_CONVENTION)
    type_annotation_map = {datetime: UTCDateTime(), dict[str, Any]: JSONDocument}


class Timestamped:
    """``created_at`` and ``updated_at`` columns, set by the application in UTC."""

    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)


class Named:
    """``name`` as given, in Unicode NFC, and ``name_key``, the key it shares with every
    name that differs from it only in case or normalisation (:mod:`graph.names`).

    The unique constraints hold the key, so ``toy`` and ``TOY`` cannot name two nodes on
    any backend; setting ``name`` (constructor, attribute) sets the key.
    """

    name: Mapped[str] = mapped_column(NAME)
    name_key: Mapped[str] = mapped_column(NAME_KEY)

    @validates("name")
    def _set_name_key(self, _attribute: str, name: str) -> str:
        name = normal_name(name)
        self.name_key = name_key(name)
        return name


class PropertyCategory(Named, Timestamped, Base):
    """A property category such as ``size``; ordinal categories order their values."""

    __tablename__ = "property_category"
    __table_args__ = (UniqueConstraint("name_key"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    ordinal: Mapped[bool] = mapped_column(default=False)
    #: Position of the category in the schema (display and vector order).
    position: Mapped[int] = mapped_column(default=0)
    description: Mapped[str] = mapped_column(Text, default="")

    values: Mapped[list[PropertyValue]] = relationship(
        back_populates="category",
        order_by="PropertyValue.rank",
        cascade="all, delete-orphan",
        lazy="selectin",
    )


class PropertyValue(Base):
    """A value of a category (``size=small``); ``rank`` orders values within it."""

    __tablename__ = "property_value"
    __table_args__ = (
        UniqueConstraint("category_id", "name"),
        # Target of has_value's composite foreign key.
        UniqueConstraint("id", "category_id"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    category_id: Mapped[int] = mapped_column(
        ForeignKey("property_category.id", ondelete="CASCADE"), index=True
    )
    name: Mapped[str] = mapped_column(NAME)
    rank: Mapped[int] = mapped_column(default=0)

    category: Mapped[PropertyCategory] = relationship(back_populates="values")


class SchemaRevision(Base):
    """One row counting the changes to the property schema (categories and values):
    readers that cache answers derived from the schema check this one number."""

    __tablename__ = "schema_revision"

    id: Mapped[int] = mapped_column(primary_key=True)
    revision: Mapped[int] = mapped_column(default=0)


class Environment(Named, Timestamped, Base):
    """A place with objects the robot can act on (``toy``, ``breakfast``, ...)."""

    __tablename__ = "environment"
    __table_args__ = (UniqueConstraint("name_key"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    description: Mapped[str] = mapped_column(Text, default="")
    #: Counts the changes to its objects (created, edited, moved, deleted): readers that
    #: cache answers about the environment check this one number.
    revision: Mapped[int] = mapped_column(default=0)


class Object(Named, Timestamped, Base):
    """A physical object: one value per property category, and free-form attributes."""

    __tablename__ = "object"
    __table_args__ = (UniqueConstraint("environment_id", "name_key"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    environment_id: Mapped[int] = mapped_column(
        ForeignKey("environment.id", ondelete="RESTRICT"), index=True
    )
    #: Physical attributes for the simulator, e.g. ``{"dimensions_m": [...], "mass_kg": 0.05}``.
    attributes: Mapped[dict[str, Any]] = mapped_column(default=dict)
    #: The embodiment-relative categories (``sim.embodiment.EMBODIED``) whose value was given
    #: against what the attributes derive, and is kept when they change.
    overrides: Mapped[list[str]] = mapped_column(JSONDocument, default=list,
                                                 server_default=text("'[]'"))

    environment: Mapped[Environment] = relationship(lazy="joined")
    has_values: Mapped[list[HasValue]] = relationship(
        back_populates="object", cascade="all, delete-orphan", lazy="selectin"
    )


class HasValue(Base):
    """The ``HAS_VALUE`` relationship from an object to one value of one category."""

    __tablename__ = "has_value"
    __table_args__ = (
        ForeignKeyConstraint(
            ["property_value_id", "category_id"],
            ["property_value.id", "property_value.category_id"],
            ondelete="RESTRICT",
        ),
        Index("ix_has_value_property_value_id", "property_value_id"),
    )

    object_id: Mapped[int] = mapped_column(
        ForeignKey("object.id", ondelete="CASCADE"), primary_key=True
    )
    category_id: Mapped[int] = mapped_column(primary_key=True)
    property_value_id: Mapped[int] = mapped_column()

    object: Mapped[Object] = relationship(back_populates="has_values")
    value: Mapped[PropertyValue] = relationship(
        lazy="joined", foreign_keys=[property_value_id], viewonly=True,
        primaryjoin="HasValue.property_value_id == PropertyValue.id",
    )


class Affordance(Named, Timestamped, Base):
    """An action type an object may afford: ``carry``, ``place``, ``stack``, ``insert``."""

    __tablename__ = "affordance"
    __table_args__ = (UniqueConstraint("name_key"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    #: ``["tool"]`` or ``["tool", "affected"]``.
    roles: Mapped[list[str]] = mapped_column(JSONDocument)
    description: Mapped[str] = mapped_column(Text, default="")
    #: The single-role affordance this one's action begins with (place, stack and insert
    #: begin by carrying the tool: ``learning.presupposition``), or NULL.
    presupposes_id: Mapped[int | None] = mapped_column(
        ForeignKey("affordance.id", ondelete="RESTRICT"), nullable=True, default=None)
    presupposes: Mapped[Affordance | None] = relationship(remote_side=[id], lazy="joined")

    @property
    def presupposes_name(self) -> str | None:
        return self.presupposes.name if self.presupposes is not None else None


class Actor(Named, Timestamped, Base):
    """Who performs actions: a human demonstrator or a robot, with its embodiment."""

    __tablename__ = "actor"
    __table_args__ = (CheckConstraint("kind IN ('human', 'robot')", name="kind"),
                      UniqueConstraint("name_key"))

    id: Mapped[int] = mapped_column(primary_key=True)
    kind: Mapped[str] = mapped_column(String(16))
    embodiment: Mapped[str] = mapped_column(NAME, default="")


class Action(Base):
    """An observed instance of an affordance, from a demonstration or an experiment."""

    __tablename__ = "action"
    __table_args__ = (
        CheckConstraint("source IN ('demonstration', 'experiment')", name="source"),
        CheckConstraint("affected_id IS NULL OR affected_id <> tool_id", name="distinct_objects"),
        Index("ix_action_affordance_id_success", "affordance_id", "success"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    #: Optional client-given identifier, unique: makes re-sending an action detectable.
    external_id: Mapped[str | None] = mapped_column(NAME, unique=True)
    affordance_id: Mapped[int] = mapped_column(ForeignKey("affordance.id", ondelete="RESTRICT"))
    actor_id: Mapped[int] = mapped_column(
        ForeignKey("actor.id", ondelete="RESTRICT"), index=True
    )
    tool_id: Mapped[int] = mapped_column(ForeignKey("object.id", ondelete="RESTRICT"), index=True)
    affected_id: Mapped[int | None] = mapped_column(
        ForeignKey("object.id", ondelete="RESTRICT"), index=True
    )
    environment_id: Mapped[int] = mapped_column(
        ForeignKey("environment.id", ondelete="RESTRICT"), index=True
    )
    source: Mapped[str] = mapped_column(String(16))
    success: Mapped[bool]
    started_at: Mapped[datetime | None]
    ended_at: Mapped[datetime | None]
    recorded_at: Mapped[datetime] = mapped_column(default=utcnow)
    #: Last change (a correction of its outcome or objects): the Cypher projection finds
    #: the actions to update by it.
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)
    #: Measured effects (displacements, final poses, contact facts), free-form.
    effects: Mapped[dict[str, Any]] = mapped_column(default=dict)
    #: The property values the objects had when the action was observed, by role:
    #: ``{"tool": {category: value}, "affected": {...} | null}``. Evidence is replayed
    #: with these, so editing an object later changes only future predictions.
    observed: Mapped[dict[str, Any]] = mapped_column(default=dict)

    affordance: Mapped[Affordance] = relationship(lazy="joined")
    actor: Mapped[Actor] = relationship(lazy="joined")
    tool: Mapped[Object] = relationship(foreign_keys=[tool_id], lazy="joined")
    affected: Mapped[Object | None] = relationship(foreign_keys=[affected_id], lazy="joined")
    environment: Mapped[Environment] = relationship(lazy="joined")


POOL_ROLES = ("tool", "affected", "relation")
EXPERIMENT_STATUSES = ("proposed", "claimed", "done", "cancelled")


class Belief(Base):
    """The exact posterior of one affordance, serialised (the learning core's arrays).

    Outcomes update it under a row lock; ``version`` counts updates. The evidence it
    summarises is in the graph (demonstration and experiment actions), so it can always
    be rebuilt by replay.
    """

    __tablename__ = "belief"

    id: Mapped[int] = mapped_column(primary_key=True)
    affordance_id: Mapped[int] = mapped_column(
        ForeignKey("affordance.id", ondelete="CASCADE"), unique=True)
    epsilon: Mapped[float]
    threshold: Mapped[float]
    floor: Mapped[float]
    version: Mapped[int] = mapped_column(default=0)
    evidence: Mapped[int] = mapped_column(default=0)
    #: Category names and values the belief was generated over.
    universe: Mapped[dict[str, Any]] = mapped_column()
    state: Mapped[bytes] = mapped_column(LargeBinary)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)

    affordance: Mapped[Affordance] = relationship(lazy="joined")


class Pool(Base):
    """A hypothesis pool: the candidate models of one (affordance, role)."""

    __tablename__ = "pool"
    __table_args__ = (
        UniqueConstraint("affordance_id", "role"),
        CheckConstraint("role IN ('tool', 'affected', 'relation')", name="role"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    affordance_id: Mapped[int] = mapped_column(ForeignKey("affordance.id", ondelete="CASCADE"))
    belief_id: Mapped[int] = mapped_column(ForeignKey("belief.id", ondelete="CASCADE"), index=True)
    role: Mapped[str] = mapped_column(String(16))
    #: Per category (by name), the allowed-value bitmasks of its options; a model's
    #: REQUIRES edges are the values of its options.
    options: Mapped[dict[str, Any]] = mapped_column()
    power_set: Mapped[int] = mapped_column(BigCount)
    salient_super_set: Mapped[int] = mapped_column(BigCount)
    consistent: Mapped[int] = mapped_column(BigInteger)
    size: Mapped[int] = mapped_column(BigInteger)
    entropy_bits: Mapped[float]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)

    affordance: Mapped[Affordance] = relationship(lazy="joined")


class Model(Base):
    """A causal model: ``MODEL_OF`` its pool's affordance in a role; its allowed values
    are its options in the pool (``flat_index`` into the pool's option product)."""

    __tablename__ = "model"
    __table_args__ = (UniqueConstraint("pool_id", "flat_index"),)

    id: Mapped[int] = mapped_column(BigInteger().with_variant(Integer(), "sqlite"),
                                    primary_key=True)
    pool_id: Mapped[int] = mapped_column(ForeignKey("pool.id", ondelete="CASCADE"))
    flat_index: Mapped[int] = mapped_column(BigInteger)


class PoolHistory(Base):
    """One point of a learning curve: a pool's size and entropy after an event."""

    __tablename__ = "pool_history"

    id: Mapped[int] = mapped_column(primary_key=True)
    pool_id: Mapped[int] = mapped_column(ForeignKey("pool.id", ondelete="CASCADE"), index=True)
    experiment_id: Mapped[int | None] = mapped_column(
        ForeignKey("experiment.id", ondelete="SET NULL"))
    event: Mapped[str] = mapped_column(String(32))
    size: Mapped[int] = mapped_column(BigInteger)
    entropy_bits: Mapped[float]
    at: Mapped[datetime] = mapped_column(default=utcnow)


class Experiment(Base):
    """A proposed intervention: ``TESTS`` an affordance, ``USES`` objects, ``RESULTED_IN``
    the action that recorded its outcome."""

    __tablename__ = "experiment"
    __table_args__ = (
        CheckConstraint("status IN ('proposed', 'claimed', 'done', 'cancelled')", name="status"),
        Index("ix_experiment_status_gain", "status", "gain"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    affordance_id: Mapped[int] = mapped_column(ForeignKey("affordance.id", ondelete="RESTRICT"))
    environment_id: Mapped[int | None] = mapped_column(
        ForeignKey("environment.id", ondelete="RESTRICT"))
    tool_id: Mapped[int | None] = mapped_column(ForeignKey("object.id", ondelete="RESTRICT"))
    affected_id: Mapped[int | None] = mapped_column(ForeignKey("object.id", ondelete="RESTRICT"))
    #: For ideal-object requests: the properties per role that would teach most.
    ideal: Mapped[dict[str, Any] | None] = mapped_column(JSONDocument)
    strategy: Mapped[str] = mapped_column(String(32))
    mode: Mapped[str] = mapped_column(String(16))
    gain: Mapped[float]
    p_success: Mapped[float]
    informs: Mapped[list[str]] = mapped_column(JSONDocument)
    belief_version: Mapped[int]
    status: Mapped[str] = mapped_column(String(16), default="proposed")
    claimed_by_id: Mapped[int | None] = mapped_column(ForeignKey("actor.id", ondelete="RESTRICT"))
    lease_expires_at: Mapped[datetime | None]
    action_id: Mapped[int | None] = mapped_column(ForeignKey("action.id", ondelete="RESTRICT"))
    run_id: Mapped[int | None] = mapped_column(ForeignKey("run.id", ondelete="SET NULL"),
                                               index=True)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)

    affordance: Mapped[Affordance] = relationship(lazy="joined")
    tool: Mapped[Object | None] = relationship(foreign_keys=[tool_id], lazy="joined")
    affected: Mapped[Object | None] = relationship(foreign_keys=[affected_id], lazy="joined")
    claimed_by: Mapped[Actor | None] = relationship(lazy="joined")


class Snapshot(Base):
    """A picture of an experiment's scene (PNG), ``before`` or ``after`` the tested action."""

    __tablename__ = "snapshot"
    __table_args__ = (
        UniqueConstraint("experiment_id", "kind"),
        CheckConstraint("kind IN ('before', 'after')", name="kind"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    experiment_id: Mapped[int] = mapped_column(ForeignKey("experiment.id", ondelete="CASCADE"))
    kind: Mapped[str] = mapped_column(String(16))
    png: Mapped[bytes] = mapped_column(LargeBinary)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)


class IdempotencyKey(Base):
    """A client's Idempotency-Key and the response its first request got."""

    __tablename__ = "idempotency_key"

    key: Mapped[str] = mapped_column(String(128), primary_key=True)
    scope: Mapped[str] = mapped_column(String(128))
    request_hash: Mapped[str] = mapped_column(String(64))
    status_code: Mapped[int]
    #: The response body exactly as first sent, so that replays are byte-identical.
    response: Mapped[str] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(default=utcnow)


RUN_STATUSES = ("queued", "running", "done", "cancelled", "interrupted", "failed")


class GroundTruth(Base):
    """Whether an object (or a tool on an affected object) really affords an affordance,
    as measured (rate of success over trials), for the table executor and evaluations."""

    __tablename__ = "ground_truth"
    __table_args__ = (
        UniqueConstraint("affordance_id", "tool_id", "affected_id"),
        Index("ix_ground_truth_tool_id", "tool_id"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    affordance_id: Mapped[int] = mapped_column(ForeignKey("affordance.id", ondelete="CASCADE"))
    tool_id: Mapped[int] = mapped_column(ForeignKey("object.id", ondelete="CASCADE"))
    affected_id: Mapped[int | None] = mapped_column(ForeignKey("object.id", ondelete="CASCADE"))
    label: Mapped[bool]
    rate: Mapped[float | None]
    source: Mapped[str] = mapped_column(String(64), default="")


class Run(Base):
    """A background learning run: its settings, progress and result live here, so a run
    outlives the process that started it."""

    __tablename__ = "run"
    __table_args__ = (
        CheckConstraint(
            "status IN ('queued', 'running', 'done', 'cancelled', 'interrupted', 'failed')",
            name="status"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    environment_id: Mapped[int] = mapped_column(ForeignKey("environment.id", ondelete="RESTRICT"))
    actor_id: Mapped[int] = mapped_column(ForeignKey("actor.id", ondelete="RESTRICT"))
    strategy: Mapped[str] = mapped_column(String(32))
    executor: Mapped[str] = mapped_column(String(32))
    max_experiments: Mapped[int]
    min_gain: Mapped[float]
    #: How often the run may try one case (affordance, tool, affected); None: no cap.
    max_trials: Mapped[int | None]
    noise: Mapped[float] = mapped_column(default=0.0)
    seed: Mapped[int] = mapped_column(default=0)
    status: Mapped[str] = mapped_column(String(16), default="queued")
    cancel_requested: Mapped[bool] = mapped_column(default=False)
    experiments_done: Mapped[int] = mapped_column(default=0)
    last_gain: Mapped[float | None]
    result: Mapped[dict[str, Any] | None] = mapped_column(JSONDocument)
    error: Mapped[str | None] = mapped_column(Text)
    worker_pid: Mapped[int | None]
    worker_host: Mapped[str | None] = mapped_column(String(255))
    #: Pause between experiments (to watch a run, or to let robots share the queue).
    pace_seconds: Mapped[float] = mapped_column(default=0.0)
    #: A simulated run builds the ideal object when no available one teaches as much.
    ideal_objects: Mapped[bool] = mapped_column(default=False, server_default=false())
    heartbeat_at: Mapped[datetime | None]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)

    #: The API key that started the run (None: from the command line, or before keys).
    api_key_id: Mapped[int | None] = mapped_column(
        ForeignKey("api_key.id", ondelete="SET NULL"), index=True)

    environment: Mapped[Environment] = relationship(lazy="joined")
    actor: Mapped[Actor] = relationship(lazy="joined")


#: What an API key may do (app.auth says which operation needs which).
SCOPES = ("read", "write", "robot", "admin")


class ApiKey(Base):
    """An API key: only the SHA-256 of its secret is kept, with its scopes and, for a
    ``robot`` key, the one actor it acts as. Keys are revoked, never deleted, so what a
    key did stays attributable."""

    __tablename__ = "api_key"
    __table_args__ = (UniqueConstraint("name_key"), UniqueConstraint("secret_hash"))

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(128))
    name_key: Mapped[str] = mapped_column(String(128))
    #: The secret's first characters, to tell keys apart in listings and logs.
    prefix: Mapped[str] = mapped_column(String(16))
    secret_hash: Mapped[str] = mapped_column(String(64))
    scopes: Mapped[list[str]] = mapped_column(JSONDocument)
    actor_id: Mapped[int | None] = mapped_column(ForeignKey("actor.id", ondelete="RESTRICT"))
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    revoked_at: Mapped[datetime | None]

    actor: Mapped[Actor | None] = relationship(lazy="joined")

    @validates("name")
    def _set_name_key(self, _attribute: str, name: str) -> str:
        name = normal_name(name)
        self.name_key = name_key(name)
        return name


class Event(Base):
    """Something that happened, for the ``/events`` stream: written in the transaction of
    the change it reports, so every API process (and robot) sees the same sequence."""

    __tablename__ = "event"

    id: Mapped[int] = mapped_column(primary_key=True)
    kind: Mapped[str] = mapped_column(String(64), index=True)
    payload: Mapped[dict[str, Any]] = mapped_column()
    at: Mapped[datetime] = mapped_column(default=utcnow)


class Plan(Base):
    """A task plan (the tray task) made from the learned predictions, with its PDDL, and
    its execution on the simulated PR2: status, progress and the trace of steps, outcomes
    and replans. A replan is a plan of its own whose ``parent`` is the plan it replaces."""

    __tablename__ = "plan"
    __table_args__ = (
        CheckConstraint("status IN ('solved', 'unsolvable', 'timeout')", name="status"),
        CheckConstraint(
            "execution_status IS NULL OR execution_status IN ('queued', 'running', 'done', "
            "'failed', 'cancelled', 'interrupted')", name="execution_status"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    environment_id: Mapped[int] = mapped_column(ForeignKey("environment.id", ondelete="RESTRICT"),
                                                index=True)
    parent_id: Mapped[int | None] = mapped_column(ForeignKey("plan.id", ondelete="SET NULL"))
    goal: Mapped[str] = mapped_column(String(32))
    engine: Mapped[str] = mapped_column(String(32))
    trust: Mapped[float]
    status: Mapped[str] = mapped_column(String(16))
    #: What was asked (slots, tray, overrides, timeout, layout for a replan).
    request: Mapped[dict[str, Any]] = mapped_column(JSONDocument)
    #: The answer: steps with the predictions they rely on, objects left out and why, slots.
    result: Mapped[dict[str, Any]] = mapped_column(JSONDocument)
    domain_pddl: Mapped[str] = mapped_column(Text)
    problem_pddl: Mapped[str] = mapped_column(Text)
    execution_status: Mapped[str | None] = mapped_column(String(16))
    #: Executed steps, outcomes, replans and the online affordance table.
    trace: Mapped[dict[str, Any] | None] = mapped_column(JSONDocument)
    cancel_requested: Mapped[bool] = mapped_column(default=False)
    worker_pid: Mapped[int | None]
    worker_host: Mapped[str | None] = mapped_column(String(255))
    heartbeat_at: Mapped[datetime | None]
    created_at: Mapped[datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(default=utcnow, onupdate=utcnow)

    environment: Mapped[Environment] = relationship(lazy="joined")


class Network(Named, Timestamped, Base):
    """A Bayesian network learned over interaction records (paper 000): its variables,
    the edges between them, what it was learned for, and its MDL (BIC) score."""

    __tablename__ = "network"
    __table_args__ = (UniqueConstraint("name_key"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    #: The request it was learned from (effect, selection, theta, restarts, seed).
    request: Mapped[dict[str, Any]] = mapped_column(JSONDocument)
    records: Mapped[int]
    score: Mapped[float]

    variables: Mapped[list[NetworkVariable]] = relationship(
        back_populates="network", cascade="all, delete-orphan", lazy="selectin",
        order_by="NetworkVariable.id")
    edges: Mapped[list[NetworkEdge]] = relationship(
        cascade="all, delete-orphan", lazy="selectin", order_by="NetworkEdge.parent_id")


class NetworkVariable(Base):
    """A variable of a network: ``actor``, ``action``, an object feature or an effect,
    with the states it was discretised into."""

    __tablename__ = "network_variable"
    __table_args__ = (
        UniqueConstraint("network_id", "name"),
        CheckConstraint("kind IN ('actor', 'action', 'feature', 'effect')", name="kind"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    network_id: Mapped[int] = mapped_column(ForeignKey("network.id", ondelete="CASCADE"))
    name: Mapped[str] = mapped_column(NAME)
    kind: Mapped[str] = mapped_column(String(16))
    states: Mapped[list[str]] = mapped_column(JSONDocument)

    network: Mapped[Network] = relationship(back_populates="variables")


class NetworkEdge(Base):
    """An edge of a network, parent to child."""

    __tablename__ = "network_edge"

    network_id: Mapped[int] = mapped_column(ForeignKey("network.id", ondelete="CASCADE"),
                                            index=True)
    parent_id: Mapped[int] = mapped_column(
        ForeignKey("network_variable.id", ondelete="CASCADE"), primary_key=True)
    child_id: Mapped[int] = mapped_column(
        ForeignKey("network_variable.id", ondelete="CASCADE"), primary_key=True, index=True)
