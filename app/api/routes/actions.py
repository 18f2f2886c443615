"""Routes of actions."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, status

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import CurrentAction, Limit, Offset, SessionDep
from app.schemas.actions import ActionCreate, ActionRead, ActionSource, ActionUpdate
from app.schemas.common import Id, Name, Page
from app.services import actions as service

router = APIRouter(route_class=GatedRoute, prefix="/actions", tags=["actions"])


@router.get("")
def list_actions(
    session: SessionDep,
    affordance_id: Annotated[Id | None, Query()] = None,
    actor_id: Annotated[Id | None, Query()] = None,
    environment_id: Annotated[Id | None, Query()] = None,
    object_id: Annotated[Id | None, Query(description="Tool or affected object.")] = None,
    source: Annotated[ActionSource | None, Query()] = None,
    success: Annotated[bool | None, Query()] = None,
    external_id: Annotated[Name | None, Query(description="Your own id for an action.")] = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> Page[ActionRead]:
    return service.list_actions(
        session=session, affordance_id=affordance_id, actor_id=actor_id,
        environment_id=environment_id, object_id=object_id, source=source, success=success,
        external_id=external_id, limit=limit, offset=offset,
    )


@router.post("", status_code=status.HTTP_201_CREATED)
def create_action(data: ActionCreate, session: SessionDep) -> ActionRead:
    return service.create_action(session=session, data=data)


@router.get("/{action_id}")
def read_action(action: CurrentAction) -> ActionRead:
    return service.action_read(action)


@router.patch("/{action_id}")
def update_action(action: CurrentAction, data: ActionUpdate, session: SessionDep) -> ActionRead:
    return service.update_action(session=session, action=action, data=data)


@router.delete("/{action_id}", status_code=status.HTTP_204_NO_CONTENT,
               openapi_extra=needs("admin"))
def delete_action(action: CurrentAction, session: SessionDep) -> None:
    service.delete_action(session=session, action=action)
