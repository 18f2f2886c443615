"""Services for the property schema."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.schemas.property_schema import (
    PropertyCategoryCreate,
    PropertyCategoryRead,
    PropertyCategoryUpdate,
)
from graph.models import PropertyCategory
from graph.repositories import property_schema as repo

__all__ = ["list_categories", "create_category", "update_category", "delete_category"]


def list_categories(*, session: Session) -> list[PropertyCategoryRead]:
    return [PropertyCategoryRead.model_validate(c) for c in repo.list_categories(session)]


def create_category(*, session: Session, data: PropertyCategoryCreate) -> PropertyCategoryRead:
    category = repo.create_category(session, **data.model_dump())
    session.commit()
    return PropertyCategoryRead.model_validate(category)


def update_category(
    *, session: Session, category: PropertyCategory, data: PropertyCategoryUpdate
) -> PropertyCategoryRead:
    repo.update_category(session, category, **data.changes())
    session.commit()
    return PropertyCategoryRead.model_validate(category)


def delete_category(*, session: Session, category: PropertyCategory) -> None:
    repo.delete_category(session, category)
    session.commit()
