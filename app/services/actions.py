"""Services for actions."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from app.exceptions import EvidenceConflict
from app.schemas.actions import ActionCreate, ActionRead, ActionUpdate
from app.schemas.common import Page
from app.services.evidence import evidence_changed
from graph.models import Action, Actor, Affordance, Environment, Object
from graph.repositories import actions as repo
from graph.repositories.common import ensure_unreferenced, get_node
from graph.repositories.experiments import experiment_of_action, experiments_of_action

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
    """Record an action; hypotheses already generated for its affordance follow it."""
    action = repo.create_action(session, **_resolve(session, data.model_dump()))
    evidence_changed(session=session, affordance_ids=[action.affordance_id])
    session.commit()
    return action_read(action)


def update_action(*, session: Session, action: Action, data: ActionUpdate) -> ActionRead:
    """Correct an action. A correction of evidence (its affordance, objects, source or
    success) rebuilds the posterior of every affordance it touches in the same
    transaction, so the stored posterior stays a replay of the evidence."""
    changes = _resolve(session, data.changes())
    before = {name: getattr(action, name) for name in repo.EVIDENCE_FIELDS}
    experiment = experiment_of_action(session, action.id)
    if experiment is not None:
        for name in ("affordance", "tool", "affected", "source"):
            if name in changes and changes[name] != before[name]:
                field = name if name == "source" else f"{name}_id"
                raise EvidenceConflict(
                    f"Action {action.id} is the outcome of experiment {experiment}, which "
                    f"tested these objects for this affordance: its {field} cannot change. "
                    "Correct its success, or record another action.", field=field,
                    experiment_id=experiment)
    repo.update_action(session, action, **changes)
    if any(getattr(action, name) != before[name] for name in repo.EVIDENCE_FIELDS):
        evidence_changed(session=session,
                         affordance_ids=[before["affordance"].id, action.affordance_id])
    session.commit()
    return action_read(action)


def delete_action(*, session: Session, action: Action) -> None:
    """Delete an action that no experiment resulted in; the posterior follows."""
    ensure_unreferenced(session, action, {
        "experiments": experiments_of_action(action.id)})
    affordance_id = action.affordance_id
    session.delete(action)
    session.flush()
    evidence_changed(session=session, affordance_ids=[affordance_id])
    session.commit()
