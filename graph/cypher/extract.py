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
    Model,
    Network,
    Object,
    Pool,
    PropertyCategory,
    PropertyValue,
    SchemaRevision,
)
from graph.cypher.schema import NODE_TABLES, REL_TABLES
from graph.repositories.pools import model_ids
from learning.presupposition import certainties
from learning.universe import Universe

__all__ = ["StoreState", "ModelBound", "Rows", "store_state", "certainty_column",
           "read_nodes", "read_all", "read_actions", "read_experiments", "read_models",
           "loaded_beliefs", "heaviest", "has_values", "object_codes", "certainties_of"]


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
    # An object created, edited, moved or deleted counts in its environment's revision
    # (graph.repositories.objects): the object table itself is not scanned.
    select(func.max(Object.id)).scalar_subquery(),
    *_count_max(Affordance, Affordance.id, Affordance.updated_at),
    *_count_max(Actor, Actor.id, Actor.updated_at),
    select(func.count()).select_from(Pool).scalar_subquery(),
    select(func.max(Model.id)).scalar_subquery(),
    # networks are stored whole with their variables and edges, and never edited
    *_count_max(Network, Network.id, Network.updated_at),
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
    """Rows of the projection as tuples: nodes by label in :func:`node_columns` order
    (objects without their certainty columns), relationships by (type, from label, to
    label) as ``(from id, to id, *properties)``."""

    nodes: dict[str, list[tuple]] = field(default_factory=dict)
    rels: dict[tuple[str, str, str], list[tuple]] = field(default_factory=dict)
    #: Object properties holding certainties, by affordance name.
    certainty_columns: dict[str, str] = field(default_factory=dict)
    #: Per affordance name, the certainty of each object of ``nodes["Object"]`` (NaN
    #: where the belief cannot read the object).
    certainties: dict[str, np.ndarray] = field(default_factory=dict)
    #: Per pool ("carry/tool"): models projected, models in the pool.
    models: dict[str, list[int]] = field(default_factory=dict)

    def node(self, label: str, **props: Any) -> None:
        self.nodes.setdefault(label, []).append(tuple(props.get(c) for c, _ in NODE_TABLES[label]))

    def rel(self, kind: str, start: tuple[str, int], end: tuple[str, int], **props: Any) -> None:
        names = [p for p, _ in REL_TABLES[kind][1]]
        self.rels.setdefault((kind, start[0], end[0]), []).append(
            (start[1], end[1], *[props.get(p) for p in names]))

    @property
    def node_count(self) -> int:
        return sum(len(v) for v in self.nodes.values())

    @property
    def rel_count(self) -> int:
        return sum(len(v) for v in self.rels.values())

    def counts(self) -> dict[str, int]:
        out = {label: len(v) for label, v in self.nodes.items()}
        for (kind, _, _), items in self.rels.items():
            out[kind] = out.get(kind, 0) + len(items)
        return out


def _json(value: Any) -> str | None:
    return None if value is None else json.dumps(value, sort_keys=True, ensure_ascii=False)


def read_nodes(session: Session, rows: Rows) -> np.ndarray:
    """Schema, environments, objects (without certainties), their values, affordances and
    actors; returns the ``has_value`` rows as an ``(n, 3)`` array (object, category,
    value) for :func:`object_codes`."""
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
    # Objects and their values scale with the store: plain tuples, no per-row objects.
    objects = _driver_rows(session, "SELECT id, name, environment_id, attributes, "
                                    "created_at, updated_at FROM object ORDER BY id")
    # SQLite hands back the stored JSON text and timestamps (UTC) as text, which the
    # projection takes as they are; PostgreSQL hands back a document and datetimes.
    rows.nodes["Object"] = [(o[0], o[1], environments[o[2]],
                             o[3] if isinstance(o[3], str) else _json(o[3]), o[4], o[5])
                            for o in objects]
    rows.rels[("IN", "Object", "Environment")] = [(o[0], o[2]) for o in objects]
    has_value = has_values(session)
    rows.rels[("HAS_VALUE", "Object", "PropertyValue")] = list(
        zip(has_value[:, 0].tolist(), has_value[:, 2].tolist()))
    for a in session.execute(select(Affordance).order_by(Affordance.id)).scalars():
        rows.node("Affordance", id=a.id, name=a.name, roles=list(a.roles),
                  description=a.description)
        if a.presupposes_id is not None:
            rows.rel("PRESUPPOSES", ("Affordance", a.id), ("Affordance", a.presupposes_id))
    for a in session.execute(select(Actor).order_by(Actor.id)).scalars():
        rows.node("Actor", id=a.id, name=a.name, kind=a.kind, embodiment=a.embodiment)
    read_networks(session, rows)
    return has_value


def read_networks(session: Session, rows: Rows) -> None:
    """The stored Bayesian networks (paper 000): their variables and edges."""
    for n in session.execute(select(Network).order_by(Network.id)).scalars():
        rows.node("Network", id=n.id, name=n.name, effect=_json(n.request.get("effect")),
                  records=n.records, score=n.score, created_at=n.created_at)
        for v in n.variables:
            rows.node("Variable", id=v.id, name=v.name, network=n.name, kind=v.kind,
                      states=_json(list(v.states)))
            rows.rel("HAS_VARIABLE", ("Network", n.id), ("Variable", v.id))
        for e in n.edges:
            rows.rel("PARENT_OF", ("Variable", e.parent_id), ("Variable", e.child_id))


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


def loaded_beliefs(session: Session, affordance_ids: Sequence[int] | None):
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


def heaviest(weights: np.ndarray, bound: ModelBound) -> np.ndarray:
    """Indices of the models within ``bound``, heaviest first, ties by index: what a
    stable sort of every weight gives, for the cost of a partition (a million-model pool
    costs 10 ms, not the sort's 125 ms)."""
    candidates = np.flatnonzero(weights >= bound.floor)
    if len(candidates) > bound.cap:
        key = -weights[candidates]
        kth = np.partition(key, bound.cap - 1)[bound.cap - 1]
        better = candidates[key < kth]
        tied = candidates[key == kth][: bound.cap - len(better)]
        candidates = np.concatenate([better, tied])
    return candidates[np.lexsort((candidates, -weights[candidates]))]


def read_models(session: Session, rows: Rows, bound: ModelBound, *,
                affordance_ids: Sequence[int] | None = None, loaded=None) -> None:
    """Model nodes, their MODEL_OF and REQUIRES relationships, within ``bound``."""
    loaded = loaded_beliefs(session, affordance_ids) if loaded is None else loaded
    values = _value_ids(session)
    for name, entry in loaded.items():
        belief, row = entry.belief, entry.row
        pools = {p.role: p for p in session.scalars(select(Pool).where(Pool.belief_id == row.id))}
        for role in belief.pool_names():
            pool = pools.get(role)
            if pool is None:
                continue
            weights = belief.model_weights(role).reshape(-1)
            order = heaviest(weights, bound)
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


def _driver_rows(session: Session, sql: str) -> list[tuple]:
    """Rows of ``sql`` as the driver's tuples, in the session's transaction: a million
    rows as SQLAlchemy rows would cost seconds of attribute lookups and type processing."""
    cursor = session.connection().connection.cursor()
    try:
        cursor.execute(sql)
        return cursor.fetchall()
    finally:
        cursor.close()


def has_values(session: Session) -> np.ndarray:
    """The ``has_value`` rows as an ``(n, 3)`` array: object, category, value ids."""
    rows = _driver_rows(session, "SELECT object_id, category_id, property_value_id "
                                 "FROM has_value ORDER BY object_id, category_id")
    return np.array(rows, dtype=np.int64).reshape(-1, 3)


def object_codes(session: Session, universe: Universe, object_ids: np.ndarray,
                 has_value: np.ndarray) -> np.ndarray:
    """Value codes of the objects (rows in ``object_ids`` order; -1 where an object has
    no value the universe knows for a category), from ``has_value`` rows, vectorised."""
    index = {c.name: i for i, c in enumerate(universe.categories)}
    codes_of = {c.name: {v: k for k, v in enumerate(c.values)} for c in universe.categories}
    categories = dict(session.execute(select(PropertyCategory.id, PropertyCategory.name)).all())
    values = session.execute(select(PropertyValue.id, PropertyValue.category_id,
                                    PropertyValue.name)).all()
    top = max([0, *categories, *[v[0] for v in values]]) + 1
    column = np.full(top, -1, dtype=np.int64)
    for category_id, name in categories.items():
        column[category_id] = index.get(name, -1)
    code = np.full(top, -1, dtype=np.int64)
    for value_id, category_id, name in values:
        code[value_id] = codes_of.get(categories[category_id], {}).get(name, -1)
    codes = np.full((len(object_ids), len(universe.categories)), -1, dtype=np.int64)
    if len(has_value) and len(object_ids):
        rows = np.searchsorted(object_ids, has_value[:, 0])
        cols = column[has_value[:, 1]]
        keep = (cols >= 0) & (rows < len(object_ids))
        codes[rows[keep], cols[keep]] = code[has_value[keep, 2]]
    return codes


def certainties_of(loaded, codes: np.ndarray, every=None) -> dict[str, np.ndarray]:
    """Per affordance of ``loaded``, each object's certainty as the tool (what ``POST
    /predictions`` gives: the whole action's, with the affordance it presupposes from
    ``every`` belief, default ``loaded``; NaN for an object the belief cannot read)."""
    beliefs = {n: e.belief for n, e in (loaded if every is None else every).items()}
    valid = (codes >= 0).all(axis=1)
    votes = certainties(beliefs, list(loaded), codes[valid]) if valid.any() else {}
    out = {}
    for name in loaded:
        certainty = np.full(len(codes), np.nan)
        if valid.any():
            certainty[valid] = votes[name]
        out[name] = certainty
    return out


def read_all(session: Session, bound: ModelBound) -> tuple[Rows, np.ndarray]:
    """The whole projection's rows, read in the caller's transaction, and the objects'
    value codes (kept by the builder for updates)."""
    rows = Rows()
    has_value = read_nodes(session, rows)
    read_actions(session, rows)
    read_experiments(session, rows)
    loaded = loaded_beliefs(session, None)
    read_models(session, rows, bound, loaded=loaded)
    affordances = [a[1] for a in rows.nodes.get("Affordance", [])]
    rows.certainty_columns = _columns(affordances)
    object_ids = np.array([o[0] for o in rows.nodes.get("Object", [])], dtype=np.int64)
    codes = np.empty((len(object_ids), 0), dtype=np.int64)
    if loaded:
        universe = next(iter(loaded.values())).belief.universe
        codes = object_codes(session, universe, object_ids, has_value)
        rows.certainties = certainties_of(loaded, codes)
    return rows, codes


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
