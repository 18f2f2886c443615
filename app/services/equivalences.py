"""Affordance equivalences (paper 000): a Bayesian network learned from the stored
actions, and the configurations that reach an effect.

Each stored action is one interaction record: its actor (and the actor's embodiment), its
affordance as the action, its tool as the object with the property values it was observed
with as features, and as effects ``success`` and every scalar (number or true/false) in
its measured ``effects``.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.exceptions import LimitExceeded
from app.schemas.common import Page
from app.schemas.equivalences import (
    ComparisonRead,
    ConfigurationRead,
    EquivalenceIn,
    EquivalenceRead,
    NetworkIn,
    NetworkRead,
    NetworkVariableRead,
    PairRead,
)
from graph.models import Action, Actor, Affordance, Environment
from graph.models import Network as NetworkRow
from graph.models import NetworkEdge, NetworkVariable
from graph.repositories.common import ensure_unique, page
from graph.repositories.events import emit
from graph.repositories.actions import actions_matching
from graph.repositories.common import get_node_by_name
from learning.equivalence import FIXED, Effect, Network, Record, equivalences, learn_network
from learning.equivalence_tables import Comparison
from learning.errors import InvalidParameter

__all__ = ["find_equivalences", "record_of", "create_network", "network_read",
           "list_networks", "delete_network", "MAX_RECORDS", "MAX_VARIABLES"]

#: The most actions one network is learned from, and the most variables it has.
MAX_RECORDS = 20_000
MAX_VARIABLES = 40


def _scalars(effects: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in effects.items()
            if isinstance(v, (bool, int, float)) and not (isinstance(v, float) and v != v)}


def record_of(action: Action) -> Record:
    """The interaction record of a stored action."""
    features = dict((action.observed or {}).get("tool") or {})
    effects = {**_scalars(action.effects or {}), "success": action.success}
    return Record(action.actor.name, action.affordance.name, action.tool.name, features,
                  effects, action.actor.embodiment)


def _select(records: list[Record], variables: list[str] | None, effect: str) -> list[Record]:
    """The records with only the chosen variables (default: every feature, and every
    effect all of them have)."""
    features = set().union(*(r.features for r in records))
    common = set.intersection(*(set(r.effects) for r in records))
    if variables is None:
        keep_f, keep_e = features, common
    else:
        keep_f, keep_e = set(), set()
        for i, name in enumerate(variables):
            if name in FIXED:
                continue
            if name in features:
                keep_f.add(name)
            elif name in common:
                keep_e.add(name)
            else:
                raise InvalidParameter(
                    f"no variable {name!r} in every selected action; the actions have "
                    f"{', '.join(sorted(features | common))}", field=f"variables.{i}")
    if effect in common:
        keep_e.add(effect)
    elif effect in features:
        keep_f.add(effect)
    else:
        raise InvalidParameter(f"no variable {effect!r} in every selected action; the "
                               f"actions have {', '.join(sorted(features | common))}",
                               field="effect.variable")
    if len(keep_f) + len(keep_e) + len(FIXED) > MAX_VARIABLES:
        raise LimitExceeded(f"at most {MAX_VARIABLES} variables; name fewer",
                            field="variables")
    return [Record(r.actor, r.action, r.object, {k: v for k, v in r.features.items()
                                                   if k in keep_f},
                   {k: v for k, v in r.effects.items() if k in keep_e}, r.embodiment)
            for r in records]


def _comparison(c: Comparison) -> ComparisonRead:
    return ComparisonRead(table=c.table, row=c.row, differs=list(c.differs),
                          conclusion=c.conclusion, inconsistent=c.inconsistent,
                          reason=c.reason)


def find_equivalences(*, session: Session, data: EquivalenceIn) -> EquivalenceRead:
    """Learn the network over the selected actions and list what reaches the effect."""
    return _learn(session, data)[0]


def _learn(session: Session, data: EquivalenceIn) -> tuple[EquivalenceRead, Network]:
    spec = data.effect
    action_names = data.actions
    if spec.affordance is not None:
        action_names = [spec.affordance]
        effect = Effect("success", equals=True)
    else:
        assert spec.variable is not None
        effect = Effect(spec.variable, spec.lower, spec.upper, spec.equals)
    effect.check()
    environment = (get_node_by_name(session, Environment, data.environment,
                                    field="environment") if data.environment else None)
    affordances = ([get_node_by_name(session, Affordance, n,
                                     field="effect.affordance" if spec.affordance else
                                     f"actions.{i}").id for i, n in enumerate(action_names)]
                   if action_names else None)
    actors = ([get_node_by_name(session, Actor, n, field=f"actors.{i}").id
               for i, n in enumerate(data.actors)] if data.actors else None)
    actions = actions_matching(session, environment_id=environment.id if environment else None,
                               affordance_ids=affordances, actor_ids=actors,
                               limit=MAX_RECORDS + 1)
    if len(actions) > MAX_RECORDS:
        raise LimitExceeded(f"more than {MAX_RECORDS} actions match; narrow the selection "
                            "(environment, actions, actors)", field="actions")
    if len(actions) < 2:
        raise InvalidParameter(f"{len(actions)} action(s) match; a network needs at least two",
                               field="actions")
    records = _select([record_of(a) for a in actions], data.variables, effect.variable)
    network = learn_network(records, restarts=data.restarts, seed=data.seed)
    gone = data.unavailable.model_dump()
    for i, embodiment in enumerate(gone.pop("embodiment")):
        named = [r.actor for r in records if r.embodiment == embodiment]
        if not named:
            raise InvalidParameter(f"no selected action's actor has the embodiment "
                                   f"{embodiment!r}", field=f"unavailable.embodiment.{i}")
        gone["actor"] = [*gone["actor"], *named]
    result = equivalences(network, effect, theta=data.theta, unavailable=gone)
    index = {id(r): i for i, r in enumerate(result.configurations)}
    return _read(data, spec, effect, records, network, result, index), network


def _read(data, spec, effect, records, network, result, index) -> EquivalenceRead:
    above = {id(r) for r in result.above}
    return EquivalenceRead(
        effect={k: v for k, v in {"variable": effect.variable, "lower": effect.lower,
                                  "upper": effect.upper, "equals": effect.equals,
                                  "affordance": spec.affordance}.items() if v is not None},
        theta=data.theta, records=len(records),
        variables={k: list(v) for k, v in network.variables.items()},
        edges=[tuple(e) for e in network.edges], score=network.score,
        configurations=[ConfigurationRead(
            actor=r.configuration.actor.name, embodiment=r.configuration.actor.embodiment,
            action=r.configuration.action, object=r.configuration.object,
            features=dict(r.configuration.features), probability=r.probability.value,
            trials=r.probability.trials, above=id(r) in above)
            for r in result.configurations],
        pairs=[PairRead(a=index[id(result.above[i])], b=index[id(result.above[j])],
                        actor_perspective=_comparison(actor),
                        object_perspective=_comparison(obj))
               for i, j, actor, obj in result.pairs])


def _kind(name: str, network: Network) -> str:
    if name in FIXED:
        return name
    return "feature" if any(name in r.features for r in network.records) else "effect"


def create_network(*, session: Session, data: NetworkIn) -> NetworkRead:
    """Learn the network, store it (variables and edges: a graph the Cypher endpoint and
    the dashboard show) and answer with it and the equivalences it gives; commits."""
    ensure_unique(session, NetworkRow, data.name)
    answer, network = _learn(session, data)
    row = NetworkRow(name=data.name, request=data.model_dump(mode="json"),
                     records=answer.records, score=answer.score)
    names = [*network.variables, *network.constant]
    variables = {n: NetworkVariable(name=n, kind=_kind(n, network),
                                    states=list(network.variables.get(n)
                                                or [network.constant[n]]))
                 for n in names}
    row.variables = list(variables.values())
    session.add(row)
    session.flush()
    row.edges = [NetworkEdge(network_id=row.id, parent_id=variables[a].id,
                             child_id=variables[b].id) for a, b in network.edges]
    session.flush()
    emit(session, "network.created", network=row.id, name=row.name)
    session.commit()
    return network_read(row, answer)


def network_read(row: NetworkRow, answer: EquivalenceRead | None = None) -> NetworkRead:
    by_id = {v.id: v.name for v in row.variables}
    return NetworkRead(
        id=row.id, name=row.name, records=row.records, score=row.score, request=row.request,
        variables=[NetworkVariableRead(id=v.id, name=v.name, kind=v.kind, states=v.states)
                   for v in row.variables],
        edges=[(by_id[e.parent_id], by_id[e.child_id]) for e in row.edges],
        created_at=row.created_at, equivalences=answer)


def list_networks(*, session: Session, limit: int, offset: int) -> Page[NetworkRead]:
    rows, total = page(session, select(NetworkRow).order_by(NetworkRow.id), limit=limit,
                       offset=offset)
    return Page[NetworkRead](items=[network_read(r) for r in rows], total=total,
                             limit=limit, offset=offset)


def delete_network(*, session: Session, network: NetworkRow) -> None:
    emit(session, "network.deleted", network=network.id, name=network.name)
    session.delete(network)
    session.commit()
