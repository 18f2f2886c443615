"""Affordances (what can be done) and actors (who does it)."""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from graph.errors import InvalidReference, NodeInUse, NodeNotFound
from graph.models import ACTOR_KINDS, ROLES, Action, Actor, Affordance, ApiKey, Experiment, Run
from graph.names import name_key
from graph.repositories.common import Page, ensure_unique, ensure_unreferenced, page

__all__ = [
    "UNSET",
    "check_roles",
    "list_affordances",
    "all_affordances",
    "create_affordance",
    "update_affordance",
    "delete_affordance",
    "list_actors",
    "create_actor",
    "update_actor",
    "delete_actor",
]

#: ``update_affordance``'s "not given" for ``presupposes`` (whose None means "nothing").
UNSET = object()


def check_roles(roles: Sequence[str]) -> list[str]:
    """Roles are ``["tool"]`` or ``["tool", "affected"]`` (paper 001: one or two objects)."""
    allowed = [list(ROLES[:1]), list(ROLES)]
    if list(roles) not in allowed:
        raise InvalidReference(
            f"roles must be one of {allowed}, not {list(roles)}.", field="roles", allowed=allowed
        )
    return list(roles)


def _actions_of(column, node_id: int):
    return select(func.count()).select_from(Action).where(column == node_id)


def all_affordances(session: Session) -> Sequence[Affordance]:
    """Every affordance, by name."""
    return session.scalars(select(Affordance).order_by(Affordance.name)).all()


def list_affordances(session: Session, *, name: str | None = None, limit: int, offset: int) -> Page:
    stmt = select(Affordance).order_by(Affordance.id)
    if name is not None:
        stmt = stmt.where(Affordance.name_key == name_key(name))
    return page(session, stmt, limit=limit, offset=offset)


def _presupposed(session: Session, affordance: Affordance, name: str | None) -> Affordance | None:
    """The affordance named ``name`` as what ``affordance`` presupposes, checked: a
    single-role affordance other than itself that presupposes nothing itself."""
    if name is None:
        return None
    first = session.scalars(select(Affordance).where(Affordance.name_key == name_key(name))).first()
    if first is None:
        raise NodeNotFound(f"No affordance named {name!r} to presuppose.", field="presupposes")
    if first is affordance or (affordance.id is not None and first.id == affordance.id):
        raise InvalidReference("An affordance cannot presuppose itself.", field="presupposes")
    if list(first.roles) != ["tool"]:
        raise InvalidReference(f"{first.name!r} has roles {first.roles}; only a single-role "
                               "affordance (the tool's) can be presupposed.", field="presupposes")
    if first.presupposes_id is not None:
        raise InvalidReference(f"{first.name!r} presupposes {first.presupposes_name!r} itself; "
                               "presuppositions are one level deep.", field="presupposes")
    return first


def create_affordance(
    session: Session, *, name: str, roles: Sequence[str], description: str = "",
    presupposes: str | None = None,
) -> Affordance:
    ensure_unique(session, Affordance, name)
    affordance = Affordance(name=name, roles=check_roles(roles), description=description)
    affordance.presupposes = _presupposed(session, affordance, presupposes)
    session.add(affordance)
    session.flush()
    return affordance


def update_affordance(
    session: Session,
    affordance: Affordance,
    *,
    name: str | None = None,
    roles: Sequence[str] | None = None,
    description: str | None = None,
    presupposes: str | None | object = UNSET,
) -> Affordance:
    """Rename or describe an affordance; its roles change only while no action uses it.
    ``presupposes``: an affordance's name, or None to presuppose nothing (left alone when
    not given); the caller rebuilds the belief, whose evidence this reinterprets."""
    if name is not None and name != affordance.name:
        ensure_unique(session, Affordance, name, exclude_id=affordance.id)
        affordance.name = name
    if roles is not None and list(roles) != affordance.roles:
        used = session.scalar(_actions_of(Action.affordance_id, affordance.id)) or 0
        if used:
            raise NodeInUse(
                f"{used} actions are instances of {affordance.name!r}; its roles are fixed.",
                field="roles",
            )
        if list(roles) != ["tool"] and session.scalar(
                select(func.count()).select_from(Affordance)
                .where(Affordance.presupposes_id == affordance.id)):
            raise NodeInUse(f"Other affordances presuppose {affordance.name!r}, which needs "
                            "the single tool role.", field="roles")
        affordance.roles = check_roles(roles)
    if description is not None:
        affordance.description = description
    if presupposes is not UNSET:
        if presupposes is not None and session.scalar(
                select(func.count()).select_from(Affordance)
                .where(Affordance.presupposes_id == affordance.id)):
            raise InvalidReference(f"Other affordances presuppose {affordance.name!r}; "
                                   "presuppositions are one level deep.", field="presupposes")
        affordance.presupposes = _presupposed(session, affordance, presupposes)  # type: ignore[arg-type]
    session.flush()
    return affordance


def delete_affordance(session: Session, affordance: Affordance) -> None:
    ensure_unreferenced(session, affordance, {
        "affordances that presuppose it": select(func.count()).select_from(Affordance)
        .where(Affordance.presupposes_id == affordance.id),
        "actions": _actions_of(Action.affordance_id, affordance.id),
        "experiments": select(func.count()).select_from(Experiment)
        .where(Experiment.affordance_id == affordance.id)})
    session.delete(affordance)
    session.flush()


def list_actors(
    session: Session, *, name: str | None = None, kind: str | None = None, limit: int, offset: int
) -> Page:
    stmt = select(Actor).order_by(Actor.id)
    if name is not None:
        stmt = stmt.where(Actor.name_key == name_key(name))
    if kind is not None:
        stmt = stmt.where(Actor.kind == kind)
    return page(session, stmt, limit=limit, offset=offset)


def _check_kind(kind: str) -> str:
    if kind not in ACTOR_KINDS:
        raise InvalidReference(
            f"kind must be one of {', '.join(ACTOR_KINDS)}.", field="kind", allowed=list(ACTOR_KINDS)
        )
    return kind


def create_actor(session: Session, *, name: str, kind: str, embodiment: str = "") -> Actor:
    ensure_unique(session, Actor, name)
    actor = Actor(name=name, kind=_check_kind(kind), embodiment=embodiment)
    session.add(actor)
    session.flush()
    return actor


def update_actor(
    session: Session,
    actor: Actor,
    *,
    name: str | None = None,
    kind: str | None = None,
    embodiment: str | None = None,
) -> Actor:
    if name is not None and name != actor.name:
        ensure_unique(session, Actor, name, exclude_id=actor.id)
        actor.name = name
    if kind is not None:
        actor.kind = _check_kind(kind)
    if embodiment is not None:
        actor.embodiment = embodiment
    session.flush()
    return actor


def delete_actor(session: Session, actor: Actor) -> None:
    ensure_unreferenced(session, actor, {
        "actions": _actions_of(Action.actor_id, actor.id),
        "experiments": select(func.count()).select_from(Experiment)
        .where(Experiment.claimed_by_id == actor.id),
        "runs": select(func.count()).select_from(Run).where(Run.actor_id == actor.id),
        "API keys": select(func.count()).select_from(ApiKey).where(ApiKey.actor_id == actor.id)})
    session.delete(actor)
    session.flush()
