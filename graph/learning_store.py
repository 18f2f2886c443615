"""Storing the learning core's beliefs in the graph, and reading graph nodes as its inputs.

A belief is saved as its exact arrays (``numpy.savez``, no pickle) on the ``belief`` row,
the option lists of each pool on ``pool`` rows, and one ``model`` row per model, written
in bulk (COPY on PostgreSQL).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np
from sqlalchemy import delete, insert, select
from sqlalchemy.orm import Session

from graph.errors import InvalidReference, NodeInUse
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


def _arrays(belief: AffordanceBelief) -> dict[str, np.ndarray]:
    if belief.single is not None:
        return {"weights": belief.single.weights}
    pair = belief.pair
    assert pair is not None
    out = {"joint": pair.joint}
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


def save_belief(session: Session, *, affordance_id: int, belief: AffordanceBelief,
                threshold: float, evidence: int) -> Belief:
    """Replace the stored belief, pools and models of one affordance by ``belief``."""
    existing = session.scalars(select(Belief).where(Belief.affordance_id == affordance_id)).first()
    if existing is not None:
        session.execute(delete(Belief).where(Belief.id == existing.id))
        session.flush()
    row = Belief(affordance_id=affordance_id, epsilon=belief.epsilon, threshold=threshold,
                 floor=(belief.single or belief.pair).floor,  # type: ignore[union-attr]
                 universe=universe_document(belief.universe), state=_pack(_arrays(belief)),
                 evidence=evidence, version=0)
    session.add(row)
    session.flush()
    for summary in belief.summaries():
        space = belief.space(summary.role)
        pool = Pool(affordance_id=affordance_id, belief_id=row.id, role=summary.role,
                    options=_space_document(space), power_set=summary.counts.power_set,
                    salient_super_set=summary.counts.salient_super_set,
                    consistent=summary.counts.consistent, size=summary.size,
                    entropy_bits=summary.entropy_bits)
        session.add(pool)
        session.flush()
        _bulk_models(session, pool.id, space.size)
    return row


def load_belief(session: Session, row: Belief, *, name: str, roles: Sequence[str]) -> AffordanceBelief:
    """Rebuild the learning core's belief from its stored arrays and pools."""
    universe = _universe_from(row.universe)
    pools = {p.role: p for p in session.scalars(select(Pool).where(Pool.belief_id == row.id))}
    spaces = {role: _space(universe.relational() if role == "relation" else universe, p.options)
              for role, p in pools.items()}
    counts = {role: PoolCounts(p.power_set, p.salient_super_set, p.consistent)
              for role, p in pools.items()}
    arrays = _unpack(row.state)
    if "weights" in arrays:
        single = RoleBelief(spaces["tool"], row.epsilon, row.floor, arrays["weights"].copy())
        return AffordanceBelief(name, tuple(roles), universe, counts, single=single)
    groups = {role: RoleGroups(spaces[role], arrays[f"{role}_labels"].copy(),
                               arrays[f"{role}_counts"].copy())
              for role in ("tool", "affected", "relation")}
    pair = PairBelief(groups["tool"], groups["affected"], groups["relation"], row.epsilon,
                      row.floor, arrays["joint"].copy())
    return AffordanceBelief(name, tuple(roles), universe, counts, pair=pair)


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
