"""Typed FastAPI dependencies: the session, paging, and load-or-404 of path ids."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Path, Query, Request
from sqlalchemy.orm import Session

from app.schemas.common import MAX_ID, MAX_PAGE_SIZE
from graph.models import (
    Action,
    Actor,
    Affordance,
    Environment,
    Experiment,
    Network,
    Object,
    Plan,
    PropertyCategory,
    Run,
)
from graph.repositories.common import get_node

__all__ = [
    "get_session",
    "SessionDep",
    "get_write_session",
    "WriteSessionDep",
    "get_read_session",
    "ReadSessionDep",
    "PathId",
    "Limit",
    "Offset",
    "CurrentCategory",
    "CurrentEnvironment",
    "CurrentObject",
    "CurrentAffordance",
    "CurrentActor",
    "CurrentAction",
    "CurrentExperiment",
    "CurrentRun",
    "CurrentPlan",
    "CurrentNetwork",
]


_READS = frozenset({"GET", "HEAD", "OPTIONS"})


def _session(maker) -> Iterator[Session]:
    session = maker()
    try:
        yield session
    finally:
        session.close()


def get_session(request: Request) -> Iterator[Session]:
    """One session per request; whatever a service did not commit is rolled back.

    Requests that may write get a write session: on SQLite its transaction takes the
    write lock at BEGIN, so concurrent writers wait for each other (busy timeout)
    instead of failing when a read transaction would upgrade to a write.
    """
    state = request.app.state
    yield from _session(state.sessionmaker if request.method in _READS
                        else state.write_sessionmaker)


def get_write_session(request: Request) -> Iterator[Session]:
    """A write session whatever the method."""
    yield from _session(request.app.state.write_sessionmaker)


def get_read_session(request: Request) -> Iterator[Session]:
    """A read session whatever the method (POST endpoints that only compute, such as
    predictions, must not queue behind SQLite's write lock)."""
    yield from _session(request.app.state.sessionmaker)


SessionDep = Annotated[Session, Depends(get_session)]
WriteSessionDep = Annotated[Session, Depends(get_write_session)]
ReadSessionDep = Annotated[Session, Depends(get_read_session)]
Limit = Annotated[int, Query(ge=1, le=MAX_PAGE_SIZE, description="Page size.")]
Offset = Annotated[int, Query(ge=0, le=MAX_ID, description="Rows to skip.")]


#: A path id: out-of-range values answer 422 before any query runs.
PathId = Annotated[int, Path(ge=1, le=MAX_ID)]


def valid_category_id(category_id: PathId, session: SessionDep) -> PropertyCategory:
    return get_node(session, PropertyCategory, category_id, field="category_id")


def valid_environment_id(environment_id: PathId, session: SessionDep) -> Environment:
    return get_node(session, Environment, environment_id, field="environment_id")


def valid_object_id(object_id: PathId, session: SessionDep) -> Object:
    return get_node(session, Object, object_id, field="object_id")


def valid_affordance_id(affordance_id: PathId, session: SessionDep) -> Affordance:
    return get_node(session, Affordance, affordance_id, field="affordance_id")


def valid_actor_id(actor_id: PathId, session: SessionDep) -> Actor:
    return get_node(session, Actor, actor_id, field="actor_id")


def valid_action_id(action_id: PathId, session: SessionDep) -> Action:
    return get_node(session, Action, action_id, field="action_id")


def valid_experiment_id(experiment_id: PathId, session: SessionDep) -> Experiment:
    return get_node(session, Experiment, experiment_id, field="experiment_id")


def valid_run_id(run_id: PathId, session: SessionDep) -> Run:
    return get_node(session, Run, run_id, field="run_id")


def valid_plan_id(plan_id: PathId, session: SessionDep) -> Plan:
    return get_node(session, Plan, plan_id, field="plan_id")


def valid_network_id(network_id: PathId, session: SessionDep) -> Network:
    return get_node(session, Network, network_id, field="network_id")


CurrentCategory = Annotated[PropertyCategory, Depends(valid_category_id)]
CurrentEnvironment = Annotated[Environment, Depends(valid_environment_id)]
CurrentObject = Annotated[Object, Depends(valid_object_id)]
CurrentAffordance = Annotated[Affordance, Depends(valid_affordance_id)]
CurrentActor = Annotated[Actor, Depends(valid_actor_id)]
CurrentAction = Annotated[Action, Depends(valid_action_id)]
CurrentExperiment = Annotated[Experiment, Depends(valid_experiment_id)]
CurrentRun = Annotated[Run, Depends(valid_run_id)]
CurrentPlan = Annotated[Plan, Depends(valid_plan_id)]
CurrentNetwork = Annotated[Network, Depends(valid_network_id)]
