"""Hypothesis pools: the pools of a stored belief, their models and learning curves."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from sqlalchemy import Row, select
from sqlalchemy.orm import Session

from graph.models import Affordance, Belief, Model, Pool, PoolHistory

__all__ = ["stored_beliefs", "pools_of", "pools_with_beliefs", "pool_of", "model_ids",
           "history_of"]


def stored_beliefs(session: Session) -> Sequence[Belief]:
    """Every stored belief, in id order."""
    return session.scalars(select(Belief).order_by(Belief.id)).all()


def pools_of(session: Session, belief_id: int) -> Sequence[Pool]:
    """The pools of one belief, in id order (its roles' order)."""
    return session.scalars(select(Pool).where(Pool.belief_id == belief_id).order_by(Pool.id)).all()


def pools_with_beliefs(session: Session) -> Sequence[Row[tuple[Pool, Belief]]]:
    """(pool, its belief) of every pool, by affordance name, then pool id."""
    return session.execute(select(Pool, Belief).join(Belief, Pool.belief_id == Belief.id)
                           .join(Affordance, Pool.affordance_id == Affordance.id)
                           .order_by(Affordance.name, Pool.id)).all()


def pool_of(session: Session, affordance_id: int, role: str) -> Pool | None:
    """The pool of an affordance's role, if its hypotheses were generated."""
    return session.scalars(select(Pool).where(Pool.affordance_id == affordance_id,
                                              Pool.role == role)).first()


def model_ids(session: Session, pool_id: int, flat_indices: Iterable[int]) -> dict[int, int]:
    """``flat index -> model id`` of the pool's models at these flat indices."""
    return dict(session.execute(select(Model.flat_index, Model.id).where(
        Model.pool_id == pool_id, Model.flat_index.in_([int(i) for i in flat_indices]))).all())


def history_of(session: Session, pool_id: int) -> Sequence[PoolHistory]:
    """The learning curve of a pool: its size and entropy after each event, in order."""
    return session.scalars(select(PoolHistory).where(PoolHistory.pool_id == pool_id)
                           .order_by(PoolHistory.id)).all()
