"""Substitution in planning (paper 000): when actors, actions or objects are unavailable,
a plan's steps go to an equivalent configuration for the same effect.

- An unavailable object is left out (its carry prediction forced to 0, saying why).
- An unavailable action (carry, place, stack, insert) is not used: its predictions are
  forced to 0, so the planner reaches the tray another way or leaves the object out. A
  step that brings an object onto the tray by another action than an unavailable one its
  prediction allowed says so (``action_substitute``: action equivalence, Table 1 row 14,
  Table 2 row 6: the same actor and object, another action, the same effect).
- When the plan's actor is unavailable (by name, or by embodiment: a broken right arm
  takes the PR2 and the person teleoperating it through that arm), each step's effect
  (the success of its affordance with its tool) goes to the available actor with the
  highest P(success | actor, action, object) above θ, from a Bayesian network over every
  stored action of that affordance (:mod:`learning.equivalence`; object features the
  records never saw are left out of the evidence). A step no available actor reaches is
  not planned: its prediction is forced to 0. Each substituted step says which actor
  takes it, with what probability, and which equivalence it uses (Table 1 from the
  actor's perspective, an action of another embodiment counted as another action in joint
  space, and Table 2 from the object's).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.schemas.equivalences import UnavailableIn
from app.services.equivalences import MAX_RECORDS, record_of
from graph.errors import InvalidReference
from graph.models import Actor, Affordance, Object
from graph.names import name_key
from graph.repositories.actions import actions_matching
from graph.repositories.common import get_node_by_name
from graph.repositories.objects import properties_of
from learning.equivalence import Effect, Record, learn_network
from learning.equivalence_tables import Comparison, Configuration, Element, compare
from planner.task import Prediction

__all__ = ["Substitute", "Substitutions", "Unavailable", "resolve", "restrict", "annotate",
           "STEP_EFFECT", "ONTO_TRAY"]

#: The affordance whose success a step of the tray plan is.
STEP_EFFECT = {"pick": "carry", "carry": "carry", "place": "place", "stack": "stack",
               "insert": "insert"}
_AFFORDANCES = ("carry", "place", "stack", "insert")


@dataclass(frozen=True)
class Substitute:
    affordance: str
    object: str
    actor: str
    probability: float
    trials: int
    actor_view: Comparison
    object_view: Comparison

    def as_dict(self, instead_of: str) -> dict:
        return {"instead_of": instead_of, "actor": self.actor,
                "probability": round(self.probability, 4), "trials": self.trials,
                "equivalence": self.actor_view.conclusion, "table_1_row": self.actor_view.row,
                "object_perspective": self.object_view.conclusion,
                "table_2_row": self.object_view.row, "reason": self.actor_view.reason}


@dataclass(frozen=True)
class Unavailable:
    actors: frozenset[str]
    actions: frozenset[str]
    objects: frozenset[str]

    @property
    def empty(self) -> bool:
        return not (self.actors or self.actions or self.objects)


def resolve(session: Session, data: UnavailableIn, objects: list[Object]) -> Unavailable:
    """The request's names as actors, affordances and objects of the plan; 4xx naming the
    field for one that does not exist."""
    actors = {get_node_by_name(session, Actor, n, field=f"unavailable.actor.{i}").name
              for i, n in enumerate(data.actor)}
    for i, embodiment in enumerate(data.embodiment):
        found = session.scalars(select(Actor).where(Actor.embodiment == embodiment)).all()
        if not found:
            raise InvalidReference(f"No actor has the embodiment {embodiment!r}.",
                                   field=f"unavailable.embodiment.{i}")
        actors |= {a.name for a in found}
    actions = set()
    for i, n in enumerate(data.action):
        affordance = get_node_by_name(session, Affordance, n, field=f"unavailable.action.{i}")
        if affordance.name not in _AFFORDANCES:
            raise InvalidReference(f"The tray plan's actions are {', '.join(_AFFORDANCES)}.",
                                   field=f"unavailable.action.{i}")
        actions.add(affordance.name)
    by_key = {name_key(o.name): o.name for o in objects}
    names = set()
    for i, n in enumerate(data.object):
        if name_key(n) not in by_key:
            raise InvalidReference(f"No object named {n!r} in the plan's environment.",
                                   field=f"unavailable.object.{i}")
        names.add(by_key[name_key(n)])
    return Unavailable(frozenset(actors), frozenset(actions), frozenset(names))


def _records(session: Session, affordance: Affordance) -> list[Record]:
    actions = actions_matching(session, affordance_ids=[affordance.id], limit=MAX_RECORDS)
    # features and success only: the measured effects differ from attempt to attempt
    return [replace(r, effects={"success": r.effects["success"]})
            for r in map(record_of, actions)]


def _substitutes(session: Session, actor: Actor, gone: frozenset[str],
                 objects: list[Object], theta: float) -> dict[tuple[str, str], Substitute]:
    """(affordance, object) -> the best available actor above θ, where there is one."""
    out: dict[tuple[str, str], Substitute] = {}
    embodiment = {a.name: a.embodiment for a in session.scalars(select(Actor))}
    for name in _AFFORDANCES:
        affordance = get_node_by_name(session, Affordance, name)
        records = _records(session, affordance)
        candidates = sorted({r.actor for r in records} - gone)
        if not candidates or len(records) < 2:
            continue
        network = learn_network(records, restarts=5, seed=0)
        probability = network.inference(Effect("success", equals=True), unseen="ignore")
        for obj in objects:
            features = properties_of(obj)
            best = None
            for who in candidates:
                p = probability({"actor": who, "action": name, **features})
                if p.above(theta) and (best is None or p.value > best[1].value):
                    best = (who, p)
            if best is None:
                continue
            original = Configuration(Element(actor.name, actor.embodiment), name, obj.name,
                                     features)
            chosen = Configuration(Element(best[0], embodiment.get(best[0], "")), name,
                                   obj.name, features)
            out[(name, obj.name)] = Substitute(
                name, obj.name, best[0], best[1].value, best[1].trials,
                compare(original, chosen, equivalent=True, resolve=True),
                compare(original, chosen, equivalent=True, perspective="object"))
    return out


@dataclass
class Substitutions:
    """What a plan's steps use instead: actors by (affordance, tool), and by tool the
    unavailable actions the tool's prediction reached the trust level for."""

    actors: dict[tuple[str, str], Substitute]
    lost_actions: dict[str, set[str]]


def restrict(session: Session, predictions: dict, *, actor: Actor, unavailable: Unavailable,
             objects: list[Object], theta: float, trust: float) -> Substitutions:
    """Force to 0 what the unavailable parts rule out, in place; the substitutes found."""
    subs: dict[tuple[str, str], Substitute] = {}
    if actor.name in unavailable.actors:
        subs = _substitutes(session, actor, unavailable.actors, objects, theta)
    lost: dict[str, set[str]] = {}
    for key, p in list(predictions.items()):
        affordance, tool, affected = key
        why = None
        if tool in unavailable.objects or affected in unavailable.objects:
            why = f"forced to 0: {tool if tool in unavailable.objects else affected} is " \
                  "unavailable"
        elif affordance in unavailable.actions:
            why = f"forced to 0: the action {affordance} is unavailable"
            if p.certainty >= trust:
                lost.setdefault(tool, set()).add(affordance)
        elif actor.name in unavailable.actors and (affordance, tool) not in subs:
            why = (f"forced to 0: {actor.name} is unavailable and no available actor "
                   f"reaches {affordance} with {tool} above θ = {theta:g}")
        if why is not None:
            predictions[key] = Prediction(affordance, tool, affected, 0.0, why, forced=True)
    return Substitutions(subs, lost)


#: The steps that bring their tool onto the tray: the effect another of them can reach.
ONTO_TRAY = ("place", "stack", "insert")


def annotate(steps: list[dict], subs: Substitutions | None, actor: str) -> None:
    """Say who does each step; for one that another actor takes, or that reaches the tray
    by another action than an unavailable one, which equivalence it uses."""
    for step in steps:
        sub = subs.actors.get((STEP_EFFECT[step["action"]], step["tool"])) if subs else None
        step["actor"] = sub.actor if sub else actor
        if sub is not None:
            step["substitute"] = sub.as_dict(actor)
        lost = sorted(subs.lost_actions.get(step["tool"], ())) if subs else []
        if step["action"] in ONTO_TRAY and lost and step["action"] not in lost:
            who = Element(step["actor"])
            instead = Configuration(who, lost[0], step["tool"])
            used = Configuration(who, step["action"], step["tool"])
            actor_view = compare(instead, used, equivalent=True)
            object_view = compare(instead, used, equivalent=True, perspective="object")
            step["action_substitute"] = {
                "instead_of": lost, "equivalence": actor_view.conclusion,
                "table_1_row": actor_view.row, "object_perspective": object_view.conclusion,
                "table_2_row": object_view.row,
                "reason": f"{step['tool']} reaches the tray by {step['action']}: "
                          f"{', '.join(lost)} is unavailable"}
