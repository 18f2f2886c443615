"""Storing the learning core's beliefs in the graph, and reading graph nodes as its inputs.

A belief is saved as its exact arrays (``numpy.savez``, no pickle: the integer mistake
counts of :mod:`learning.belief`) on the ``belief`` row, the option lists of each pool on
``pool`` rows, and one ``model`` row per model, written in bulk (COPY on PostgreSQL).
Regenerating updates these rows in place, so pools keep their ids and learning curves.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np
from sqlalchemy import delete, insert, select
from sqlalchemy.orm import Session

from graph.errors import InvalidReference, NodeInUse, StaleBelief
from graph.models import Belief, Model, Object, Pool, PoolHistory, PropertyCategory
from graph.repositories.objects import properties_of
from learning.belief import PairBelief, RoleBelief, RoleGroups
from learning.errors import LearningError
from learning.generation import PoolCounts
from learning.pools import AffordanceBelief
from learning.space import OptionSpace
from learning.universe import Category, Universe

__all__ = [
    "universe_of",
    "universe_document",
    "object_codes",
    "save_belief",
    "load_belief",
    "lock_belief",
    "is_stale",
    "store_update",
    "append_history",
    "check_universe",
    "MODEL_COPY_BATCH",
]

MODEL_COPY_BATCH = 100_000


def universe_of(categories: Sequence[PropertyCategory]) -> Universe:
    """The learning universe of the stored property schema, in schema order."""
    return Universe(tuple(Category(c.name, tuple(v.name for v in c.values), c.ordinal)
                          for c in categories))


def universe_document(universe: Universe) -> dict[str, Any]:
    return {"categories": [{"name": c.name, "values": list(c.values), "ordinal": c.ordinal}
                           for c in universe.categories]}


def _universe_from(document: dict[str, Any]) -> Universe:
    return Universe(tuple(Category(c["name"], tuple(c["values"]), c["ordinal"])
                          for c in document["categories"]))


def object_codes(universe: Universe, objects: Sequence[Object], *, field: str = "objects") -> np.ndarray:
    """Value codes of stored objects (``InvalidReference`` if the schema has moved on)."""
    try:
        return universe.encode_many([properties_of(o) for o in objects], field=field)
    except LearningError as error:
        raise InvalidReference(
            f"{error.detail}; the property schema changed since the hypotheses were generated: "
            "regenerate them", field=error.field) from error


def _space_document(space: OptionSpace) -> dict[str, Any]:
    return {"categories": [c.name for c in space.universe.categories],
            "masks": [list(o) for o in space.options]}


def _space(universe: Universe, document: dict[str, Any]) -> OptionSpace:
    return OptionSpace(universe, tuple(tuple(m) for m in document["masks"]))


def _pack(arrays: dict[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def _unpack(blob: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(blob), allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


#: Keys of the posterior's arrays in the stored blob; a blob without ``mistakes`` was
#: written by an earlier release that kept pruned float weights (see StaleBelief).
_MISTAKES = "mistakes"
#: The outcome count at the last attempt to grow the pools (learning.growth); absent in
#: beliefs stored before pools could grow: 0.
_GROWN_AT = "grown_at"


def _arrays(belief: AffordanceBelief) -> dict[str, np.ndarray]:
    grown = {_GROWN_AT: np.array([belief.grown_at], dtype=np.int64)}
    if belief.single is not None:
        return {_MISTAKES: belief.single.mistakes, **grown}
    pair = belief.pair
    assert pair is not None
    out = {_MISTAKES: pair.mistakes, **grown}
    for role, groups in pair.roles().items():
        out[f"{role}_labels"] = groups.labels
        out[f"{role}_counts"] = groups.counts
    return out


def _bulk_models(session: Session, pool_id: int, size: int) -> None:
    connection = session.connection()
    if connection.dialect.name == "postgresql":
        raw = connection.connection.driver_connection
        with raw.cursor() as cursor:
            with cursor.copy("COPY model (pool_id, flat_index) FROM STDIN") as copy:
                for start in range(0, size, MODEL_COPY_BATCH):
                    stop = min(size, start + MODEL_COPY_BATCH)
                    copy.write("".join(f"{pool_id}\t{i}\n" for i in range(start, stop)))
        return
    for start in range(0, size, MODEL_COPY_BATCH):
        stop = min(size, start + MODEL_COPY_BATCH)
        connection.execute(insert(Model), [{"pool_id": pool_id, "flat_index": i}
                                           for i in range(start, stop)])


def lock_belief(session: Session, affordance_id: int) -> Belief | None:
    """The stored belief of an affordance, row-locked on PostgreSQL (``FOR UPDATE``: the
    lock outcomes take), read as the lock holder sees it; ``None`` when there is none."""
    session.execute(select(Belief.id).where(Belief.affordance_id == affordance_id)
                    .with_for_update())
    return session.scalars(select(Belief).where(Belief.affordance_id == affordance_id)
                           .execution_options(populate_existing=True)).first()


def save_belief(session: Session, *, affordance_id: int, belief: AffordanceBelief,
                threshold: float, evidence: int) -> Belief:
    """Store ``belief`` as the affordance's belief: in place when one exists (the caller
    holds its lock), so its pools and their learning curves stay; a pool's model rows are
    rewritten only when its models changed."""
    row = session.scalars(select(Belief).where(Belief.affordance_id == affordance_id)).first()
    fields = dict(epsilon=belief.epsilon, threshold=threshold,
                  floor=(belief.single or belief.pair).floor,  # type: ignore[union-attr]
                  universe=universe_document(belief.universe), state=_pack(_arrays(belief)),
                  evidence=evidence)
    if row is None:
        row = Belief(affordance_id=affordance_id, version=0, **fields)
        session.add(row)
    else:
        for name, value in fields.items():
            setattr(row, name, value)
        row.version += 1
    session.flush()
    pools = {p.role: p for p in session.scalars(select(Pool).where(Pool.belief_id == row.id))}
    for summary in belief.summaries():
        space = belief.space(summary.role)
        options = _space_document(space)
        pool = pools.get(summary.role)
        if pool is None:
            pool = Pool(affordance_id=affordance_id, belief_id=row.id, role=summary.role,
                        options=options)
            session.add(pool)
            rewrite = True
        else:
            rewrite = pool.options != options
            if rewrite:
                session.execute(delete(Model).where(Model.pool_id == pool.id))
            pool.options = options
        pool.power_set = summary.counts.power_set
        pool.salient_super_set = summary.counts.salient_super_set
        pool.consistent = summary.counts.consistent
        pool.size, pool.entropy_bits = summary.size, summary.entropy_bits
        session.flush()
        if rewrite:
            _bulk_models(session, pool.id, space.size)
    return row


def load_belief(session: Session, row: Belief, *, name: str, roles: Sequence[str],
                presupposes: str | None = None) -> AffordanceBelief:
    """Rebuild the learning core's belief from its stored arrays and pools."""
    universe = _universe_from(row.universe)
    pools = {p.role: p for p in session.scalars(select(Pool).where(Pool.belief_id == row.id))}
    spaces = {role: _space(universe.relational() if role == "relation" else universe, p.options)
              for role, p in pools.items()}
    counts = {role: PoolCounts(p.power_set, p.salient_super_set, p.consistent)
              for role, p in pools.items()}
    arrays = _unpack(row.state)
    if _MISTAKES not in arrays:
        raise StaleBelief(
            f"The stored posterior of {name!r} was written by an earlier release that pruned "
            "models; run `akg migrate` (or POST /hypotheses/generate) to rebuild it from the "
            "recorded evidence.", field="affordance", affordance=name)
    grown_at = int(arrays[_GROWN_AT][0]) if _GROWN_AT in arrays else 0
    if "tool_labels" not in arrays:
        single = RoleBelief(spaces["tool"], row.epsilon, row.floor, arrays[_MISTAKES].copy())
        return AffordanceBelief(name, tuple(roles), universe, counts, single=single,
                                presupposes=presupposes, grown_at=grown_at)
    groups = {role: RoleGroups(spaces[role], arrays[f"{role}_labels"].copy(),
                               arrays[f"{role}_counts"].copy())
              for role in ("tool", "affected", "relation")}
    pair = PairBelief(groups["tool"], groups["affected"], groups["relation"], row.epsilon,
                      row.floor, arrays[_MISTAKES].copy())
    return AffordanceBelief(name, tuple(roles), universe, counts, pair=pair,
                            presupposes=presupposes, grown_at=grown_at)


def is_stale(row: Belief) -> bool:
    """Whether the row holds a posterior in the older, pruned format."""
    return _MISTAKES not in _unpack(row.state)


def store_update(session: Session, row: Belief, belief: AffordanceBelief) -> None:
    """Write an updated posterior back (the caller holds the row lock)."""
    row.state = _pack(_arrays(belief))
    row.version += 1
    row.evidence += 1
    pools = {p.role: p for p in session.scalars(select(Pool).where(Pool.belief_id == row.id))}
    for summary in belief.summaries():
        pools[summary.role].size = summary.size
        pools[summary.role].entropy_bits = summary.entropy_bits


def append_history(session: Session, row: Belief, *, event: str,
                   experiment_id: int | None = None) -> None:
    for pool in session.scalars(select(Pool).where(Pool.belief_id == row.id)):
        session.add(PoolHistory(pool_id=pool.id, experiment_id=experiment_id, event=event,
                                size=pool.size, entropy_bits=pool.entropy_bits))


def check_universe(row: Belief, universe: Universe) -> None:
    """The stored belief must have been generated over the current schema."""
    if row.universe != universe_document(universe):
        raise NodeInUse("The property schema changed since the hypotheses were generated; "
                        "regenerate them (POST /hypotheses/generate).", field="property schema")
