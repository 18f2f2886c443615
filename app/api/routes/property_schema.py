"""Routes of the property schema."""

from __future__ import annotations

from fastapi import APIRouter, status

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import CurrentCategory, SessionDep
from app.schemas.property_schema import (
    PropertyCategoryCreate,
    PropertyCategoryRead,
    PropertyCategoryUpdate,
)
from app.services import property_schema as service

router = APIRouter(route_class=GatedRoute, prefix="/property-categories", tags=["property schema"])


@router.get("", summary="The whole property schema, in order")
def list_categories(session: SessionDep) -> list[PropertyCategoryRead]:
    return service.list_categories(session=session)


@router.post("", status_code=status.HTTP_201_CREATED)
def create_category(data: PropertyCategoryCreate, session: SessionDep) -> PropertyCategoryRead:
    return service.create_category(session=session, data=data)


@router.get("/{category_id}")
def read_category(category: CurrentCategory) -> PropertyCategoryRead:
    return PropertyCategoryRead.model_validate(category)


@router.patch("/{category_id}")
def update_category(
    category: CurrentCategory, data: PropertyCategoryUpdate, session: SessionDep
) -> PropertyCategoryRead:
    return service.update_category(session=session, category=category, data=data)


@router.delete("/{category_id}", status_code=status.HTTP_204_NO_CONTENT,
               openapi_extra=needs("admin"))
def delete_category(category: CurrentCategory, session: SessionDep) -> None:
    service.delete_category(session=session, category=category)
