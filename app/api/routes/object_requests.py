"""Routes of object requests: the ideal objects a person is asked to bring."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Query

from app.auth_gate import GatedRoute
from app.deps import CurrentExperiment, Limit, Offset, SessionDep
from app.schemas.common import Name, Page
from app.schemas.object_requests import FulfilIn, ObjectRequestRead
from app.services import object_requests as service
from graph.db import retrying
from graph.errors import NodeNotFound

router = APIRouter(route_class=GatedRoute, prefix="/object-requests", tags=["experiments"])


@router.get("", summary="Object requests (ideal-object experiments), newest first")
def list_requests(
    session: SessionDep,
    status: Annotated[Literal["open", "fulfilled", "cancelled"] | None, Query()] = None,
    environment: Annotated[Name | None, Query()] = None,
    limit: Limit = 50, offset: Offset = 0,
) -> Page[ObjectRequestRead]:
    return service.list_requests(session=session, status=status, environment=environment,
                                 limit=limit, offset=offset)


@router.get("/{experiment_id}", summary="One object request")
def read_request(experiment: CurrentExperiment) -> ObjectRequestRead:
    if experiment.ideal is None:
        raise NodeNotFound(f"No object request {experiment.id}.", field="experiment_id")
    return service.read_request(experiment)


@router.post("/{experiment_id}/fulfil",
             summary="Give the request the objects a person brought; robots then claim it")
def fulfil(experiment: CurrentExperiment, data: FulfilIn, session: SessionDep) -> ObjectRequestRead:
    return retrying(session, lambda: service.fulfil(session=session, experiment=experiment,
                                                    data=data))
