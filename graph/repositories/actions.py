"""Actions: observed instances of affordances, from demonstrations or experiments."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import or_, select
from sqlalchemy.orm import Session

from graph.errors import DuplicateNode, InvalidReference
from graph.models import ACTION_SOURCES, Action, Actor, Affordance, Environment, Object
from graph.repositories.common import Page, page
from graph.repositories.objects import properties_of

__all__ = ["list_actions", "actions_matching", "create_action", "update_action", "check_action", "observed_values",
           "EVIDENCE_FIELDS"]

#: The fields of an action that are evidence for the learner: changing one changes what
#: replaying the evidence gives.
EVIDENCE_FIELDS = ("affordance", "tool", "affected", "source", "success")


def observed_values(tool: Object, affected: Object | None) -> dict[str, Any]:
    """The snapshot of the objects' property values an action is observed with."""
    return {"tool": properties_of(tool),
            "affected": None if affected is None else properties_of(affected)}


def check_action(
    *,
    affordance: Affordance,
    tool: Object,
    affected: Object | None,
    environment: Environment,
    source: str,
    started_at: datetime | None,
    ended_at: datetime | None,
) -> None:
    """Raise :class:`InvalidReference` unless the parts of an action fit together.

    The affected object is required exactly when the affordance has that role, must
    differ from the tool, and both objects must be in the action's environment.
    """
    if source not in ACTION_SOURCES:
        raise InvalidReference(
            f"source must be one of {', '.join(ACTION_SOURCES)}.",
            field="source",
            allowed=list(ACTION_SOURCES),
        )
    two_roles = "affected" in affordance.roles
    if two_roles and affected is None:
        raise InvalidReference(
            f"{affordance.name!r} has roles {affordance.roles}: affected_id is required.",
            field="affected_id",
        )
    if not two_roles and affected is not None:
        raise InvalidReference(
            f"{affordance.name!r} has only the tool role: affected_id must be null.",
            field="affected_id",
        )
    if affected is not None and affected.id == tool.id:
        raise InvalidReference("The tool and the affected object must differ.", field="affected_id")
    for field, obj in (("tool_id", tool), ("affected_id", affected)):
        if obj is not None and obj.environment_id != environment.id:
            raise InvalidReference(
                f"Object {obj.id} ({obj.name!r}) is in environment {obj.environment.name!r}, "
                f"not {environment.name!r}.",
                field=field,
            )
    if started_at is not None and ended_at is not None and ended_at < started_at:
        raise InvalidReference("ended_at is before started_at.", field="ended_at")


def _ensure_external_id_free(session: Session, external_id: str | None, exclude: int | None) -> None:
    if external_id is None:
        return
    stmt = select(Action.id).where(Action.external_id == external_id)
    if exclude is not None:
        stmt = stmt.where(Action.id != exclude)
    existing = session.scalars(stmt).first()
    if existing is not None:
        raise DuplicateNode(
            f"Action {existing} already has external_id {external_id!r}.",
            field="external_id",
            existing_id=existing,
        )


def list_actions(
    session: Session,
    *,
    affordance_id: int | None = None,
    actor_id: int | None = None,
    environment_id: int | None = None,
    object_id: int | None = None,
    source: str | None = None,
    success: bool | None = None,
    external_id: str | None = None,
    limit: int,
    offset: int,
) -> Page:
    """Actions, oldest first, filtered by any of the given fields.

    ``object_id`` matches an object in either role.
    """
    stmt = select(Action).order_by(Action.id)
    for column, value in (
        (Action.affordance_id, affordance_id),
        (Action.actor_id, actor_id),
        (Action.environment_id, environment_id),
        (Action.source, source),
        (Action.success, success),
        (Action.external_id, external_id),
    ):
        if value is not None:
            stmt = stmt.where(column == value)
    if object_id is not None:
        stmt = stmt.where(or_(Action.tool_id == object_id, Action.affected_id == object_id))
    return page(session, stmt, limit=limit, offset=offset)


def actions_matching(session: Session, *, environment_id: int | None = None,
                     affordance_ids: list[int] | None = None,
                     actor_ids: list[int] | None = None, limit: int) -> list[Action]:
    """Actions (oldest first) in the environment, of those affordances and actors, at most
    ``limit`` of them."""
    stmt = select(Action).order_by(Action.id).limit(limit)
    if environment_id is not None:
        stmt = stmt.where(Action.environment_id == environment_id)
    if affordance_ids is not None:
        stmt = stmt.where(Action.affordance_id.in_(affordance_ids))
    if actor_ids is not None:
        stmt = stmt.where(Action.actor_id.in_(actor_ids))
    return list(session.scalars(stmt))


def create_action(
    session: Session,
    *,
    affordance: Affordance,
    actor: Actor,
    tool: Object,
    affected: Object | None = None,
    environment: Environment | None = None,
    source: str,
    success: bool,
    started_at: datetime | None = None,
    ended_at: datetime | None = None,
    effects: dict[str, Any] | None = None,
    external_id: str | None = None,
) -> Action:
    """Record an action; ``environment`` defaults to the tool's."""
    environment = environment or tool.environment
    check_action(
        affordance=affordance, tool=tool, affected=affected, environment=environment,
        source=source, started_at=started_at, ended_at=ended_at,
    )
    _ensure_external_id_free(session, external_id, None)
    action = Action(
        affordance=affordance, actor=actor, tool=tool, affected=affected,
        environment=environment, source=source, success=success,
        started_at=started_at, ended_at=ended_at, effects=effects or {},
        external_id=external_id, observed=observed_values(tool, affected),
    )
    session.add(action)
    session.flush()
    return action


def update_action(session: Session, action: Action, **changes: Any) -> Action:
    """Apply ``changes`` (any field :func:`create_action` takes) and re-check the whole action."""
    merged = {
        name: changes.get(name, getattr(action, name))
        for name in ("affordance", "tool", "affected", "environment", "source",
                     "started_at", "ended_at")
    }
    check_action(**merged)
    if "external_id" in changes:
        _ensure_external_id_free(session, changes["external_id"], action.id)
    for name, value in changes.items():
        setattr(action, name, value)
    if "tool" in changes or "affected" in changes:
        # A correction of which objects were used: they were observed as they are now.
        action.observed = observed_values(action.tool, action.affected)
    session.flush()
    return action
