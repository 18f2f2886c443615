"""Services of hypothesis learning: demonstrations in, pools generated (with replay), pools read."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sqlalchemy.orm import Session

from app.schemas.actions import ActionRead
from app.schemas.learning import (
    DemonstrationIn,
    GenerateIn,
    GenerateRead,
    HistoryPoint,
    ModelRead,
    PoolRead,
)
from app.services.actions import action_read
from app.exceptions import NoDemonstrations
from app.services.evidence import evidence_changed, rebuild
from graph.beliefs import current_universe, load
from graph.errors import GraphError, NodeNotFound
from graph.evidence import evidence_of
from graph.models import Actor, Affordance, Belief, Environment, Pool
from graph.repositories import actions as action_repo
from graph.repositories import agents as agent_repo
from graph.repositories import pools as pool_repo
from graph.repositories.common import get_node_by_name
from graph.repositories.objects import object_by_name
from learning.pools import generate_beliefs

__all__ = ["record_demonstrations", "generate", "list_pools", "list_models", "pool_history",
           "pool_read"]


def record_demonstrations(*, session: Session, items: Sequence[DemonstrationIn]) -> list[ActionRead]:
    """Record demonstrations as successful actions, all or none."""
    created = []
    for i, item in enumerate(items):
        at = f"items.{i}" if len(items) > 1 else None
        try:
            environment = get_node_by_name(session, Environment, item.environment,
                                           field="environment")
            created.append(action_repo.create_action(
                session,
                affordance=get_node_by_name(session, Affordance, item.affordance, field="affordance"),
                actor=get_node_by_name(session, Actor, item.actor, field="actor"),
                tool=object_by_name(session, environment, item.tool, "tool"),
                affected=(object_by_name(session, environment, item.affected, "affected")
                          if item.affected else None),
                environment=environment, source="demonstration", success=True,
                effects=item.effects, external_id=item.external_id))
        except GraphError as error:
            session.rollback()
            raise (error.at(at) if at else error) from None
    # New demonstrations are new evidence: hypotheses already generated follow them.
    evidence_changed(session=session, affordance_ids=[a.affordance_id for a in created])
    session.commit()
    return [action_read(a) for a in created]


def pool_read(pool: Pool, belief: Belief) -> PoolRead:
    return PoolRead(affordance=pool.affordance.name, role=pool.role, size=pool.size,
                    entropy_bits=pool.entropy_bits, power_set=pool.power_set,
                    salient_super_set=pool.salient_super_set, consistent=pool.consistent,
                    epsilon=belief.epsilon, threshold=belief.threshold, evidence=belief.evidence,
                    updated_at=pool.updated_at)


def generate(*, session: Session, data: GenerateIn) -> GenerateRead:
    """(Re)generate pools from every demonstration, then replay every recorded outcome:
    regenerating never drops evidence, and it serialises with outcomes (it takes the
    locks they take), so none is lost while it runs."""
    if data.affordances is None:
        affordances = agent_repo.all_affordances(session)
    else:
        affordances = [get_node_by_name(session, Affordance, name, field=f"affordances.{i}")
                       for i, name in enumerate(data.affordances)]
    pools, replayed, skipped = [], {}, []
    for i, affordance in enumerate(affordances):
        try:
            row = rebuild(session=session, affordance=affordance, event="generated",
                          threshold=data.threshold, epsilon=data.epsilon,
                          field=f"affordances.{i}")
        except NoDemonstrations:
            if data.affordances is not None:
                raise
            skipped.append(affordance.name)
            continue
        assert row is not None
        replayed[affordance.name] = row.evidence
        pools += [pool_read(p, row) for p in pool_repo.pools_of(session, row.id)]
    session.commit()
    return GenerateRead(pools=pools, replayed_outcomes=replayed, skipped=skipped)


def list_pools(*, session: Session) -> list[PoolRead]:
    return [pool_read(pool, belief) for pool, belief in pool_repo.pools_with_beliefs(session)]


def _pool(session: Session, affordance: str, role: str) -> tuple[Affordance, Pool]:
    aff = get_node_by_name(session, Affordance, affordance, field="affordance")
    pool = pool_repo.pool_of(session, aff.id, role)
    if pool is None:
        raise NodeNotFound(f"No {role!r} pool for {affordance!r}.", field="role")
    return aff, pool


def _weight_history(session: Session, aff: Affordance, row: Belief, role: str,
                    page: np.ndarray) -> list[list[float]]:
    """Each page model's posterior after generation and after every outcome, by replaying
    the recorded evidence (the posterior is not stored per step)."""
    universe = current_universe(session)
    demos, outcomes = evidence_of(session, aff, universe)
    beliefs = generate_beliefs(universe, {aff.name: tuple(aff.roles)}, demos,
                               threshold=row.threshold, epsilon=row.epsilon, floor=row.floor)
    belief = beliefs[aff.name]
    steps = [belief.model_weights(role).reshape(-1)[page]]
    for outcome in outcomes:
        belief.update(outcome.tool, outcome.affected, outcome.success)
        steps.append(belief.model_weights(role).reshape(-1)[page])
    return np.stack(steps, axis=1).tolist()


def list_models(*, session: Session, affordance: str, role: str, limit: int, offset: int,
                history: bool = False):
    """A pool's models, heaviest first, with logic form and REQUIRES values (and, when
    asked, each model's weight after generation and after every outcome)."""
    aff, pool = _pool(session, affordance, role)
    loaded = load(session, aff)
    weights = loaded.belief.model_weights(role).reshape(-1)
    order = np.lexsort((np.arange(len(weights)), -weights))
    page = order[offset:offset + limit]
    histories = _weight_history(session, aff, loaded.row, role, page) if history else None
    ids = pool_repo.model_ids(session, pool.id, page)
    space = loaded.belief.space(role)
    items = []
    for position, index in enumerate(page):
        model = space.model(int(index))
        items.append(ModelRead(id=ids[int(index)], affordance=aff.name, role=role,
                               flat_index=int(index), logic=model.logic(aff.name),
                               requires={k: list(v) for k, v in model.constraints.items()},
                               weight=float(weights[index]),
                               weight_history=None if histories is None else histories[position]))
    return items, len(weights)


def pool_history(*, session: Session, affordance: str, role: str) -> list[HistoryPoint]:
    _, pool = _pool(session, affordance, role)
    return [HistoryPoint.model_validate(r) for r in pool_repo.history_of(session, pool.id)]

