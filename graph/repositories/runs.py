"""Learning runs: which are active (queued or running, so holding a worker process)."""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from graph.models import Run

__all__ = ["ACTIVE", "active_runs", "active_ids", "lock_admission"]

#: The PostgreSQL advisory lock that admits one new run at a time (an arbitrary key).
_ADMISSION_LOCK = 0x616B_6772  # "akgr"

#: The statuses of a run that holds (or is about to hold) a worker process.
ACTIVE = ("queued", "running")


def active_runs(session: Session) -> Sequence[Run]:
    """The runs that are queued or running."""
    return session.scalars(select(Run).where(Run.status.in_(ACTIVE))).all()


def active_ids(session: Session, *, api_key_id: int | None = None) -> list[int]:
    """The ids of the runs that are queued or running (those started with one API key,
    if given), in id order."""
    stmt = select(Run.id).where(Run.status.in_(ACTIVE)).order_by(Run.id)
    if api_key_id is not None:
        stmt = stmt.where(Run.api_key_id == api_key_id)
    return list(session.scalars(stmt))


def lock_admission(session: Session) -> None:
    """Admit runs one at a time until the caller commits, so that two concurrent requests
    cannot both count a free place (PostgreSQL: a transaction-level advisory lock; SQLite
    write sessions already hold the database's write lock)."""
    if session.get_bind().dialect.name == "postgresql":
        session.execute(select(func.pg_advisory_xact_lock(_ADMISSION_LOCK)))
