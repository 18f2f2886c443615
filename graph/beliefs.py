"""Loading the learning core's beliefs from the graph, with per-process caches of the
universe (by schema fingerprint) and of read-only beliefs (by row version)."""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass

from sqlalchemy import Connection, select
from sqlalchemy.orm import Session, defer

from graph.errors import MissingBelief, NodeNotFound
from graph.learning_store import check_universe, load_belief
from graph.names import name_key
from graph.models import Affordance, Belief, PropertyCategory, PropertyValue
from learning.pools import AffordanceBelief
from learning.universe import Category, Universe

__all__ = ["Loaded", "current_universe", "schema_fingerprint", "belief_versions", "load", "load_all",
           "beliefs_by_name"]


_CACHE_LOCK = threading.Lock()


@dataclass
class Loaded:
    """A stored belief row and the learning core's belief read from it."""

    row: Belief
    belief: AffordanceBelief


_SCHEMA_ROWS = (
    select(PropertyCategory.id, PropertyCategory.name, PropertyCategory.ordinal, PropertyValue.name)
    .join(PropertyValue, PropertyValue.category_id == PropertyCategory.id)
    .order_by(PropertyCategory.position, PropertyCategory.id, PropertyValue.rank, PropertyValue.id))
_BELIEF_VERSIONS = (select(Affordance.name, Belief.id, Belief.version, Belief.created_at)
                    .join(Affordance, Affordance.id == Belief.affordance_id)
                    .order_by(Affordance.name))


def schema_fingerprint(db: Session | Connection) -> tuple:
    """The stored schema as one hashable value (categories and values, in schema order)."""
    return tuple(db.execute(_SCHEMA_ROWS).all())


def belief_versions(db: Session | Connection) -> tuple:
    """(affordance, belief id, version, created) of every stored belief: a belief's answers
    change exactly when this does."""
    return tuple(db.execute(_BELIEF_VERSIONS).all())


#: Universes by schema fingerprint: the universe is rebuilt only when the schema changed.
_UNIVERSES: OrderedDict[tuple, Universe] = OrderedDict()
_UNIVERSES_SIZE = 8


def current_universe(session: Session, fingerprint: tuple | None = None) -> Universe:
    """The learning universe of the stored schema (one plain query: this is on hot paths)."""
    rows = schema_fingerprint(session) if fingerprint is None else fingerprint
    with _CACHE_LOCK:
        universe = _UNIVERSES.get(rows)
    if universe is not None:
        return universe
    categories: dict[int, tuple[str, bool, list[str]]] = {}
    for category_id, name, ordinal, value in rows:
        categories.setdefault(category_id, (name, ordinal, []))[2].append(value)
    universe = Universe(tuple(Category(name, tuple(values), ordinal)
                              for name, ordinal, values in categories.values()))
    with _CACHE_LOCK:
        _UNIVERSES[rows] = universe
        while len(_UNIVERSES) > _UNIVERSES_SIZE:
            _UNIVERSES.popitem(last=False)
    return universe


def _loaded(session: Session, row: Belief, universe: Universe) -> Loaded:
    check_universe(row, universe)
    affordance = row.affordance
    return Loaded(row, load_belief(session, row, name=affordance.name, roles=affordance.roles,
                         presupposes=affordance.presupposes_name))


def load(session: Session, affordance: Affordance, *, for_update: bool = False,
         universe: Universe | None = None) -> Loaded:
    """The belief of one affordance (row-locked on PostgreSQL when ``for_update``)."""
    if for_update:
        session.execute(select(Belief.id).where(Belief.affordance_id == affordance.id)
                        .with_for_update())
    row = session.scalars(select(Belief).where(Belief.affordance_id == affordance.id)
                          .execution_options(populate_existing=True)).first()
    if row is None:
        raise MissingBelief(f"No hypotheses for {affordance.name!r} yet; "
                            "POST /hypotheses/generate.", field="affordance")
    return _loaded(session, row, universe or current_universe(session))


#: Read-only beliefs by (row id, version, created): a process rebuilds a belief from its
#: stored arrays only when an outcome or a regeneration has changed it.
_CACHE: OrderedDict[tuple, AffordanceBelief] = OrderedDict()
_CACHE_SIZE = 64


def _cached(session: Session, row: Belief, universe: Universe) -> Loaded:
    check_universe(row, universe)
    key = (row.id, row.version, row.created_at)
    with _CACHE_LOCK:
        belief = _CACHE.get(key)
        if belief is not None:
            _CACHE.move_to_end(key)
            return Loaded(row, belief)
    affordance = row.affordance
    belief = load_belief(session, row, name=affordance.name, roles=affordance.roles,
                         presupposes=affordance.presupposes_name)
    with _CACHE_LOCK:
        _CACHE[key] = belief
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return Loaded(row, belief)


def load_all(session: Session, names: list[str] | None = None, *,
             universe: Universe | None = None) -> dict[str, Loaded]:
    """Beliefs by affordance name: the named ones (each must exist) or every stored one.

    The beliefs are shared read-only copies: use :func:`load` with ``for_update`` to change one.
    """
    universe = universe or current_universe(session)
    rows = session.scalars(select(Belief).join(Affordance).options(defer(Belief.state))
                           .order_by(Affordance.name)).all()
    by_name = {r.affordance.name: r for r in rows}
    if names is not None:
        by_key = {name_key(n): n for n in by_name}
        chosen = {}
        for i, name in enumerate(names):
            stored = by_key.get(name_key(name))
            if stored is None:
                exists = session.scalars(select(Affordance.id).where(
                    Affordance.name_key == name_key(name))).first()
                if exists is None:
                    raise NodeNotFound(f"No affordance named {name!r}.", field=f"affordances.{i}")
                raise MissingBelief(f"No hypotheses for {name!r} yet; POST /hypotheses/generate.",
                                    field=f"affordances.{i}")
            chosen[stored] = by_name[stored]
        by_name = chosen
    if not by_name:
        raise MissingBelief("No hypotheses yet; POST /hypotheses/generate first.",
                            field="affordances")
    return {name: _cached(session, row, universe) for name, row in by_name.items()}


def beliefs_by_name(session: Session, *, universe: Universe | None = None
                    ) -> dict[str, AffordanceBelief]:
    """Every stored belief by affordance name (shared read-only copies): what the
    certainty of an affordance that presupposes another needs beside its own."""
    return {name: entry.belief for name, entry in load_all(session, universe=universe).items()}
