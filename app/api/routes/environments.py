"""Routes of environments."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, status

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import CurrentEnvironment, Limit, Offset, SessionDep
from app.schemas.common import Name, Page
from app.schemas.environments import EnvironmentCreate, EnvironmentRead, EnvironmentUpdate
from app.services import environments as service

router = APIRouter(route_class=GatedRoute, prefix="/environments", tags=["environments"])


@router.get("")
def list_environments(
    session: SessionDep,
    name: Annotated[Name | None, Query()] = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> Page[EnvironmentRead]:
    return service.list_environments(session=session, name=name, limit=limit, offset=offset)


@router.post("", status_code=status.HTTP_201_CREATED)
def create_environment(data: EnvironmentCreate, session: SessionDep) -> EnvironmentRead:
    return service.create_environment(session=session, data=data)


@router.get("/{environment_id}")
def read_environment(environment: CurrentEnvironment) -> EnvironmentRead:
    return EnvironmentRead.model_validate(environment)


@router.patch("/{environment_id}")
def update_environment(
    environment: CurrentEnvironment, data: EnvironmentUpdate, session: SessionDep
) -> EnvironmentRead:
    return service.update_environment(session=session, environment=environment, data=data)


@router.delete("/{environment_id}", status_code=status.HTTP_204_NO_CONTENT,
               openapi_extra=needs("admin"))
def delete_environment(environment: CurrentEnvironment, session: SessionDep) -> None:
    service.delete_environment(session=session, environment=environment)
