"""Services for actions."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from app.schemas.actions import ActionCreate, ActionRead, ActionUpdate
from app.schemas.common import Page
from graph.models import Action, Actor, Affordance, Environment, Object
from graph.repositories import actions as repo
from graph.repositories.common import get_node

__all__ = ["action_read", "list_actions", "create_action", "update_action", "delete_action"]

#: Id fields of an action and the node each one refers to.
_REFERENCES: dict[str, tuple[str, type]] = {
    "affordance_id": ("affordance", Affordance),
    "actor_id": ("actor", Actor),
    "tool_id": ("tool", Object),
    "affected_id": ("affected", Object),
    "environment_id": ("environment", Environment),
}


def action_read(action: Action) -> ActionRead:
    return ActionRead(
        id=action.id, external_id=action.external_id,
        affordance_id=action.affordance_id, affordance=action.affordance.name,
        actor_id=action.actor_id, actor=action.actor.name,
        tool_id=action.tool_id, tool=action.tool.name,
        affected_id=action.affected_id,
        affected=action.affected.name if action.affected else None,
        environment_id=action.environment_id, environment=action.environment.name,
        source=action.source, success=action.success, started_at=action.started_at,
        ended_at=action.ended_at, recorded_at=action.recorded_at, effects=action.effects,
    )


def _resolve(session: Session, fields: dict[str, Any]) -> dict[str, Any]:
    """Replace id fields by the nodes they name (404 naming the field when unknown)."""
    resolved = {}
    for name, value in fields.items():
        if name in _REFERENCES:
            attribute, model = _REFERENCES[name]
            resolved[attribute] = None if value is None else get_node(session, model, value,
                                                                      field=name)
        else:
            resolved[name] = value
    return resolved


def list_actions(*, session: Session, limit: int, offset: int, **filters: Any) -> Page[ActionRead]:
    rows, total = repo.list_actions(session, limit=limit, offset=offset, **filters)
    return Page(items=[action_read(r) for r in rows], total=total, limit=limit, offset=offset)


def create_action(*, session: Session, data: ActionCreate) -> ActionRead:
    action = repo.create_action(session, **_resolve(session, data.model_dump()))
    session.commit()
    return action_read(action)


def update_action(*, session: Session, action: Action, data: ActionUpdate) -> ActionRead:
    repo.update_action(session, action, **_resolve(session, data.changes()))
    session.commit()
    return action_read(action)


def delete_action(*, session: Session, action: Action) -> None:
    session.delete(action)
    session.commit()
