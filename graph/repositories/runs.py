"""Learning runs: which are active (queued or running, so holding a worker process)."""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import select
from sqlalchemy.orm import Session

from graph.models import Run

__all__ = ["ACTIVE", "active_runs", "active_ids"]

#: The statuses of a run that holds (or is about to hold) a worker process.
ACTIVE = ("queued", "running")


def active_runs(session: Session) -> Sequence[Run]:
    """The runs that are queued or running."""
    return session.scalars(select(Run).where(Run.status.in_(ACTIVE))).all()


def active_ids(session: Session) -> list[int]:
    """The ids of the runs that are queued or running, in id order."""
    return list(session.scalars(select(Run.id).where(Run.status.in_(ACTIVE)).order_by(Run.id)))
