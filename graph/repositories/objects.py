"""Objects: one value per property category (``HAS_VALUE``), in one environment (``IN``)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sqlalchemy import Select, delete, func, or_, select, update
from sqlalchemy.orm import Session

from graph.errors import DuplicateNode, NodeNotFound
from graph.models import (
    Action,
    Environment,
    Experiment,
    GroundTruth,
    HasValue,
    Object,
    PropertyValue,
)
from graph.names import name_key
from graph.repositories.common import Page, ensure_unique, ensure_unreferenced, page

__all__ = [
    "list_objects",
    "objects_of",
    "object_by_name",
    "create_object",
    "ensure_unique_names",
    "update_object",
    "delete_object",
    "properties_of",
    "touch_environment",
]


def properties_of(obj: Object) -> dict[str, str]:
    """``{category name: value name}`` of an object, in schema order."""
    pairs = sorted(
        obj.has_values, key=lambda hv: (hv.value.category.position, hv.value.category.id)
    )
    return {hv.value.category.name: hv.value.name for hv in pairs}


def list_objects(
    session: Session,
    *,
    environment_id: int | None = None,
    name: str | None = None,
    value_ids: Sequence[int] = (),
    limit: int,
    offset: int,
) -> Page:
    """Objects filtered by environment, name, and held values.

    ``value_ids`` of one category are OR-ed and categories are AND-ed, as in a causal
    model: ``size=small, size=medium, weight=light`` means (small or medium) and light.
    """
    stmt = select(Object).order_by(Object.id)
    if environment_id is not None:
        stmt = stmt.where(Object.environment_id == environment_id)
    if name is not None:
        stmt = stmt.where(Object.name_key == name_key(name))
    by_category: dict[int, list[int]] = {}
    for value in session.scalars(select(PropertyValue).where(PropertyValue.id.in_(value_ids))):
        by_category.setdefault(value.category_id, []).append(value.id)
    for ids in by_category.values():
        held = select(HasValue.object_id).where(HasValue.property_value_id.in_(ids))
        stmt = stmt.where(Object.id.in_(held))
    return page(session, stmt, limit=limit, offset=offset)


def objects_of(environment: Environment) -> Select[tuple[Object]]:
    """The query of an environment's objects, in id order (the order candidates are
    numbered in by selection, predictions and executors)."""
    return select(Object).where(Object.environment_id == environment.id).order_by(Object.id)


def object_by_name(
    session: Session, environment: Environment, name: str, field: str = "name"
) -> Object:
    """The object of ``environment`` with this name, in any case and normalisation, or
    :class:`NodeNotFound` naming ``field``."""
    obj = session.scalars(select(Object).where(
        Object.environment_id == environment.id, Object.name_key == name_key(name))).first()
    if obj is None:
        raise NodeNotFound(f"No object {name!r} in environment {environment.name!r}.",
                           field=field, name=name)
    return obj


def touch_environment(session: Session, environment_id: int) -> None:
    """Count one more change to the objects of an environment (in the caller's transaction)."""
    session.execute(update(Environment).where(Environment.id == environment_id)
                    .values(revision=Environment.revision + 1)
                    .execution_options(synchronize_session=False))


def create_object(
    session: Session,
    *,
    environment: Environment,
    name: str,
    values: Mapping[int, PropertyValue],
    attributes: dict[str, Any] | None = None,
    overrides: Sequence[str] = (),
) -> Object:
    """Add an object; ``values`` maps every category id to the value it holds."""
    ensure_unique(session, Object, name, scope={"environment_id": environment.id})
    obj = Object(name=name, environment=environment, attributes=attributes or {},
                 overrides=list(overrides))
    obj.has_values = [
        HasValue(category_id=category_id, property_value_id=value.id)
        for category_id, value in values.items()
    ]
    session.add(obj)
    session.flush()
    touch_environment(session, environment.id)
    session.refresh(obj, ["has_values"])
    return obj


def ensure_unique_names(names: Sequence[tuple[int, str]], *, field: str = "items") -> None:
    """Raise :class:`DuplicateNode` when a batch names one object twice in one environment,
    in any case and normalisation."""
    seen: dict[tuple[int, str], int] = {}
    for index, (environment_id, name) in enumerate(names):
        key = (environment_id, name_key(name))
        if key in seen:
            first = names[seen[key]][1]
            what = (f"both name {name!r}" if first == name else
                    f"name {first!r} and {name!r}, which differ only in case or normalisation,")
            raise DuplicateNode(
                f"Items {seen[key]} and {index} {what} in one environment.",
                field=f"{field}.{index}.name",
            )
        seen[key] = index


def update_object(
    session: Session,
    obj: Object,
    *,
    name: str | None = None,
    environment: Environment | None = None,
    values: Mapping[int, PropertyValue] | None = None,
    attributes: dict[str, Any] | None = None,
    overrides: Sequence[str] | None = None,
) -> Object:
    """Rename, move, change some property values, or replace the attributes or the
    overrides of an object."""
    target_env = environment or obj.environment
    target_name = name if name is not None else obj.name
    for environment_id in {obj.environment_id, target_env.id}:
        touch_environment(session, environment_id)
    if (target_name, target_env.id) != (obj.name, obj.environment_id):
        ensure_unique(
            session, Object, target_name, exclude_id=obj.id,
            scope={"environment_id": target_env.id},
        )
    obj.name = target_name
    obj.environment = target_env
    if values:
        held = {hv.category_id: hv for hv in obj.has_values}
        for category_id, value in values.items():
            if category_id in held:
                held[category_id].property_value_id = value.id
            else:
                obj.has_values.append(
                    HasValue(category_id=category_id, property_value_id=value.id)
                )
    if attributes is not None:
        obj.attributes = attributes
    if overrides is not None and list(overrides) != obj.overrides:
        obj.overrides = list(overrides)
    session.flush()
    session.refresh(obj)
    return obj


def delete_object(session: Session, obj: Object, *, cascade: bool = False) -> dict[str, int]:
    """Remove an object that no action, experiment or (unless ``cascade``) ground-truth
    label refers to; returns what went with it (``{"ground_truth": n}``)."""
    either = (lambda model: or_(model.tool_id == obj.id, model.affected_id == obj.id))
    references = {
        "actions": select(func.count()).select_from(Action).where(either(Action)),
        "experiments": select(func.count()).select_from(Experiment).where(either(Experiment)),
    }
    labels = select(func.count()).select_from(GroundTruth).where(either(GroundTruth))
    if not cascade:
        references["ground_truth"] = labels
    ensure_unreferenced(session, obj, references)
    touch_environment(session, obj.environment_id)
    went = {"ground_truth": int(session.scalar(labels) or 0)}
    session.execute(delete(GroundTruth).where(either(GroundTruth)))
    session.delete(obj)
    session.flush()
    return went
