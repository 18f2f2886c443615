"""Helpers shared by the repositories: load-or-raise, uniqueness checks, paging, references."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeVar

from sqlalchemy import Select, func, select
from sqlalchemy.orm import Session

from graph.errors import DuplicateNode, NodeInUse, NodeNotFound
from graph.models import Base
from graph.names import name_key

__all__ = ["get_node", "get_node_by_name", "ensure_unique", "page", "ensure_unreferenced", "Page"]

T = TypeVar("T", bound=Base)

#: A page of rows and the total number of rows that match the query.
Page = tuple[Sequence[Any], int]


def _label(model: type[Base]) -> str:
    return model.__name__


def get_node(session: Session, model: type[T], node_id: int, *, field: str = "id") -> T:
    """Load ``model`` by primary key or raise :class:`NodeNotFound` naming ``field``."""
    node = session.get(model, node_id)
    if node is None:
        raise NodeNotFound(f"No {_label(model)} with id {node_id}.", field=field, id=node_id)
    return node


def get_node_by_name(session: Session, model: type[T], name: str, *, field: str = "name") -> T:
    """Load ``model`` by its unique name, in any case and normalisation (``TOY`` finds
    ``toy``), or raise :class:`NodeNotFound`."""
    node = session.scalars(
        select(model).where(model.name_key == name_key(name))  # type: ignore[attr-defined]
    ).one_or_none()
    if node is None:
        raise NodeNotFound(f"No {_label(model)} named {name!r}.", field=field, name=name)
    return node


def ensure_unique(
    session: Session,
    model: type[T],
    name: str,
    *,
    exclude_id: int | None = None,
    field: str = "name",
    scope: dict[str, Any] | None = None,
) -> None:
    """Raise :class:`DuplicateNode` when another ``model`` row (in ``scope``) has this name
    or one that differs from it only in case or Unicode normalisation."""
    stmt = select(model.id, model.name).where(  # type: ignore[attr-defined]
        model.name_key == name_key(name))  # type: ignore[attr-defined]
    for column, value in (scope or {}).items():
        stmt = stmt.where(getattr(model, column) == value)
    if exclude_id is not None:
        stmt = stmt.where(model.id != exclude_id)  # type: ignore[attr-defined]
    existing = session.execute(stmt.limit(1)).first()
    if existing is not None:
        where = "".join(f" with {column}={value}" for column, value in (scope or {}).items())
        same = "" if existing.name == name else (
            f" as {existing.name!r}; names are unique regardless of case and normalisation")
        raise DuplicateNode(
            f"A {_label(model)} named {name!r}{where} already exists (id {existing.id}){same}.",
            field=field,
            existing_id=existing.id,
        )


def page(session: Session, stmt: Select[Any], *, limit: int, offset: int) -> Page:
    """Run ``stmt`` for one page and count every row it matches."""
    total = session.scalar(select(func.count()).select_from(stmt.order_by(None).subquery()))
    rows = session.scalars(stmt.limit(limit).offset(offset)).unique().all()
    return rows, int(total or 0)


def ensure_unreferenced(session: Session, node: Base, references: dict[str, Select[Any]]) -> None:
    """Raise :class:`NodeInUse` when any of the counting queries in ``references`` is non-zero.

    ``references`` maps a label for people (``"objects"``) to a ``select(func.count())``.
    """
    used = {label: int(session.scalar(query) or 0) for label, query in references.items()}
    used = {label: count for label, count in used.items() if count}
    if used:
        what = ", ".join(f"{count} {label}" for label, count in used.items())
        raise NodeInUse(
            f"{_label(type(node))} {node.id} is still referenced by {what}; remove those first.",  # type: ignore[attr-defined]
            field="id",
            references=used,
        )
