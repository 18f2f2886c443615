"""The recorded evidence of an affordance, as the learning core's inputs.

Demonstrations are the successful demonstration actions; every other action (an
experiment, a failed demonstration) is an outcome, except, for an affordance that
presupposes another, an attempt that failed before the tool was let go; and the attempts
of the affordances that presuppose one are outcomes of it too (was the tool carried?). Each action is read with the property
values its objects had when it was observed (``Action.observed``), never their current
ones: editing an object changes future predictions only. A category added to the schema
after an action was observed takes the value the object holds now (the value every
existing object was given when the category was added).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from graph.errors import InvalidReference
from graph.models import Action, Affordance, Object
from graph.repositories.objects import properties_of
from learning.errors import LearningError
from learning.pools import Demonstration, Outcome
from learning.presupposition import carried, informs
from learning.universe import Universe

__all__ = ["evidence_of", "outcome_count", "dependents_of", "observed_codes", "lock_affordance"]


def _values(observed: Mapping[str, str] | None, obj: Object) -> dict[str, str]:
    return {**properties_of(obj), **(observed or {})}


def observed_codes(universe: Universe, action: Action) -> tuple[np.ndarray, np.ndarray | None]:
    """Value codes of an action's tool (and affected object) as they were observed."""
    observed = action.observed or {}
    roles = [("tool", action.tool)] + ([("affected", action.affected)]
                                       if action.affected is not None else [])
    codes = []
    for role, obj in roles:
        try:
            codes.append(universe.encode(_values(observed.get(role), obj),
                                         field=f"actions.{action.id}.observed.{role}"))
        except LearningError as error:
            raise InvalidReference(
                f"Action {action.id} was observed with values the property schema no longer "
                f"has ({error.detail}); restore the value or correct the action.",
                field=error.field) from error
    return codes[0], codes[1] if len(codes) > 1 else None


def dependents_of(session: Session, affordance: Affordance) -> list[int]:
    """Ids of the affordances that presuppose ``affordance`` (place, stack and insert
    presuppose carry): their attempts' first stage is evidence about it."""
    return list(session.scalars(select(Affordance.id)
                                .where(Affordance.presupposes_id == affordance.id)
                                .order_by(Affordance.id)))


def _stages(session: Session, affordance: Affordance):
    """(action, outcome of ``affordance`` it is) for every action whose evidence is about
    ``affordance``, in the order recorded: its own (success as recorded; for one that
    presupposes another, not the failures before the tool was let go) and the first stage
    of the attempts of the affordances presupposing it (whether the tool was carried)."""
    dependents = dependents_of(session, affordance)
    ids = [affordance.id, *dependents]
    actions: Sequence[Action] = session.scalars(
        select(Action).where(Action.affordance_id.in_(ids)).order_by(Action.id)).all()
    presupposes = affordance.presupposes_name
    for action in actions:
        demo = action.source == "demonstration" and action.success
        if action.affordance_id == affordance.id:
            if demo or informs(presupposes, action.success, action.effects):
                yield action, "demonstration" if demo else bool(action.success)
        elif not demo:
            stage = carried(action.success, action.effects)
            if stage is not None:
                yield action, stage


def evidence_of(session: Session, affordance: Affordance,
                universe: Universe) -> tuple[list[Demonstration], list[Outcome]]:
    """Demonstrations and outcomes of ``affordance``, in the order they were recorded.

    For an affordance that presupposes another (place presupposes carry), an attempt that
    failed before the tool was let go is left out: it is not evidence about the models.
    For a presupposed one (carry), the attempts of those presupposing it count as its
    outcomes, on their tool: carried or not (``learning.presupposition``)."""
    demos, outcomes = [], []
    for action, outcome in _stages(session, affordance):
        tool, affected = observed_codes(universe, action)
        if outcome == "demonstration":
            demos.append(Demonstration(affordance.name, tool, affected))
        else:
            outcomes.append(Outcome(affordance.name, tool,
                                    affected if action.affordance_id == affordance.id else None,
                                    outcome))
    return demos, outcomes


def outcome_count(session: Session, affordance: Affordance) -> int:
    """How many outcomes :func:`evidence_of` gives ``affordance``."""
    return sum(1 for _, outcome in _stages(session, affordance) if outcome != "demonstration")


def lock_affordance(session: Session, affordance_id: int) -> None:
    """Serialise the writers that rebuild an affordance's belief (PostgreSQL: ``FOR NO
    KEY UPDATE``, which does not block actions that merely refer to the affordance;
    SQLite write sessions already hold the database's write lock)."""
    session.execute(select(Affordance.id).where(Affordance.id == affordance_id)
                    .with_for_update(key_share=True))
