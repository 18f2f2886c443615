"""Services for affordances and actors."""

from __future__ import annotations

from sqlalchemy.orm import Session

from app.schemas.agents import (
    ActorCreate,
    ActorRead,
    ActorUpdate,
    AffordanceCreate,
    AffordanceRead,
    AffordanceUpdate,
)
from app.schemas.common import Page
from app.services.evidence import evidence_changed
from graph.models import Actor, Affordance
from graph.repositories import agents as repo

__all__ = [
    "list_affordances",
    "create_affordance",
    "update_affordance",
    "delete_affordance",
    "list_actors",
    "create_actor",
    "update_actor",
    "delete_actor",
]


def list_affordances(
    *, session: Session, name: str | None, limit: int, offset: int
) -> Page[AffordanceRead]:
    rows, total = repo.list_affordances(session, name=name, limit=limit, offset=offset)
    return Page(items=[AffordanceRead.model_validate(r) for r in rows], total=total,
                limit=limit, offset=offset)


def create_affordance(*, session: Session, data: AffordanceCreate) -> AffordanceRead:
    affordance = repo.create_affordance(session, **data.model_dump())
    session.commit()
    return AffordanceRead.model_validate(affordance)


def update_affordance(
    *, session: Session, affordance: Affordance, data: AffordanceUpdate
) -> AffordanceRead:
    changes = data.changes()
    before = affordance.presupposes_id
    repo.update_affordance(session, affordance, **changes)
    if affordance.presupposes_id != before:
        # Which outcomes are evidence about its models changed
        # (and which attempts the presupposed ones count): replay them.
        evidence_changed(session=session, affordance_ids=[affordance.id, before])
    session.commit()
    return AffordanceRead.model_validate(affordance)


def delete_affordance(*, session: Session, affordance: Affordance) -> None:
    repo.delete_affordance(session, affordance)
    session.commit()


def list_actors(
    *, session: Session, name: str | None, kind: str | None, limit: int, offset: int
) -> Page[ActorRead]:
    rows, total = repo.list_actors(session, name=name, kind=kind, limit=limit, offset=offset)
    return Page(items=[ActorRead.model_validate(r) for r in rows], total=total,
                limit=limit, offset=offset)


def create_actor(*, session: Session, data: ActorCreate) -> ActorRead:
    actor = repo.create_actor(session, **data.model_dump())
    session.commit()
    return ActorRead.model_validate(actor)


def update_actor(*, session: Session, actor: Actor, data: ActorUpdate) -> ActorRead:
    repo.update_actor(session, actor, **data.changes())
    session.commit()
    return ActorRead.model_validate(actor)


def delete_actor(*, session: Session, actor: Actor) -> None:
    repo.delete_actor(session, actor)
    session.commit()
