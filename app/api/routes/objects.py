"""Routes of objects."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request, Response, status
from fastapi.responses import JSONResponse

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import CurrentObject, Limit, Offset, SessionDep
from app.limits import within_batch
from app.schemas.common import Id, Name, Page
from app.schemas.objects import ObjectBulkCreate, ObjectCreate, ObjectRead, ObjectUpdate
from app.services import objects as service

router = APIRouter(route_class=GatedRoute, prefix="/objects", tags=["objects"])

PropertyFilter = Annotated[
    list[Annotated[str, Query(max_length=300)]],
    Query(
        alias="property",
        max_length=64,
        description="category:value, repeatable; values of one category are OR-ed, "
        "categories AND-ed (size:small&property=size:medium&property=weight:light).",
    ),
]


@router.get("")
def list_objects(
    session: SessionDep,
    environment_id: Annotated[Id | None, Query()] = None,
    environment: Annotated[Name | None, Query(description="Environment name.")] = None,
    name: Annotated[Name | None, Query()] = None,
    properties: PropertyFilter = [],  # noqa: B006 - FastAPI copies defaults
    limit: Limit = 50,
    offset: Offset = 0,
) -> Page[ObjectRead]:
    return service.list_objects(
        session=session, environment_id=environment_id, environment=environment, name=name,
        properties=properties, limit=limit, offset=offset,
    )


@router.post("", status_code=status.HTTP_201_CREATED)
def create_object(data: ObjectCreate, session: SessionDep) -> ObjectRead:
    return service.create_object(session=session, data=data)


@router.post("/bulk", status_code=status.HTTP_201_CREATED, summary="Create objects, all or none")
def create_objects(data: ObjectBulkCreate, session: SessionDep,
                   request: Request) -> list[ObjectRead]:
    within_batch(request, len(data.items))
    return service.create_objects(session=session, data=data)


@router.get("/{object_id}")
def read_object(obj: CurrentObject) -> ObjectRead:
    return service.object_read(obj)


@router.patch("/{object_id}")
def update_object(obj: CurrentObject, data: ObjectUpdate, session: SessionDep) -> ObjectRead:
    return service.update_object(session=session, obj=obj, data=data)


@router.delete("/{object_id}", status_code=status.HTTP_204_NO_CONTENT,
               openapi_extra=needs("admin"),
               responses={200: {"description": "Deleted with ?cascade=true: what went with it"}})
def delete_object(obj: CurrentObject, session: SessionDep,
                  cascade: Annotated[bool, Query(description="Also delete the object's "
                                                 "ground-truth labels (reported).")] = False,
                  ) -> Response:
    """Refused (409 with ``references``) while actions or experiments use the object, or,
    without ``cascade``, while ground-truth labels name it."""
    went = service.delete_object(session=session, obj=obj, cascade=cascade)
    if not cascade:
        return Response(status_code=status.HTTP_204_NO_CONTENT)
    return JSONResponse({"deleted": {"object": obj.id, **went}})
