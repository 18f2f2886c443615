"""``akg check``: the store's invariants, each checked over every row it covers.

- **outcomes**: an experiment is ``done`` exactly when it names its outcome action; that
  action is an experiment action of the experiment's affordance and objects, and the
  outcome of no other experiment;
- **beliefs**: every stored posterior equals a replay of its recorded evidence (its pools
  generated again from the demonstrations, every outcome applied in order, with the
  belief's own threshold, ε and floor) to 1e-9 in every model's weight, and counts the
  outcomes the evidence holds;
- **models**: every pool holds one model row per model of its space (``consistent``:
  its ``size``, the models still visible above the floor, may be fewer), belongs to a
  belief of its own
  affordance, and no model or pool is left without its pool or belief;
- **snapshots**: every experiment picture belongs to an experiment that is done (they are
  stored with the outcome, in its transaction);
- **events**: every event names experiments, runs, plans and actions that exist (events
  are written in the transaction of the change they report); an experiment has at most
  one ``experiment.outcome`` event, naming its outcome action;
- **storage** (SQLite): ``PRAGMA integrity_check`` and ``PRAGMA foreign_key_check``.

Nothing is written: the report lists every violation found.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from graph.beliefs import current_universe, load
from graph.db import read_one_snapshot
from graph.errors import GraphError
from graph.evidence import evidence_of
from graph.models import Action, Affordance, Belief, Event, Experiment, Model, Plan, Pool, Run, \
    Snapshot
from learning.errors import LearningError
from learning.replay import replay

__all__ = ["CHECKS", "Report", "Violation", "check_store", "WEIGHT_TOLERANCE"]

CHECKS = ("outcomes", "beliefs", "models", "snapshots", "events", "storage")
#: Largest difference of a model's weight from the replay's that still counts as equal.
WEIGHT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Violation:
    check: str
    subject: str
    detail: str


@dataclass
class Report:
    """What each check examined (rows of its kind) and every violation found."""

    examined: dict[str, int] = field(default_factory=dict)
    violations: list[Violation] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.violations

    def add(self, check: str, subject: str, detail: str) -> None:
        self.violations.append(Violation(check, subject, detail))

    def as_dict(self) -> dict[str, Any]:
        counts = Counter(v.check for v in self.violations)
        return {"ok": self.ok,
                "checks": [{"check": c, "examined": n, "violations": counts.get(c, 0)}
                           for c, n in self.examined.items()],
                "violations": [v.__dict__ for v in self.violations]}


def check_store(session: Session, *, checks: tuple[str, ...] = CHECKS) -> Report:
    """Run ``checks`` (all by default) on the store ``session`` reads, in one snapshot of
    it (writers may go on meanwhile)."""
    unknown = set(checks) - set(CHECKS)
    if unknown:
        raise ValueError(f"unknown checks: {sorted(unknown)}")
    if not session.in_transaction():  # else it reads in the transaction it is in
        read_one_snapshot(session)
    report = Report()
    for name in CHECKS:
        if name in checks:
            report.examined[name] = _CHECKS[name](session, report)
    return report


def _outcomes(session: Session, report: Report) -> int:
    experiments = session.execute(select(
        Experiment.id, Experiment.status, Experiment.action_id, Experiment.affordance_id,
        Experiment.tool_id, Experiment.affected_id, Experiment.claimed_by_id)).all()
    actions = {a.id: a for a in session.execute(select(
        Action.id, Action.source, Action.affordance_id, Action.tool_id,
        Action.affected_id)).all()}
    by_action: dict[int, list[int]] = defaultdict(list)
    for x in experiments:
        subject = f"experiment {x.id}"
        if x.status == "done" and x.action_id is None:
            report.add("outcomes", subject, "done, but names no outcome action")
        if x.status != "done" and x.action_id is not None:
            report.add("outcomes", subject, f"{x.status}, but names outcome action {x.action_id}")
        if x.status == "claimed" and x.claimed_by_id is None:
            report.add("outcomes", subject, "claimed by no actor")
        if x.action_id is None:
            continue
        by_action[x.action_id].append(x.id)
        action = actions.get(x.action_id)
        if action is None:
            report.add("outcomes", subject, f"its outcome action {x.action_id} does not exist")
            continue
        if action.source != "experiment":
            report.add("outcomes", subject,
                       f"its outcome action {action.id} is a {action.source}")
        for what in ("affordance_id", "tool_id", "affected_id"):
            if getattr(action, what) != getattr(x, what):
                report.add("outcomes", subject,
                           f"its outcome action {action.id} has another "
                           f"{what.removesuffix('_id')} ({getattr(action, what)}, "
                           f"not {getattr(x, what)})")
    for action_id, ids in sorted(by_action.items()):
        if len(ids) > 1:
            report.add("outcomes", f"action {action_id}",
                       f"the outcome of {len(ids)} experiments: {', '.join(map(str, ids))}")
    return len(experiments)


def _beliefs(session: Session, report: Report) -> int:
    rows = session.scalars(select(Belief).order_by(Belief.id)).all()
    universe = current_universe(session)
    for row in rows:
        affordance = session.get(Affordance, row.affordance_id)
        subject = f"belief of {affordance.name if affordance else row.affordance_id}"
        if affordance is None:
            report.add("beliefs", subject, "its affordance does not exist")
            continue
        try:
            stored = load(session, affordance, universe=universe).belief
            demos, outcomes = evidence_of(session, affordance, universe)
        except (GraphError, LearningError) as error:
            report.add("beliefs", subject, f"cannot be read: {error}")
            continue
        if row.evidence != len(outcomes):
            report.add("beliefs", subject, f"counts {row.evidence} outcomes; the evidence "
                                           f"holds {len(outcomes)}")
        if not demos:
            report.add("beliefs", subject, "has a posterior but no demonstrations")
            continue
        replayed = replay(universe, {affordance.name: tuple(affordance.roles)}, demos,
                          outcomes, threshold=row.threshold, epsilon=row.epsilon,
                          floor=row.floor)[affordance.name]
        for role in stored.pool_names():
            mine, again = stored.model_weights(role), replayed.model_weights(role)
            if mine.shape != again.shape:
                report.add("beliefs", subject, f"{role} pool holds {mine.size} models; a "
                                               f"replay of the evidence holds {again.size}")
                continue
            gap = float(np.max(np.abs(mine - again))) if mine.size else 0.0
            if not gap <= WEIGHT_TOLERANCE:
                report.add("beliefs", subject, f"{role} weights differ from a replay of the "
                                               f"evidence by up to {gap:.3g}")
    return len(rows)


def _models(session: Session, report: Report) -> int:
    counts = dict(session.execute(select(Model.pool_id, func.count())
                                  .group_by(Model.pool_id)).all())
    pools = session.execute(select(Pool.id, Pool.affordance_id, Pool.role, Pool.size,
                                   Pool.consistent, Pool.belief_id,
                                   Belief.affordance_id.label("of"))
                            .outerjoin(Belief, Belief.id == Pool.belief_id)).all()
    for p in pools:
        subject = f"pool {p.id} ({p.role})"
        if p.of is None:
            report.add("models", subject, f"its belief {p.belief_id} does not exist")
        elif p.of != p.affordance_id:
            report.add("models", subject, f"belongs to affordance {p.affordance_id}, its "
                                          f"belief to {p.of}")
        held = counts.pop(p.id, 0)
        # One row per model of the pool's space: the hypotheses consistent with the
        # demonstrations. Its ``size`` counts those still visible (above the floor), which
        # evidence shrinks while the rows stay.
        if held != p.consistent:
            report.add("models", subject, f"holds {held} model rows; its space has "
                                          f"{p.consistent} models")
        elif p.size > p.consistent:
            report.add("models", subject, f"shows {p.size} models of a space of "
                                          f"{p.consistent}")
    for pool_id, held in sorted(counts.items()):
        report.add("models", f"pool {pool_id}", f"{held} model rows, but no such pool")
    return sum(int(p.consistent) for p in pools)


def _snapshots(session: Session, report: Report) -> int:
    rows = session.execute(select(Snapshot.id, Snapshot.kind, Snapshot.experiment_id,
                                  Experiment.status)
                           .outerjoin(Experiment, Experiment.id == Snapshot.experiment_id)).all()
    for s in rows:
        subject = f"snapshot {s.id} ({s.kind})"
        if s.status is None:
            report.add("snapshots", subject, f"its experiment {s.experiment_id} does not exist")
        elif s.status != "done":
            report.add("snapshots", subject,
                       f"its experiment {s.experiment_id} is {s.status}, not done")
    return len(rows)


#: Event payload keys that name rows, and the table each names.
_REFERENCES = {"experiment": Experiment, "run": Run, "plan": Plan, "new_plan": Plan,
               "action": Action}


def _events(session: Session, report: Report) -> int:
    existing = {model: set(session.scalars(select(model.id)))
                for model in set(_REFERENCES.values())}
    outcome_of = dict(session.execute(select(Experiment.id, Experiment.action_id)).all())
    seen_outcomes: dict[int, int] = {}
    n = 0
    for event in session.scalars(select(Event).order_by(Event.id)).yield_per(1000):
        n += 1
        subject = f"event {event.id} ({event.kind})"
        payload = event.payload or {}
        for key, model in _REFERENCES.items():
            value = payload.get(key)
            if isinstance(value, int) and value not in existing[model]:
                report.add("events", subject, f"names {key} {value}, which does not exist")
        if event.kind == "experiment.outcome" and isinstance(payload.get("experiment"), int):
            experiment = payload["experiment"]
            if experiment in seen_outcomes:
                report.add("events", subject, f"a second outcome of experiment {experiment} "
                                              f"(the first: event {seen_outcomes[experiment]})")
            seen_outcomes.setdefault(experiment, event.id)
            action = outcome_of.get(experiment)
            if experiment in outcome_of and payload.get("action") != action:
                report.add("events", subject, f"names action {payload.get('action')}; "
                                              f"experiment {experiment}'s outcome is {action}")
    return n


def _storage(session: Session, report: Report) -> int:
    connection = session.connection()
    if connection.dialect.name != "sqlite":
        return 0  # PostgreSQL enforces foreign keys and checksums its pages itself
    integrity = [r[0] for r in connection.exec_driver_sql("PRAGMA integrity_check").all()]
    if integrity != ["ok"]:
        for line in integrity[:20]:
            report.add("storage", "integrity_check", line)
    for table, rowid, parent, _ in connection.exec_driver_sql("PRAGMA foreign_key_check").all():
        report.add("storage", f"{table} row {rowid}", f"refers to a missing {parent} row")
    return 1


_CHECKS = {"outcomes": _outcomes, "beliefs": _beliefs, "models": _models,
           "snapshots": _snapshots, "events": _events, "storage": _storage}
