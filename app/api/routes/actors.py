"""Routes of actors."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, status

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import CurrentActor, Limit, Offset, SessionDep
from app.schemas.agents import ActorCreate, ActorKind, ActorRead, ActorUpdate
from app.schemas.common import Name, Page
from app.services import agents as service

router = APIRouter(route_class=GatedRoute, prefix="/actors", tags=["actors"])


@router.get("")
def list_actors(
    session: SessionDep,
    name: Annotated[Name | None, Query()] = None,
    kind: Annotated[ActorKind | None, Query()] = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> Page[ActorRead]:
    return service.list_actors(session=session, name=name, kind=kind, limit=limit, offset=offset)


@router.post("", status_code=status.HTTP_201_CREATED)
def create_actor(data: ActorCreate, session: SessionDep) -> ActorRead:
    return service.create_actor(session=session, data=data)


@router.get("/{actor_id}")
def read_actor(actor: CurrentActor) -> ActorRead:
    return ActorRead.model_validate(actor)


@router.patch("/{actor_id}")
def update_actor(actor: CurrentActor, data: ActorUpdate, session: SessionDep) -> ActorRead:
    return service.update_actor(session=session, actor=actor, data=data)


@router.delete("/{actor_id}", status_code=status.HTTP_204_NO_CONTENT,
               openapi_extra=needs("admin"))
def delete_actor(actor: CurrentActor, session: SessionDep) -> None:
    service.delete_actor(session=session, actor=actor)
