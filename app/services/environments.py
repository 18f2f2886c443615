"""Services for environments."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.schemas.common import Page
from app.schemas.environments import EnvironmentCreate, EnvironmentRead, EnvironmentUpdate
from graph.models import Environment
from graph.repositories import environments as repo

__all__ = ["list_environments", "create_environment", "update_environment", "delete_environment"]


def list_environments(
    *, session: Session, name: str | None, limit: int, offset: int
) -> Page[EnvironmentRead]:
    rows, total = repo.list_environments(session, name=name, limit=limit, offset=offset)
    return Page(items=[EnvironmentRead.model_validate(r) for r in rows], total=total,
                limit=limit, offset=offset)


def create_environment(*, session: Session, data: EnvironmentCreate) -> EnvironmentRead:
    environment = repo.create_environment(session, **data.model_dump())
    session.commit()
    return EnvironmentRead.model_validate(environment)


def update_environment(
    *, session: Session, environment: Environment, data: EnvironmentUpdate
) -> EnvironmentRead:
    repo.update_environment(session, environment, **data.changes())
    session.commit()
    return EnvironmentRead.model_validate(environment)


def delete_environment(*, session: Session, environment: Environment) -> None:
    repo.delete_environment(session, environment)
    session.commit()
