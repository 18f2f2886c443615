"""Events: appended in the transaction of the change they report, read in id order."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from graph.models import Event

__all__ = ["emit", "events_after", "latest_event_id", "KINDS"]

KINDS = ("experiment.proposed", "experiment.claimed", "experiment.outcome", "pool.changed",
         "run.progress", "run.finished")


def emit(session: Session, kind: str, **payload: Any) -> None:
    """Record an event; it becomes visible when the caller commits."""
    session.add(Event(kind=kind, payload=payload))


def latest_event_id(session: Session) -> int:
    """The id of the newest event (0 when there is none)."""
    return session.scalar(select(func.max(Event.id))) or 0


def events_after(session: Session, after: int, *, kinds: Sequence[str] = (),
                 limit: int = 500, until: int | None = None) -> Sequence[Event]:
    """Events with ids above ``after`` (and at most ``until``), oldest first."""
    stmt = select(Event).where(Event.id > after).order_by(Event.id).limit(limit)
    if until is not None:
        stmt = stmt.where(Event.id <= until)
    if kinds:
        stmt = stmt.where(Event.kind.in_(kinds))
    return session.scalars(stmt).all()
