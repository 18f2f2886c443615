"""Experiments: selection, claims under leases, and outcomes folded into the posterior in
one transaction, idempotently.

Claims and outcomes run in write sessions (SQLite: ``BEGIN IMMEDIATE``); on PostgreSQL a
claim locks its experiment row with ``FOR UPDATE SKIP LOCKED`` and an outcome locks the
affordance's belief row, so concurrent outcomes apply one at a time, in the order their
actions are numbered.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone

import numpy as np
from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from app.exceptions import IdempotencyConflict, LimitExceeded, TooManyClaims
from app.schemas.common import Page, Schema
from app.services.evidence import grow_after_outcome
from app.schemas.experiments import ClaimNextIn, ExperimentRead, OutcomeIn, OutcomeRead, SelectIn
from graph.beliefs import Loaded, beliefs_by_name, current_universe, load, load_all
from graph.errors import InvalidReference, MissingBelief, NodeInUse, NodeNotFound
from graph.evidence import observed_codes
from graph.learning_store import append_history, object_codes, store_update
from learning.presupposition import carried, informs
from graph.models import (Action, Actor, Environment, Experiment, IdempotencyKey, Object,
                          Snapshot)
from graph.repositories import actions as action_repo
from graph.repositories import experiments as repo
from graph.repositories.common import get_node, get_node_by_name, page
from graph.repositories.events import emit
from graph.types import utcnow
from graph.repositories.objects import objects_of
from learning.selection import ranked_ideals
from learning.strategies import NEEDS_HISTORY, Step, make_strategy

__all__ = ["experiment_read", "list_experiments", "select_experiments", "claim", "claim_next", "record_outcome",
           "snapshot_kinds", "snapshot_png"]


def experiment_read(e: Experiment, success: bool | None = None) -> ExperimentRead:
    return ExperimentRead(
        id=e.id, affordance=e.affordance.name, environment_id=e.environment_id,
        tool_id=e.tool_id, tool=e.tool.name if e.tool else None, affected_id=e.affected_id,
        affected=e.affected.name if e.affected else None, ideal=e.ideal, strategy=e.strategy,
        mode=e.mode, gain=e.gain, p_success=e.p_success, informs=e.informs, status=e.status,
        claimed_by=e.claimed_by.name if e.claimed_by else None,
        lease_expires_at=e.lease_expires_at, action_id=e.action_id, success=success,
        created_at=e.created_at)


def _history(session: Session, environment: Environment, universe, run_id: int | None):
    """Per affordance, the finished experiments (of the run, if any) as the learning-progress
    strategy reads them: was the prediction made before the outcome right, and what was
    explored (with the values it was observed with)."""
    history: dict[str, list[Step]] = {}
    for experiment, action in repo.done_with_actions(session, environment.id, run_id):
        tool, affected = observed_codes(universe, action)
        correct = (experiment.p_success >= 0.5) == action.success
        history.setdefault(experiment.affordance.name, []).append(Step(correct, tool, affected))
    return history


def list_experiments(*, session: Session, status: str | None, environment: str | None,
                     run_id: int | None, limit: int, offset: int) -> Page[ExperimentRead]:
    """Experiments, newest first, by status, environment and run."""
    stmt = select(Experiment).order_by(Experiment.id.desc())
    if status is not None:
        stmt = stmt.where(Experiment.status == status)
    if environment is not None:
        env = get_node_by_name(session, Environment, environment, field="environment")
        stmt = stmt.where(Experiment.environment_id == env.id)
    if run_id is not None:
        stmt = stmt.where(Experiment.run_id == run_id)
    rows, total = page(session, stmt, limit=limit, offset=offset)
    ids = [e.action_id for e in rows if e.action_id is not None]
    outcomes = dict(session.execute(select(Action.id, Action.success)
                                    .where(Action.id.in_(ids))).all()) if ids else {}
    return Page(items=[experiment_read(e, outcomes.get(e.action_id)) for e in rows],
                total=total, limit=limit, offset=offset)


def exhausted_cases(session: Session, environment: Environment, objects: Sequence[Object],
                    max_trials: int | None) -> dict[str, np.ndarray]:
    """Per affordance, the (tool, affected) indices into ``objects`` of the cases already
    tried ``max_trials`` times (affected -1 for single-role ones); none without a cap."""
    if max_trials is None:
        return {}
    index = {o.id: i for i, o in enumerate(objects)}
    out: dict[str, list[tuple[int, int]]] = {}
    for name, tool, affected in repo.tried_cases(session, environment.id, max_trials):
        if tool in index and (affected is None or affected in index):
            out.setdefault(name, []).append(
                (index[tool], -1 if affected is None else index[affected]))
    return {name: np.array(pairs, dtype=np.int64) for name, pairs in out.items()}


def merged(*excluded: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per affordance, the cases set aside by any of ``excluded``."""
    out: dict[str, list[np.ndarray]] = {}
    for part in excluded:
        for name, pairs in part.items():
            out.setdefault(name, []).append(np.asarray(pairs, dtype=np.int64).reshape(-1, 2))
    return {name: np.concatenate(parts) for name, parts in out.items()}


def select_experiments(*, session: Session, data: SelectIn, run_id: int | None = None,
                       exclude: Mapping[str, np.ndarray] | None = None) -> list[ExperimentRead]:
    """Rank candidate experiments with a strategy and store the top ``k`` as proposed;
    ``exclude``: cases set aside besides the exhausted ones (those a run's executor cannot
    carry out)."""
    environment = get_node_by_name(session, Environment, data.environment, field="environment")
    universe = current_universe(session)
    loaded = load_all(session, data.affordances, universe=universe)
    beliefs = {name: item.belief for name, item in loaded.items()}
    created = []
    if data.mode == "ideal":
        every = beliefs_by_name(session, universe=universe)
        requests = ranked_ideals(beliefs, every)[: data.k]
        for r in requests:
            created.append(Experiment(
                affordance=loaded[r.affordance].row.affordance, environment_id=environment.id,
                ideal={"properties": r.properties, "relations": r.relations,
                       "alternatives": {role: {c: list(v) for c, v in values.items()}
                                        for role, values in r.alternatives.items()}},
                strategy="info_gain", mode="ideal", gain=r.gain, p_success=r.p_success,
                informs=list(r.informs), belief_version=loaded[r.affordance].row.version))
    else:
        objects = session.scalars(objects_of(environment)).all()
        if not objects:
            raise InvalidReference(f"Environment {environment.name!r} has no objects.",
                                   field="environment")
        codes = object_codes(universe, objects)
        history = (_history(session, environment, universe, run_id)
                   if data.strategy in NEEDS_HISTORY else None)
        strategy = make_strategy(data.strategy, seed=data.seed, history=history)
        if data.affordances is not None and hasattr(strategy, "context"):
            strategy.context = beliefs_by_name(session, universe=universe)
        excluded = merged(exhausted_cases(session, environment, objects, data.max_trials),
                          exclude or {})
        for choice in strategy.choose(beliefs, codes, data.k, excluded):
            created.append(Experiment(
                affordance=loaded[choice.affordance].row.affordance,
                environment_id=environment.id, tool=objects[choice.tool],
                affected=None if choice.affected is None else objects[choice.affected],
                strategy=data.strategy, mode="available", gain=choice.gain,
                p_success=choice.p_success, informs=list(choice.informs),
                belief_version=loaded[choice.affordance].row.version))
    for experiment in created:
        experiment.run_id = run_id
    session.add_all(created)
    session.flush()
    for experiment in created:
        emit(session, "experiment.proposed", experiment=experiment.id,
             affordance=experiment.affordance.name, gain=experiment.gain,
             p_success=experiment.p_success, run=run_id)
    session.commit()
    return [experiment_read(e) for e in created]


@dataclass(frozen=True)
class Leases:
    """What one actor may hold: ``max_claims`` experiments at once, each for at most
    ``max_seconds`` (``max_claims_per_actor``, ``max_lease_seconds``); None: no bound
    (the service's own workers, which claim one at a time)."""

    max_claims: int | None = None
    max_seconds: float | None = None


def _within(session: Session, actor: Actor, ttl: float, leases: Leases) -> None:
    """Refuse a lease longer than allowed (422 ``ttl_seconds``), or a claim by an actor
    that already holds as many as allowed (429 with Retry-After: when its first runs out)."""
    if leases.max_seconds is not None and ttl > leases.max_seconds:
        raise LimitExceeded(f"A lease lasts at most {leases.max_seconds:g} s "
                            "(AKG_MAX_LEASE_SECONDS).", field="ttl_seconds")
    if leases.max_claims is None:
        return
    now = utcnow()
    held = repo.held_by(session, actor.id, now)
    if len(held) >= leases.max_claims:
        wait = max(1, math.ceil((_aware(held[0][1]) - now).total_seconds()))
        raise TooManyClaims(
            f"{actor.name!r} holds {len(held)} experiments under lease, as many as "
            f"AKG_MAX_CLAIMS_PER_ACTOR allows; post their outcomes (or wait {wait} s for "
            "the first lease to run out).", held=[i for i, _ in held], retry_after=wait)


def _aware(moment: datetime) -> datetime:
    return moment if moment.tzinfo is not None else moment.replace(tzinfo=timezone.utc)


def _take(session: Session, experiment: Experiment, actor: Actor, ttl: float, *,
          commit: bool = True) -> ExperimentRead:
    experiment.status = "claimed"
    experiment.claimed_by = actor
    experiment.lease_expires_at = utcnow() + timedelta(seconds=ttl)
    emit(session, "experiment.claimed", experiment=experiment.id, actor=actor.name,
         lease_expires_at=experiment.lease_expires_at.isoformat())
    session.flush()
    if commit:
        session.commit()
    return experiment_read(experiment)


def claim(*, session: Session, experiment: Experiment, actor: str, ttl: float,
          leases: Leases = Leases()) -> ExperimentRead:
    """Take a proposed experiment (or one whose lease expired) under a lease."""
    who = get_node_by_name(session, Actor, actor, field="actor")
    _within(session, who, ttl, leases)
    experiment_id = experiment.id
    taken = repo.open_by_id(session, experiment_id, utcnow())
    if taken is None:
        current = session.get(Experiment, experiment_id)
        raise NodeInUse(f"Experiment {experiment_id} is {current.status if current else 'gone'}"
                        " and not open for claims.", field="experiment_id")
    return _take(session, taken, who, ttl)


def claim_next(*, session: Session, data: ClaimNextIn, key: str | None = None,
               leases: Leases = Leases()) -> tuple[int, str | None]:
    """Claim the open experiment of largest gain: (200, JSON body), or (204, None) when
    there is none. With ``key``, a retried request (say, after a lost response) gets the
    same claim, byte for byte, instead of stranding it until its lease runs out."""
    digest = _hash("claim-next", data)
    if key is not None:
        first = _begin_idempotent(session, key, "claim-next", digest)
        if first is not None:
            return first
    who = get_node_by_name(session, Actor, data.actor, field="actor")
    _within(session, who, data.ttl_seconds, leases)
    now = utcnow()
    environment_id = None
    if data.environment is not None:
        environment_id = get_node_by_name(session, Environment, data.environment,
                                          field="environment").id
    experiment = repo.next_by_gain(session, now, environment_id=environment_id)
    if experiment is None:
        session.rollback()  # nothing was claimed: a retry with this key may claim
        return 204, None
    body = _take(session, experiment, who, data.ttl_seconds, commit=False).model_dump_json()
    if key is not None:
        _finish_idempotent(session, key, 200, body)
    session.commit()
    return 200, body


def _hash(scope: str | int, data: Schema) -> str:
    body = json.dumps({"experiment": scope, **data.model_dump(mode="json")}, sort_keys=True)
    return hashlib.sha256(body.encode()).hexdigest()


def _replayed(session: Session, key: str, digest: str) -> tuple[int, str] | None:
    stored = session.get(IdempotencyKey, key)
    if stored is None:
        return None
    if stored.request_hash != digest:
        raise IdempotencyConflict(
            "This Idempotency-Key was used with a different request.", field="Idempotency-Key")
    return stored.status_code, stored.response


def _begin_idempotent(session: Session, key: str, scope: str,
                      digest: str) -> tuple[int, str] | None:
    """The first response to ``key`` if it has one; else reserve the key in this
    transaction (a concurrent request with the same key waits for it, then replays it)."""
    first = _replayed(session, key, digest)
    if first is not None:
        return first
    session.add(IdempotencyKey(key=key, scope=scope, request_hash=digest, status_code=0,
                               response=""))
    try:
        session.flush()
    except IntegrityError:
        # A concurrent request with this key committed first: answer what it answered.
        session.rollback()
        first = _replayed(session, key, digest)
        if first is None:
            raise
        return first
    return None


def _finish_idempotent(session: Session, key: str, status_code: int, body: str) -> None:
    stored = session.get(IdempotencyKey, key)
    stored.status_code, stored.response = status_code, body


def record_outcome(*, session: Session, experiment: Experiment, data: OutcomeIn,
                   key: str | None, snapshots: Mapping[str, bytes] | None = None
                   ) -> tuple[int, str]:
    """Record an outcome in one transaction: the action, the posterior update and pruning,
    the history points, the closed experiment, its snapshots (PNG by kind, from an
    executor) and the idempotency record.

    Returns (status code, JSON body); a replayed key returns the first body, byte for byte.
    """
    experiment_id = experiment.id
    digest = _hash(experiment_id, data)
    if key is not None:
        first = _begin_idempotent(session, key, f"outcome:{experiment_id}", digest)
        if first is not None:
            return first
    who = get_node_by_name(session, Actor, data.actor, field="actor")
    # Lock the experiment (PostgreSQL), then read it as the lock holder sees it.
    experiment = repo.lock_experiment(session, experiment_id)
    now = utcnow()
    if experiment.status != "claimed":
        raise NodeInUse(f"Experiment {experiment_id} is {experiment.status}, not claimed.",
                        field="experiment_id")
    if experiment.claimed_by_id != who.id:
        raise NodeInUse(f"Experiment {experiment_id} is claimed by another actor.", field="actor")
    if experiment.lease_expires_at is None or experiment.lease_expires_at <= now:
        raise NodeInUse(f"The lease on experiment {experiment_id} has expired; claim it again.",
                        field="experiment_id")
    tool, affected = _objects_of(session, experiment, data)
    loaded, first = _beliefs_for_update(session, experiment.affordance)
    action = action_repo.create_action(
        session, affordance=experiment.affordance, actor=who, tool=tool, affected=affected,
        environment=tool.environment, source="experiment", success=data.success,
        effects=data.effects)
    tool_codes, affected_codes = observed_codes(loaded.belief.universe, action)
    if informs(loaded.belief.presupposes, data.success, data.effects):
        loaded.belief.update(tool_codes, affected_codes, data.success)
        if not grow_after_outcome(session=session, affordance=experiment.affordance,
                                  loaded=loaded):
            store_update(session, loaded.row, loaded.belief)
    # else: it failed before the tool was let go, which its models do not describe.
    stage = carried(data.success, data.effects) if first is not None else None
    if stage is not None:  # the first stage is an outcome of the presupposed affordance
        first.belief.update(tool_codes, None, stage)
        if not grow_after_outcome(session=session, affordance=experiment.affordance.presupposes,
                                  loaded=first):
            store_update(session, first.row, first.belief)
    experiment.status = "done"
    experiment.action_id = action.id
    experiment.tool, experiment.affected = tool, affected
    for kind, png in (snapshots or {}).items():
        session.add(Snapshot(experiment_id=experiment.id, kind=kind, png=png))
    session.flush()
    append_history(session, loaded.row, event="outcome", experiment_id=experiment.id)
    pools = _pool_summaries(loaded)
    emit(session, "experiment.outcome", experiment=experiment.id, actor=who.name,
         success=data.success, action=action.id)
    emit(session, "pool.changed", affordance=experiment.affordance.name, pools=pools)
    if stage is not None:
        append_history(session, first.row, event="outcome", experiment_id=experiment.id)
        first_pools = _pool_summaries(first)
        emit(session, "pool.changed", affordance=first.belief.name, pools=first_pools)
        pools += first_pools
    body = OutcomeRead(experiment=experiment_read(experiment), action_id=action.id,
                       pools=pools).model_dump_json()
    if key is not None:
        _finish_idempotent(session, key, 200, body)
    session.commit()
    return 200, body


def _pool_summaries(entry: Loaded) -> list[dict]:
    return [{"pool": s.name, "size": s.size, "entropy_bits": s.entropy_bits}
            for s in entry.belief.summaries()]


def _beliefs_for_update(session: Session, affordance) -> tuple[Loaded, Loaded | None]:
    """``affordance``'s belief and that of the affordance it presupposes (None when it
    presupposes nothing or that one has no belief yet), row-locked in affordance id
    order, the order rebuilds lock them in."""
    first_affordance = affordance.presupposes
    found: dict[int, Loaded] = {}
    for each in sorted(filter(None, (affordance, first_affordance)), key=lambda a: a.id):
        try:
            found[each.id] = load(session, each, for_update=True)
        except MissingBelief:
            if each is affordance:
                raise
    return found[affordance.id], (found.get(first_affordance.id)
                                  if first_affordance is not None else None)


def _objects_of(session: Session, experiment: Experiment, data: OutcomeIn):
    if experiment.mode == "ideal":
        if data.tool_id is None:
            raise InvalidReference("An ideal-object experiment needs the tool_id used.",
                                   field="tool_id")
        tool = get_node(session, Object, data.tool_id, field="tool_id")
        affected = (get_node(session, Object, data.affected_id, field="affected_id")
                    if data.affected_id is not None else None)
        return tool, affected
    for field, given, planned in (("tool_id", data.tool_id, experiment.tool_id),
                                  ("affected_id", data.affected_id, experiment.affected_id)):
        if given is not None and given != planned:
            raise InvalidReference(f"{field} differs from the experiment's.", field=field)
    return experiment.tool, experiment.affected


def snapshot_kinds(*, session: Session, experiment: Experiment) -> list[str]:
    """The kinds of snapshot (``before``, ``after``) an executor recorded for an experiment."""
    return repo.snapshot_kinds(session, experiment.id)


def snapshot_png(*, session: Session, experiment: Experiment, kind: str) -> bytes:
    """One snapshot of an experiment, as PNG bytes."""
    png = repo.snapshot_png(session, experiment.id, kind)
    if png is None:
        raise NodeNotFound(f"Experiment {experiment.id} has no {kind!r} snapshot.", field="kind")
    return png
