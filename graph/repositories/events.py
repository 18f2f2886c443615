"""Events: appended in the transaction of the change they report, read in id order."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from graph.models import Event

__all__ = ["emit", "events_after", "KINDS"]

KINDS = ("experiment.proposed", "experiment.claimed", "experiment.outcome", "pool.changed",
         "run.progress", "run.finished")


def emit(session: Session, kind: str, **payload: Any) -> None:
    """Record an event; it becomes visible when the caller commits."""
    session.add(Event(kind=kind, payload=payload))


def events_after(session: Session, after: int, *, kinds: Sequence[str] = (),
                 limit: int = 500) -> Sequence[Event]:
    stmt = select(Event).where(Event.id > after).order_by(Event.id).limit(limit)
    if kinds:
        stmt = stmt.where(Event.kind.in_(kinds))
    return session.scalars(stmt).all()
