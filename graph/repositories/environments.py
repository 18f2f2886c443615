"""Environments: the places whose objects a robot can act on."""

from __future__ import annotations

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from graph.models import Action, Environment, Experiment, Object, Plan, Run
from graph.names import name_key
from graph.repositories.common import Page, ensure_unique, ensure_unreferenced, page

__all__ = ["list_environments", "create_environment", "update_environment", "delete_environment"]


def list_environments(
    session: Session, *, name: str | None = None, limit: int, offset: int
) -> Page:
    stmt = select(Environment).order_by(Environment.id)
    if name is not None:
        stmt = stmt.where(Environment.name_key == name_key(name))
    return page(session, stmt, limit=limit, offset=offset)


def create_environment(session: Session, *, name: str, description: str = "") -> Environment:
    ensure_unique(session, Environment, name)
    environment = Environment(name=name, description=description)
    session.add(environment)
    session.flush()
    return environment


def update_environment(
    session: Session,
    environment: Environment,
    *,
    name: str | None = None,
    description: str | None = None,
) -> Environment:
    if name is not None and name != environment.name:
        ensure_unique(session, Environment, name, exclude_id=environment.id)
        environment.name = name
    if description is not None:
        environment.description = description
    session.flush()
    return environment


def delete_environment(session: Session, environment: Environment) -> None:
    """Remove an empty environment; one with objects or actions is refused."""
    ensure_unreferenced(
        session,
        environment,
        {
            "objects": select(func.count()).select_from(Object).where(
                Object.environment_id == environment.id),
            "actions": select(func.count()).select_from(Action).where(
                Action.environment_id == environment.id),
            "experiments": select(func.count()).select_from(Experiment).where(
                Experiment.environment_id == environment.id),
            "runs": select(func.count()).select_from(Run).where(
                Run.environment_id == environment.id),
            "plans": select(func.count()).select_from(Plan).where(
                Plan.environment_id == environment.id),
        },
    )
    session.delete(environment)
    session.flush()
