"""Services for objects, single and in all-or-nothing batches."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sqlalchemy.orm import Session

from app.schemas.common import Page
from app.schemas.objects import ObjectBulkCreate, ObjectCreate, ObjectRead, ObjectUpdate
from graph.errors import GraphError, InvalidReference
from graph.models import Environment, Object
from graph.repositories import objects as repo
from graph.repositories.common import get_node, get_node_by_name
from graph.repositories.property_schema import SchemaIndex, load_schema_index
from app.services.embodied_values import checked_overrides, resettled, settled

__all__ = [
    "with_derived",
    "object_read",
    "list_objects",
    "create_object",
    "create_objects",
    "update_object",
    "delete_object",
]


def object_read(obj: Object) -> ObjectRead:
    return ObjectRead(
        id=obj.id, name=obj.name, environment_id=obj.environment_id,
        environment=obj.environment.name, properties=repo.properties_of(obj),
        attributes=obj.attributes, overrides=list(obj.overrides or []), created_at=obj.created_at, updated_at=obj.updated_at,
    )


def _parse_property_filters(index: SchemaIndex, filters: Sequence[str]) -> list[int]:
    value_ids = []
    for text in filters:
        category, sep, value = text.partition(":")
        if not sep:
            raise InvalidReference(
                f"property filter {text!r} must read category:value, e.g. size:small.",
                field="property",
            )
        resolved = index.resolve({category.strip(): value.strip()}, complete=False, field="property")
        value_ids.extend(v.id for v in resolved.values())
    return value_ids


def list_objects(
    *,
    session: Session,
    environment_id: int | None,
    environment: str | None,
    name: str | None,
    properties: Sequence[str],
    limit: int,
    offset: int,
) -> Page[ObjectRead]:
    value_ids = _parse_property_filters(load_schema_index(session), properties)
    if environment is not None:
        try:
            env_id = get_node_by_name(session, Environment, environment, field="environment").id
        except GraphError:
            return Page(items=[], total=0, limit=limit, offset=offset)
        if environment_id is not None and environment_id != env_id:
            return Page(items=[], total=0, limit=limit, offset=offset)
        environment_id = env_id
    rows, total = repo.list_objects(
        session, environment_id=environment_id, name=name, value_ids=value_ids,
        limit=limit, offset=offset,
    )
    return Page(items=[object_read(r) for r in rows], total=total, limit=limit, offset=offset)


def with_derived(index: SchemaIndex, properties: Mapping[str, str],
                 attributes: Mapping[str, Any] | None, overrides: Sequence[str] = (), *,
                 field: str = "properties") -> dict[str, str]:
    """``properties`` with the embodiment-relative values (:mod:`app.services.embodied_values`)
    the attributes decide: derived where left out, refused where they contradict them
    (unless overridden)."""
    return settled(properties, attributes, index.values, overrides, field=field)


def _create(session: Session, index: SchemaIndex, data: ObjectCreate) -> Object:
    environment = get_node(session, Environment, data.environment_id, field="environment_id")
    attributes = data.attributes.as_document()
    overrides = checked_overrides(data.overrides, data.properties, index.categories)
    values = index.resolve(with_derived(index, data.properties, attributes, overrides),
                           complete=True)
    return repo.create_object(
        session, environment=environment, name=data.name, values=values,
        attributes=attributes, overrides=overrides,
    )


def create_object(*, session: Session, data: ObjectCreate) -> ObjectRead:
    obj = _create(session, load_schema_index(session), data)
    session.commit()
    return object_read(obj)


def create_objects(*, session: Session, data: ObjectBulkCreate) -> list[ObjectRead]:
    """Create every item or none: the first bad item's error names ``items.<i>.<field>``."""
    repo.ensure_unique_names([(item.environment_id, item.name) for item in data.items])
    index = load_schema_index(session)
    created = []
    for i, item in enumerate(data.items):
        try:
            created.append(_create(session, index, item))
        except GraphError as error:
            session.rollback()
            raise error.at(f"items.{i}") from None
    session.commit()
    return [object_read(obj) for obj in created]


def update_object(*, session: Session, obj: Object, data: ObjectUpdate) -> ObjectRead:
    changes = data.changes()
    environment = None
    if "environment_id" in changes:
        environment = get_node(session, Environment, changes["environment_id"],
                               field="environment_id")
    index = load_schema_index(session)
    attributes = data.attributes.as_document() if "attributes" in changes else None
    given = dict(changes.get("properties") or {})
    index.resolve(given, complete=False)           # unknown categories and values first
    properties, overrides = resettled(
        repo.properties_of(obj), obj.overrides, given,
        obj.attributes if attributes is None else attributes, attributes is not None,
        changes.get("overrides"), index.values)
    values = index.resolve(properties, complete=False) if properties else None
    repo.update_object(
        session, obj, name=changes.get("name"), environment=environment, values=values,
        attributes=attributes, overrides=overrides,
    )
    session.commit()
    return object_read(obj)


def delete_object(*, session: Session, obj: Object, cascade: bool = False) -> dict[str, int]:
    """Delete an object; its ground-truth labels go too only with ``cascade``."""
    went = repo.delete_object(session, obj, cascade=cascade)
    session.commit()
    return went
