"""Routes of affordances."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, status

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import CurrentAffordance, Limit, Offset, SessionDep
from app.schemas.agents import AffordanceCreate, AffordanceRead, AffordanceUpdate
from app.schemas.common import Name, Page
from app.services import agents as service

router = APIRouter(route_class=GatedRoute, prefix="/affordances", tags=["affordances"])


@router.get("")
def list_affordances(
    session: SessionDep,
    name: Annotated[Name | None, Query()] = None,
    limit: Limit = 50,
    offset: Offset = 0,
) -> Page[AffordanceRead]:
    return service.list_affordances(session=session, name=name, limit=limit, offset=offset)


@router.post("", status_code=status.HTTP_201_CREATED)
def create_affordance(data: AffordanceCreate, session: SessionDep) -> AffordanceRead:
    return service.create_affordance(session=session, data=data)


@router.get("/{affordance_id}")
def read_affordance(affordance: CurrentAffordance) -> AffordanceRead:
    return AffordanceRead.model_validate(affordance)


@router.patch("/{affordance_id}")
def update_affordance(
    affordance: CurrentAffordance, data: AffordanceUpdate, session: SessionDep
) -> AffordanceRead:
    return service.update_affordance(session=session, affordance=affordance, data=data)


@router.delete("/{affordance_id}", status_code=status.HTTP_204_NO_CONTENT,
               openapi_extra=needs("admin"))
def delete_affordance(affordance: CurrentAffordance, session: SessionDep) -> None:
    service.delete_affordance(session=session, affordance=affordance)
