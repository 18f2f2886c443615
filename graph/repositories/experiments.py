"""Experiments: open ones claimed under row locks, their snapshots, and what they count.

On PostgreSQL a claim locks the experiment row it takes with ``FOR UPDATE SKIP LOCKED``,
so concurrent claimants never take one experiment twice and never wait for each other;
SQLite serialises writers at ``BEGIN IMMEDIATE`` instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from typing import Any

from sqlalchemy import ColumnElement, Select, and_, func, or_, select
from sqlalchemy.orm import Session

from graph.models import Action, Actor, Affordance, Experiment, Snapshot

__all__ = [
    "is_open",
    "locked_first",
    "open_by_id",
    "next_by_gain",
    "lock_experiment",
    "snapshot_kinds",
    "snapshot_png",
    "done_count",
    "experiment_of_action",
    "experiments_of_action",
    "done_with_actions",
    "tried_cases",
]


def is_open(now: datetime) -> ColumnElement[bool]:
    """The condition of an experiment open for claims at ``now``: proposed, or claimed
    under a lease that has run out."""
    return or_(Experiment.status == "proposed",
               and_(Experiment.status == "claimed", Experiment.lease_expires_at <= now))


def locked_first(session: Session, where: Sequence[ColumnElement[bool]],
                 order: Sequence[Any] = (Experiment.id,)) -> Experiment | None:
    """The first experiment matching ``where``, row-locked on PostgreSQL (rows another
    transaction holds are skipped: that claimant gets them)."""
    stmt = select(Experiment.id).where(*where).order_by(*order).limit(1)
    if session.get_bind().dialect.name == "postgresql":
        stmt = stmt.with_for_update(skip_locked=True)
    found = session.scalars(stmt).first()
    return None if found is None else session.get(Experiment, found)


def open_by_id(session: Session, experiment_id: int, now: datetime) -> Experiment | None:
    """The experiment with this id if it is open for claims at ``now``, row-locked."""
    return locked_first(session, (Experiment.id == experiment_id, is_open(now)))


def next_by_gain(session: Session, now: datetime, *,
                 environment_id: int | None = None) -> Experiment | None:
    """The open experiment on available objects of largest gain (ties by id), in one
    environment if given, row-locked."""
    where = [is_open(now), Experiment.mode == "available"]
    if environment_id is not None:
        where.append(Experiment.environment_id == environment_id)
    return locked_first(session, where, (Experiment.gain.desc(), Experiment.id))


def held_by(session: Session, actor_id: int, now: datetime) -> list[tuple[int, datetime]]:
    """(id, lease end) of the experiments the actor holds under leases not run out at
    ``now``, soonest end first. On PostgreSQL the actor's row is locked first, so that two
    claims of one actor count one after the other."""
    session.execute(select(Actor.id).where(Actor.id == actor_id).with_for_update())
    return [tuple(row) for row in session.execute(
        select(Experiment.id, Experiment.lease_expires_at)
        .where(Experiment.claimed_by_id == actor_id, Experiment.status == "claimed",
               Experiment.lease_expires_at > now)
        .order_by(Experiment.lease_expires_at, Experiment.id))]


def lock_experiment(session: Session, experiment_id: int) -> Experiment | None:
    """Lock the experiment's row (PostgreSQL), then read it as the lock holder sees it."""
    session.execute(select(Experiment.id).where(Experiment.id == experiment_id).with_for_update())
    return session.get(Experiment, experiment_id, populate_existing=True)


def snapshot_kinds(session: Session, experiment_id: int) -> list[str]:
    """The kinds of snapshot an experiment has (``before`` first)."""
    return list(session.scalars(select(Snapshot.kind).where(Snapshot.experiment_id == experiment_id)
                                .order_by(Snapshot.kind.desc())))


def snapshot_png(session: Session, experiment_id: int, kind: str) -> bytes | None:
    """The PNG of one snapshot of an experiment, if it has one of that kind."""
    return session.scalars(select(Snapshot.png).where(Snapshot.experiment_id == experiment_id,
                                                      Snapshot.kind == kind)).first()


def done_count(session: Session, run_id: int) -> int:
    """How many experiments of a run have an outcome."""
    return session.scalar(
        select(func.count()).select_from(Experiment)
        .where(Experiment.run_id == run_id, Experiment.status == "done")) or 0


def experiment_of_action(session: Session, action_id: int) -> int | None:
    """The id of the experiment an action is the outcome of, if any."""
    return session.scalars(select(Experiment.id).where(
        Experiment.action_id == action_id)).first()


def experiments_of_action(action_id: int) -> Select[tuple[int]]:
    """The query counting the experiments an action is the outcome of (a reference for
    :func:`graph.repositories.common.ensure_unreferenced`)."""
    return select(func.count()).select_from(Experiment).where(Experiment.action_id == action_id)


def done_with_actions(session: Session, environment_id: int, run_id: int | None = None
                      ) -> Sequence[tuple[Experiment, Action]]:
    """The finished experiments of an environment (of one run, if given) with the action
    each resulted in, in the order they were proposed."""
    stmt = (select(Experiment, Action).join(Action, Experiment.action_id == Action.id)
            .where(Experiment.environment_id == environment_id, Experiment.status == "done")
            .order_by(Experiment.id))
    if run_id is not None:
        stmt = stmt.where(Experiment.run_id == run_id)
    return [(e, a) for e, a in session.execute(stmt).all()]


def tried_cases(session: Session, environment_id: int, at_least: int
                ) -> list[tuple[str, int, int | None]]:
    """The cases (affordance name, tool id, affected id) of an environment with at least
    ``at_least`` outcomes of experiments recorded (whoever proposed them)."""
    stmt = (select(Affordance.name, Action.tool_id, Action.affected_id)
            .join(Affordance, Affordance.id == Action.affordance_id)
            .where(Action.environment_id == environment_id, Action.source == "experiment")
            .group_by(Affordance.name, Action.tool_id, Action.affected_id)
            .having(func.count() >= at_least))
    return [(name, tool, affected) for name, tool, affected in session.execute(stmt).all()]
