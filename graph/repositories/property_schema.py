"""The property schema: categories, their ordered values, and resolving ``{category: value}`` maps."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from sqlalchemy import func, insert, literal, select, update
from sqlalchemy.orm import Session

from graph.errors import InvalidReference, NodeInUse
from graph.models import HasValue, Object, PropertyCategory, PropertyValue, SchemaRevision
from graph.repositories.common import ensure_unique, ensure_unreferenced, get_node_by_name

__all__ = [
    "SchemaIndex",
    "list_categories",
    "load_schema_index",
    "create_category",
    "update_category",
    "delete_category",
    "get_category_by_name",
    "touch_schema",
]


def touch_schema(session: Session) -> None:
    """Count one more change to the property schema (in the caller's transaction)."""
    session.execute(update(SchemaRevision).values(revision=SchemaRevision.revision + 1)
                    .execution_options(synchronize_session=False))


def list_categories(session: Session) -> Sequence[PropertyCategory]:
    """Every category in schema order, each with its values in rank order."""
    return session.scalars(
        select(PropertyCategory).order_by(PropertyCategory.position, PropertyCategory.id)
    ).all()


def get_category_by_name(session: Session, name: str) -> PropertyCategory:
    return get_node_by_name(session, PropertyCategory, name)


@dataclass(frozen=True)
class SchemaIndex:
    """A snapshot of the schema for resolving value names, built once per request."""

    categories: dict[str, PropertyCategory]
    values: dict[str, dict[str, PropertyValue]]

    @classmethod
    def of(cls, categories: Sequence[PropertyCategory]) -> "SchemaIndex":
        return cls(
            categories={c.name: c for c in categories},
            values={c.name: {v.name: v for v in c.values} for c in categories},
        )

    def resolve(
        self, properties: Mapping[str, str], *, complete: bool, field: str = "properties"
    ) -> dict[int, PropertyValue]:
        """Map ``{category name: value name}`` to ``{category id: PropertyValue}``.

        Raises
        ------
        InvalidReference
            For an unknown category or value (naming ``properties.<category>`` and
            listing what is allowed) and, when ``complete``, for a missing category.
        """
        resolved: dict[int, PropertyValue] = {}
        for category_name, value_name in properties.items():
            category = self.categories.get(category_name)
            if category is None:
                raise InvalidReference(
                    f"Unknown property category {category_name!r}.",
                    field=f"{field}.{category_name}",
                    allowed=list(self.categories),
                )
            value = self.values[category_name].get(value_name)
            if value is None:
                allowed = [v.name for v in category.values]
                raise InvalidReference(
                    f"{value_name!r} is not a value of {category_name!r}; "
                    f"allowed: {', '.join(allowed)}.",
                    field=f"{field}.{category_name}",
                    allowed=allowed,
                )
            resolved[category.id] = value
        if complete:
            missing = [name for name in self.categories if name not in properties]
            if missing:
                allowed = [v.name for v in self.categories[missing[0]].values]
                raise InvalidReference(
                    f"Every object needs one value per category; missing: {', '.join(missing)}.",
                    field=f"{field}.{missing[0]}",
                    missing=missing,
                    allowed=allowed,
                )
        return resolved


def load_schema_index(session: Session) -> SchemaIndex:
    return SchemaIndex.of(list_categories(session))


def _check_values(values: Sequence[str]) -> None:
    seen: set[str] = set()
    for i, value in enumerate(values):
        if value in seen:
            raise InvalidReference(f"Value {value!r} is listed twice.", field=f"values.{i}")
        seen.add(value)


def create_category(
    session: Session,
    *,
    name: str,
    values: Sequence[str],
    ordinal: bool = False,
    description: str = "",
    position: int | None = None,
    default_value: str | None = None,
) -> PropertyCategory:
    """Add a category with its values (in order).

    Objects must keep one value per category, so when objects already exist the new
    category needs ``default_value``, which every existing object then gets.
    """
    ensure_unique(session, PropertyCategory, name)
    _check_values(values)
    existing_objects = session.scalar(select(func.count()).select_from(Object)) or 0
    if default_value is not None and default_value not in values:
        raise InvalidReference(
            f"default_value {default_value!r} is not one of the category's values.",
            field="default_value",
            allowed=list(values),
        )
    if existing_objects and default_value is None:
        raise NodeInUse(
            f"{existing_objects} objects exist and each needs a value of the new category; "
            "give default_value.",
            field="default_value",
        )
    if position is None:
        position = (session.scalar(select(func.max(PropertyCategory.position))) or 0) + 1
    category = PropertyCategory(
        name=name,
        ordinal=ordinal,
        description=description,
        position=position,
        values=[PropertyValue(name=value, rank=rank) for rank, value in enumerate(values)],
    )
    session.add(category)
    session.flush()
    touch_schema(session)
    if existing_objects and default_value is not None:
        value = next(v for v in category.values if v.name == default_value)
        session.execute(
            insert(HasValue).from_select(
                ["object_id", "category_id", "property_value_id"],
                select(Object.id, literal(category.id), literal(value.id)),
            )
        )
    return category


def update_category(
    session: Session,
    category: PropertyCategory,
    *,
    name: str | None = None,
    ordinal: bool | None = None,
    description: str | None = None,
    position: int | None = None,
    values: Sequence[str] | None = None,
) -> PropertyCategory:
    """Change a category; ``values`` is the new ordered list (kept values keep their ids).

    A value that an object holds cannot be removed.
    """
    if name is not None and name != category.name:
        ensure_unique(session, PropertyCategory, name, exclude_id=category.id)
        category.name = name
    if ordinal is not None:
        category.ordinal = ordinal
    if description is not None:
        category.description = description
    if position is not None:
        category.position = position
    if values is not None:
        _check_values(values)
        current = {v.name: v for v in category.values}
        removed = [v for name_, v in current.items() if name_ not in values]
        if removed:
            in_use = session.scalars(
                select(PropertyValue.name)
                .join(HasValue, HasValue.property_value_id == PropertyValue.id)
                .where(PropertyValue.id.in_([v.id for v in removed]))
                .distinct()
            ).all()
            if in_use:
                raise NodeInUse(
                    f"Objects still hold {', '.join(sorted(in_use))}; change them first.",
                    field="values",
                    in_use=sorted(in_use),
                )
        category.values = [
            current.get(value) or PropertyValue(name=value) for value in values
        ]
        for rank, value in enumerate(category.values):
            value.rank = rank
    session.flush()
    touch_schema(session)
    return category


def delete_category(session: Session, category: PropertyCategory) -> None:
    """Remove a category and its values, unless an object holds one of them."""
    ensure_unreferenced(
        session,
        category,
        {"object values": select(func.count()).select_from(HasValue).where(
            HasValue.category_id == category.id)},
    )
    session.delete(category)
    session.flush()
    touch_schema(session)
