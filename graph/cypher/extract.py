"""Reading the store as the projection's rows, and the store's state in two small queries.

Every node carries its stored id as ``id``; every foreign key becomes a relationship.
Objects also carry their current certainty per affordance (``certainty_<affordance>``,
the tool-role vote ``POST /predictions`` gives). ``Model`` nodes are the models of each
pool whose posterior weight is at least :attr:`ModelBound.floor`, at most
:attr:`ModelBound.cap` of them per pool, heaviest first: a pool can hold a million
models, nearly all of them ruled out, and a projection of them all would cost seconds
and gigabytes for nothing a query wants.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from decimal import Decimal
from typing import Any

import numpy as np
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from graph.beliefs import current_universe, load_all
from graph.errors import GraphError
from graph.models import (
    Action,
    Actor,
    Affordance,
    Belief,
    Environment,
    Experiment,
    HasValue,
    Model,
    Object,
    Pool,
    PropertyCategory,
    PropertyValue,
    SchemaRevision,
)
from graph.repositories.pools import model_ids

__all__ = ["StoreState", "ModelBound", "Rows", "store_state", "certainty_column",
           "read_nodes", "read_all", "read_actions", "read_experiments", "read_models",
           "read_certainties"]


@dataclass(frozen=True)
class ModelBound:
    """Which models of a pool are projected: weight at least ``floor``, at most ``cap``."""

    floor: float = 1e-6
    cap: int = 10_000


def _iso(value: datetime | None) -> str | None:
    return None if value is None else value.isoformat()


@dataclass(frozen=True)
class StoreState:
    """What the projection depends on. ``structure`` changes with anything but actions,
    experiments and posteriors (a full rebuild follows); those three are updated in place."""

    structure: tuple
    actions: tuple  # (count, max id, latest change)
    experiments: tuple  # (count, max id, latest change)
    beliefs: tuple  # ((belief id, affordance id, version), ...)

    def document(self) -> dict[str, Any]:
        return json.loads(json.dumps({"structure": self.structure, "actions": self.actions,
                                      "experiments": self.experiments,
                                      "beliefs": self.beliefs}, default=str))

    @property
    def digest(self) -> str:
        text = json.dumps(self.document(), sort_keys=True)
        return hashlib.blake2b(text.encode(), digest_size=12).hexdigest()


def _count_max(model: Any, *columns: Any) -> list[Any]:
    return [select(func.count()).select_from(model).scalar_subquery(),
            *[select(func.max(c)).scalar_subquery() for c in columns]]


_STATE = select(
    select(func.max(SchemaRevision.revision)).scalar_subquery(),
    select(func.count()).select_from(PropertyCategory).scalar_subquery(),
    select(func.max(PropertyCategory.updated_at)).scalar_subquery(),
    select(func.count()).select_from(PropertyValue).scalar_subquery(),
    *_count_max(Environment, Environment.id, Environment.updated_at),
    select(func.sum(Environment.revision)).scalar_subquery(),
    *_count_max(Object, Object.id, Object.updated_at),
    select(func.count()).select_from(HasValue).scalar_subquery(),
    *_count_max(Affordance, Affordance.id, Affordance.updated_at),
    *_count_max(Actor, Actor.id, Actor.updated_at),
    select(func.count()).select_from(Pool).scalar_subquery(),
    select(func.max(Model.id)).scalar_subquery(),
    *_count_max(Action, Action.id, Action.updated_at),
    *_count_max(Experiment, Experiment.id, Experiment.updated_at),
)
_BELIEFS = select(Belief.id, Belief.affordance_id, Belief.version).order_by(Belief.id)


def _plain(value: Any) -> Any:
    if isinstance(value, datetime):
        return value.isoformat()
    if isinstance(value, Decimal):  # PostgreSQL's SUM of integers
        return int(value)
    return value


def store_state(session: Session) -> StoreState:
    """The store's state in two small queries (counts and maxima on indexed columns)."""
    row = [_plain(v) for v in session.execute(_STATE).one()]
    beliefs = tuple(tuple(r) for r in session.execute(_BELIEFS).all())
    return StoreState(structure=tuple(row[:-6]), actions=tuple(row[-6:-3]),
                      experiments=tuple(row[-3:]), beliefs=beliefs)


def certainty_column(affordance: str) -> str:
    """The Object property holding an affordance's certainty: ``certainty_<name>``, the
    name lower-cased with anything but letters, digits and ``_`` as ``_``."""
    return "certainty_" + re.sub(r"\W", "_", affordance.casefold(), flags=re.ASCII)


@dataclass
class Rows:
    """Rows of the projection: nodes by label (dicts of properties) and relationships by
    type as ``(from label, from id, to label, to id, properties)``."""

    nodes: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    rels: dict[str, list[tuple[str, int, str, int, dict[str, Any]]]] = field(default_factory=dict)
    #: Object properties holding certainties, by affordance name.
    certainty_columns: dict[str, str] = field(default_factory=dict)
    #: Per pool ("carry/tool"): models projected, models in the pool.
    models: dict[str, list[int]] = field(default_factory=dict)

    def node(self, label: str, **props: Any) -> None:
        self.nodes.setdefault(label, []).append(props)

    def rel(self, kind: str, start: tuple[str, int], end: tuple[str, int], **props: Any) -> None:
        self.rels.setdefault(kind, []).append((start[0], start[1], end[0], end[1], props))


def _json(value: Any) -> str | None:
    return None if value is None else json.dumps(value, sort_keys=True, ensure_ascii=False)


def read_nodes(session: Session, rows: Rows) -> None:
    """Schema, environments, objects (without certainties), affordances and actors."""
    for c in session.execute(select(PropertyCategory).order_by(PropertyCategory.id)).scalars():
        rows.node("PropertyCategory", id=c.id, name=c.name, ordinal=c.ordinal,
                  position=c.position, description=c.description)
    names = dict(session.execute(select(PropertyCategory.id, PropertyCategory.name)).all())
    for v in session.execute(select(PropertyValue.id, PropertyValue.category_id,
                                    PropertyValue.name, PropertyValue.rank)
                             .order_by(PropertyValue.id)):
        rows.node("PropertyValue", id=v.id, name=v.name, category=names[v.category_id],
                  rank=v.rank)
        rows.rel("OF_CATEGORY", ("PropertyValue", v.id), ("PropertyCategory", v.category_id))
    environments = {}
    for e in session.execute(select(Environment).order_by(Environment.id)).scalars():
        environments[e.id] = e.name
        rows.node("Environment", id=e.id, name=e.name, description=e.description,
                  revision=e.revision, created_at=e.created_at, updated_at=e.updated_at)
    for o in session.execute(select(Object.id, Object.name, Object.environment_id,
                                    Object.attributes, Object.created_at, Object.updated_at)
                             .order_by(Object.id)):
        rows.node("Object", id=o.id, name=o.name, environment=environments[o.environment_id],
                  attributes=_json(o.attributes), created_at=o.created_at,
                  updated_at=o.updated_at)
        rows.rel("IN", ("Object", o.id), ("Environment", o.environment_id))
    for h in session.execute(select(HasValue.object_id, HasValue.property_value_id)
                             .order_by(HasValue.object_id, HasValue.category_id)):
        rows.rel("HAS_VALUE", ("Object", h.object_id), ("PropertyValue", h.property_value_id))
    for a in session.execute(select(Affordance).order_by(Affordance.id)).scalars():
        rows.node("Affordance", id=a.id, name=a.name, roles=list(a.roles),
                  description=a.description)
    for a in session.execute(select(Actor).order_by(Actor.id)).scalars():
        rows.node("Actor", id=a.id, name=a.name, kind=a.kind, embodiment=a.embodiment)


def read_actions(session: Session, rows: Rows, *, ids: Iterable[int] | None = None) -> None:
    """Actions (all, or those with these ids) and their relationships."""
    stmt = select(Action.id, Action.external_id, Action.affordance_id, Action.actor_id,
                  Action.tool_id, Action.affected_id, Action.environment_id, Action.source,
                  Action.success, Action.started_at, Action.ended_at, Action.recorded_at,
                  Action.updated_at, Action.effects, Action.observed,
                  Affordance.name.label("affordance")).join(
        Affordance, Affordance.id == Action.affordance_id).order_by(Action.id)
    if ids is not None:
        stmt = stmt.where(Action.id.in_(list(ids)))
    for a in session.execute(stmt):
        rows.node("Action", id=a.id, external_id=a.external_id, affordance=a.affordance,
                  source=a.source, success=a.success, started_at=a.started_at,
                  ended_at=a.ended_at, recorded_at=a.recorded_at, updated_at=a.updated_at,
                  effects=_json(a.effects), observed=_json(a.observed))
        start = ("Action", a.id)
        rows.rel("INSTANCE_OF", start, ("Affordance", a.affordance_id))
        rows.rel("PERFORMED_BY", start, ("Actor", a.actor_id))
        rows.rel("TOOL", start, ("Object", a.tool_id))
        if a.affected_id is not None:
            rows.rel("AFFECTED", start, ("Object", a.affected_id))
        rows.rel("IN", start, ("Environment", a.environment_id))


def read_experiments(session: Session, rows: Rows, *, ids: Iterable[int] | None = None) -> None:
    """Experiments (all, or those with these ids) and their relationships."""
    stmt = select(Experiment, Actor.name).outerjoin(
        Actor, Actor.id == Experiment.claimed_by_id).order_by(Experiment.id)
    if ids is not None:
        stmt = stmt.where(Experiment.id.in_(list(ids)))
    for e, claimed_by in session.execute(stmt.execution_options(populate_existing=True)):
        rows.node("Experiment", id=e.id, status=e.status, strategy=e.strategy, mode=e.mode,
                  gain=e.gain, p_success=e.p_success, informs=list(e.informs or []),
                  belief_version=e.belief_version, ideal=_json(e.ideal),
                  claimed_by=claimed_by, lease_expires_at=e.lease_expires_at,
                  run_id=e.run_id, created_at=e.created_at, updated_at=e.updated_at)
        start = ("Experiment", e.id)
        rows.rel("TESTS", start, ("Affordance", e.affordance_id))
        if e.tool_id is not None:
            rows.rel("USES", start, ("Object", e.tool_id), role="tool")
        if e.affected_id is not None:
            rows.rel("USES", start, ("Object", e.affected_id), role="affected")
        if e.environment_id is not None:
            rows.rel("IN", start, ("Environment", e.environment_id))
        if e.action_id is not None:
            rows.rel("RESULTED_IN", start, ("Action", e.action_id))


def _value_ids(session: Session) -> dict[tuple[str, str], int]:
    return {(c, v): i for i, c, v in session.execute(
        select(PropertyValue.id, PropertyCategory.name, PropertyValue.name)
        .join(PropertyCategory, PropertyCategory.id == PropertyValue.category_id))}


def _loaded(session: Session, affordance_ids: Sequence[int] | None):
    """The stored beliefs (all, or of these affordances) the current schema can read."""
    names = None
    if affordance_ids is not None:
        names = list(session.scalars(select(Affordance.name)
                                     .where(Affordance.id.in_(list(affordance_ids)))))
        if not names:
            return {}
    try:
        universe = current_universe(session)
        return load_all(session, names, universe=universe)
    except GraphError:
        # No beliefs yet, or a schema changed since they were generated: regenerating
        # them brings the models and certainties back.
        return {}


def read_models(session: Session, rows: Rows, bound: ModelBound, *,
                affordance_ids: Sequence[int] | None = None, loaded=None) -> None:
    """Model nodes, their MODEL_OF and REQUIRES relationships, within ``bound``."""
    loaded = _loaded(session, affordance_ids) if loaded is None else loaded
    values = _value_ids(session)
    for name, entry in loaded.items():
        belief, row = entry.belief, entry.row
        pools = {p.role: p for p in session.scalars(select(Pool).where(Pool.belief_id == row.id))}
        for role in belief.pool_names():
            pool = pools.get(role)
            if pool is None:
                continue
            weights = belief.model_weights(role).reshape(-1)
            order = np.lexsort((np.arange(len(weights)), -weights))[:bound.cap]
            order = order[weights[order] >= bound.floor]
            rows.models[f"{name}/{role}"] = [int(len(order)), int(len(weights))]
            ids = model_ids(session, pool.id, order.tolist()) if len(order) else {}
            space = belief.space(role)
            for index in order.tolist():
                model_id = ids.get(index)
                if model_id is None:
                    continue
                model = space.model(index)
                rows.node("Model", id=model_id, affordance=name, affordance_id=row.affordance_id,
                          role=role, flat_index=index, logic=model.logic(name))
                rows.rel("MODEL_OF", ("Model", model_id), ("Affordance", row.affordance_id),
                         weight=float(weights[index]), role=role)
                if role == "relation":
                    continue  # relation models constrain pairs, not property values
                for category, allowed in model.constraints.items():
                    for value in allowed:
                        value_id = values.get((category, value))
                        if value_id is not None:
                            rows.rel("REQUIRES", ("Model", model_id), ("PropertyValue", value_id))


def read_certainties(session: Session, *, affordance_ids: Sequence[int] | None = None,
                     loaded=None) -> dict[str, dict[int, float | None]]:
    """Per affordance name, each object's certainty (``None`` for an object the belief
    cannot read, such as one lacking a category's value)."""
    loaded = _loaded(session, affordance_ids) if loaded is None else loaded
    if not loaded:
        return {}
    universe = next(iter(loaded.values())).belief.universe
    index = {c.name: (i, {v: k for k, v in enumerate(c.values)})
             for i, c in enumerate(universe.categories)}
    pairs = session.execute(
        select(HasValue.object_id, PropertyCategory.name, PropertyValue.name)
        .join(PropertyValue, PropertyValue.id == HasValue.property_value_id)
        .join(PropertyCategory, PropertyCategory.id == HasValue.category_id)).all()
    object_ids = list(session.scalars(select(Object.id).order_by(Object.id)))
    position = {o: i for i, o in enumerate(object_ids)}
    codes = np.full((len(object_ids), len(universe.categories)), -1, dtype=np.int64)
    for object_id, category, value in pairs:
        slot = index.get(category)
        if slot is not None and value in slot[1]:
            codes[position[object_id], slot[0]] = slot[1][value]
    valid = (codes >= 0).all(axis=1)
    out: dict[str, dict[int, float | None]] = {}
    for name, entry in loaded.items():
        certainty = np.full(len(object_ids), np.nan)
        if valid.any():
            certainty[valid] = entry.belief.role_vote("tool", codes[valid])
        out[name] = {o: (None if np.isnan(c) else float(c))
                     for o, c in zip(object_ids, certainty.tolist())}
    return out


def read_all(session: Session, bound: ModelBound) -> Rows:
    """The whole projection's rows, read in the caller's transaction."""
    rows = Rows()
    read_nodes(session, rows)
    read_actions(session, rows)
    read_experiments(session, rows)
    loaded = _loaded(session, None)
    read_models(session, rows, bound, loaded=loaded)
    certainties = read_certainties(session, loaded=loaded)
    affordances = [a["name"] for a in rows.nodes.get("Affordance", [])]
    rows.certainty_columns = _columns(affordances)
    for obj in rows.nodes.get("Object", []):
        for name, column in rows.certainty_columns.items():
            obj[column] = certainties.get(name, {}).get(obj["id"])
    return rows


def _columns(affordances: Sequence[str]) -> dict[str, str]:
    """Certainty columns by affordance name, made distinct when two names sanitise alike."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for name in sorted(affordances):
        column, n = certainty_column(name), 2
        while column in used:
            column, n = f"{certainty_column(name)}_{n}", n + 1
        used.add(column)
        out[name] = column
    return out
