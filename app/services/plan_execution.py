"""Executing a plan on the simulated PR2 in a persistent scene, with replanning.

Each manoeuvre of the plan (pick, carry and the place, stack or insert it ends in) is
performed in one :class:`sim.tabletop.Tabletop` that keeps what earlier steps did. Every
attempt is evidence: it is recorded as an experiment outcome of the affordance it tried
(carry when the grasp or the carry failed, else the place, stack or insert), through the
same service as a robot's outcome (one transaction, keyed by plan and step, so a retried
worker never counts it twice). The **online affordance table** of paper 003 keeps the
newest effect per (action, object[, other object]); an action whose newest effect is
undesired (any failure) is filtered out of the next plan. On a failure the scene is
observed, and a new plan is made from what is where, with the updated beliefs and the
table's filter, up to ``max_replans`` times. The trace (steps, outcomes, replans, the
table, the final layout) is stored on the plan that was asked to execute.
"""

from __future__ import annotations

import os
import subprocess
import sys
import uuid
from collections.abc import Callable

from sqlalchemy.orm import Session

from app.schemas.experiments import OutcomeIn
from app.schemas.plans import ExecuteIn
from app.services import experiments as experiment_service
from app.services.plans import replan, tray_of
from app.services.runs import HOST, worker_gone
from graph.db import retrying
from graph.errors import NodeInUse
from graph.models import Actor, Affordance, Experiment, Plan
from graph.names import name_key
from graph.repositories.common import get_node_by_name
from graph.repositories.events import emit
from graph.repositories.objects import objects_of, properties_of
from graph.types import utcnow
from planner.task import Layout

__all__ = ["start_execution", "tabletop_for_plan", "execute_plan", "cancel_execution",
           "launch_plan_worker", "mark_if_interrupted",
           "UNDESIRED_OK",
           "AffordanceTable"]

LEASE_SECONDS = 300.0
#: The one desired effect of a tray-task action; every other effect is undesired.
UNDESIRED_OK = "on_tray"


class AffordanceTable:
    """Paper 003's online affordance table: (object, action) → the newest effect seen; an
    action whose newest effect is undesired is filtered out of planning."""

    def __init__(self, rows: list[dict] | None = None) -> None:
        self.rows: dict[tuple[str, str, str | None], str] = {
            (r["action"], r["object"], r.get("with")): r["effect"] for r in rows or []}

    def observe(self, action: str, tool: str, affected: str | None, effect: str) -> None:
        key = (action, tool, affected)
        self.rows.pop(key, None)          # the newest observation replaces the older one
        self.rows[key] = effect

    def blocked(self) -> frozenset:
        return frozenset(k for k, effect in self.rows.items() if effect != UNDESIRED_OK)

    def as_rows(self) -> list[dict]:
        return [{"action": a, "object": t, "with": w, "effect": e,
                 "filtered": e != UNDESIRED_OK} for (a, t, w), e in self.rows.items()]


def launch_plan_worker(database_url: str, plan_id: int) -> int:
    env = {**os.environ, "AKG_DATABASE_URL": database_url}
    process = subprocess.Popen([sys.executable, "-m", "app.plan_worker", str(plan_id)], env=env,
                               stdin=subprocess.DEVNULL, start_new_session=True)
    return process.pid


def start_execution(*, session: Session, plan: Plan, data: ExecuteIn,
                    launch: Callable[[str, int], int], database_url: str) -> Plan:
    """Queue the plan's execution and start its worker; commits."""
    if plan.status != "solved":
        raise NodeInUse(f"Plan {plan.id} is {plan.status}; only a solved plan executes.",
                        field="plan_id")
    if mark_if_interrupted(session=session, plan=plan).execution_status in ("queued",
                                                                            "running"):
        raise NodeInUse(f"Plan {plan.id} is already executing.", field="plan_id")
    get_node_by_name(session, Actor, data.actor, field="actor")
    plan.execution_status = "queued"
    plan.cancel_requested = False
    # Each execution has its own id: its outcomes are keyed by it, so executing a plan
    # again records new evidence, and a retried write of one execution does not.
    plan.trace = {"settings": data.model_dump(mode="json"), "execution": uuid.uuid4().hex,
                  "steps": [], "replans": [], "table": [], "plans": [plan.id]}
    plan.heartbeat_at = utcnow()
    session.commit()
    plan.worker_pid = launch(database_url, plan.id)
    plan.worker_host = HOST
    session.commit()
    return plan


def _manoeuvres(plan: Plan) -> list[dict]:
    """The steps that end a manoeuvre (place, stack, insert), in order."""
    return [s for s in plan.result["steps"] if s["action"] in ("place", "stack", "insert")]


def _record(session: Session, plan: Plan, environment, actor: str, affordance: str,
            tool: str, affected: str | None, success: bool, effects: dict, snapshots: dict,
            key: str, certainty: float) -> int:
    """The attempt as an experiment outcome (the Bayesian update of a robot's outcome)."""
    objects = {o.name: o for o in session.scalars(objects_of(environment)).all()}
    row = session.query(Affordance).filter(Affordance.name_key == name_key(affordance)).one()
    experiment = Experiment(affordance=row, environment_id=environment.id, tool=objects[tool],
                            affected=objects[affected] if affected else None, strategy="plan",
                            mode="available", gain=0.0, p_success=certainty,
                            informs=[affordance], belief_version=0)
    session.add(experiment)
    session.flush()
    emit(session, "experiment.proposed", experiment=experiment.id, affordance=affordance,
         gain=0.0, p_success=certainty, run=None, plan=plan.id)
    session.commit()
    experiment_id = experiment.id
    retrying(session, lambda: experiment_service.claim(
        session=session, actor=actor, ttl=LEASE_SECONDS,
        experiment=session.get(Experiment, experiment_id)))
    retrying(session, lambda: experiment_service.record_outcome(
        session=session, experiment=session.get(Experiment, experiment_id),
        data=OutcomeIn(actor=actor, success=success, effects=effects), key=key,
        snapshots=snapshots))
    return experiment_id


#: Objects a plan leaves out for these causes are laid out within reach too, where there is
#: room: a replan from the observed table (with the beliefs its steps updated) may take
#: them up. Those the robot is not trusted to carry stand with the scenery.
SPARE_CAUSES = ("room", "place")


def tabletop_for_plan(session: Session, plan: Plan, reachable: list[str], seed: int,
              grasps: str = "geometric"):
    """The plan's table, its placements learned from the environment's stored ones and,
    with ``grasps="learned"``, its grasps drawn from the stored approach densities."""
    from app.services.surfaces import approach_densities, past_placements
    from sim.bodies import spec_of   # the simulator is loaded only where plans execute
    from sim.tabletop import Tabletop

    objects = list(session.scalars(objects_of(plan.environment)).all())
    tray, _ = tray_of(objects, plan.request.get("tray"))
    specs = [spec_of(o.name, properties_of(o), o.attributes or {}) for o in objects
             if tray is None or o.id != tray.id]
    tray_spec = spec_of(tray.name, properties_of(tray), tray.attributes or {}) if tray else None
    spare = [o["object"] for o in plan.result["left_out"] if o.get("cause") in SPARE_CAUSES]
    return Tabletop(specs, tray_spec, reachable=reachable, spare=spare, seed=seed,
                    placements=past_placements(session, plan.environment),
                    approaches=approach_densities(session) if grasps == "learned" else None)


def _layout(observed: dict) -> Layout:
    return Layout(on_tray=tuple(observed["on_tray"]), stacked=dict(observed["stacked"]),
                  inside=dict(observed["inside"]), away=tuple(observed["away"]),
                  positions={n: tuple(p) for n, p in observed.get("positions", {}).items()})


def execute_plan(sessions, plan_id: int) -> str:
    """Execute the plan to its end (replanning on failures); returns the final status."""
    with sessions() as session:
        plan = session.get(Plan, plan_id)
        if plan is None or plan.execution_status not in ("queued", "running"):
            return plan.execution_status if plan else "missing"
        plan.execution_status, plan.worker_pid, plan.worker_host = "running", os.getpid(), HOST
        plan.heartbeat_at = utcnow()
        settings = {**plan.trace["settings"], "execution": plan.trace["execution"]}
        session.commit()
        reachable = list(plan.result["handled"])
        table = tabletop_for_plan(session, plan, reachable, settings["seed"],
                          settings.get("grasps", "geometric"))
    try:
        return _run(sessions, plan_id, table, settings)
    finally:
        table.close()


def _run(sessions, plan_id: int, table, settings: dict) -> str:
    affordances = AffordanceTable()
    current_id, replans, number = plan_id, 0, 0
    while True:
        with sessions() as session:
            current = session.get(Plan, current_id)
            steps = _manoeuvres(current)
            # What this plan has on the tray so far: checked after every step that succeeds.
            expected = set(current.result["already_on_tray"])
        failed, disturbed = None, []
        for step in steps:
            with sessions() as session:
                root = session.get(Plan, plan_id)
                if root.cancel_requested:
                    return _finish(session, root, table, affordances, "cancelled")
            number += 1
            outcome = table.perform(step["action"], step["tool"], step["affected"],
                                    step["slot_xy"])
            if outcome.success:
                # Seen after the step: what it knocked off the tray (a tower beside its
                # slot, the base under it) is replanned for at once, not found at the end.
                expected.add(step["tool"])
                disturbed = sorted(expected - _layout(table.observe()).placed())
            # A failed grasp or carry is evidence about carry; otherwise about the release.
            tried = "carry" if outcome.failure in _CARRY_FAILURES else step["action"]
            affected = step["affected"] if tried in ("stack", "insert") else None
            relied = step["relies_on"][0]["certainty"] if step["relies_on"] else 0.5
            with sessions() as session:
                root = session.get(Plan, plan_id)
                experiment = _record(
                    session, root, root.environment, settings["actor"], tried, step["tool"],
                    affected, outcome.success, outcome.effects,
                    {k: v for k, v in (("before", outcome.before_png),
                                       ("after", outcome.after_png)) if v is not None},
                    key=f"plan-{plan_id}-{settings['execution']}-attempt-{number}",
                    certainty=relied)
                affordances.observe(tried, step["tool"], affected,
                                    UNDESIRED_OK if outcome.success else outcome.failure
                                    or "not_done")
                root = session.get(Plan, plan_id)
                entry = {"n": number, "plan": current_id, "index": step["index"],
                         "action": step["action"], "tool": step["tool"],
                         "affected": step["affected"], "slot": step["slot"],
                         "success": outcome.success, "reason": outcome.reason,
                         "failure": outcome.failure, "evidence": {"affordance": tried,
                                                                 "experiment": experiment},
                         "wall_seconds": round(outcome.wall_seconds, 3)}
                if disturbed:
                    entry["disturbed"] = disturbed
                root.trace = {**root.trace, "steps": [*root.trace["steps"], entry],
                              "table": affordances.as_rows()}
                root.heartbeat_at = utcnow()
                emit(session, "plan.step", plan=plan_id, **{k: entry[k] for k in (
                    "n", "action", "tool", "affected", "success", "failure")})
                session.commit()
            if not outcome.success or disturbed:
                failed = step
                break
        with sessions() as session:
            root = session.get(Plan, plan_id)
            if failed is None:
                return _finish(session, root, table, affordances, "done")
            if replans >= settings["max_replans"]:
                return _finish(session, root, table, affordances, "failed",
                               f"{'a step disturbed the tray' if disturbed else 'step failed'}"
                               f" after {replans} replans")
            observed = table.observe()
            new = replan(session=session, parent=session.get(Plan, current_id),
                         layout=_layout(observed), blocked=affordances.blocked())
            replans += 1
            note = {"after": number, "plan": new.id, "status": new.status,
                    "why": (f"{', '.join(disturbed)} left the tray" if disturbed
                            else f"{failed['action']} {failed['tool']} failed"),
                    "layout": observed, "filtered": [list(b) for b in
                                                     sorted(affordances.blocked(), key=str)]}
            root.trace = {**root.trace, "replans": [*root.trace["replans"], note],
                          "plans": [*root.trace["plans"], new.id]}
            emit(session, "plan.replanned", plan=plan_id, new_plan=new.id, status=new.status,
                 steps=len(new.result["steps"]))
            session.commit()
            if new.status != "solved":
                return _finish(session, root, table, affordances, "failed",
                               f"the replan is {new.status}")
            current_id = new.id


#: Failures that happen before anything is let go: the object was never carried.
_CARRY_FAILURES = {"too_wide", "too_thin", "unreachable", "missed", "too_heavy"}


def _finish(session: Session, root: Plan, table, affordances: AffordanceTable, status: str,
            why: str | None = None) -> str:
    observed = table.observe()
    root = session.get(Plan, root.id)
    root.execution_status = status
    root.heartbeat_at = utcnow()
    root.trace = {**root.trace, "table": affordances.as_rows(), "final_layout": observed,
                  "on_tray": sorted(_layout(observed).placed()),
                  "poses": table.poses(),
                  "ended": why or status}
    emit(session, "plan.finished", plan=root.id, status=status,
         steps=len(root.trace["steps"]), replans=len(root.trace["replans"]))
    session.commit()
    return status


def cancel_execution(*, session: Session, plan: Plan) -> Plan:
    """Ask an execution to stop: a running worker stops before its next step."""
    if plan.execution_status not in ("queued", "running"):
        raise NodeInUse(f"Plan {plan.id} is not executing.", field="plan_id")
    plan.cancel_requested = True
    if plan.execution_status == "queued":
        plan.execution_status = "cancelled"
    session.commit()
    return plan


#: An executing plan whose worker has not beaten for this long is taken as interrupted
#: (a step on the simulated PR2 takes 10-20 s).
STALE_SECONDS = 120.0


def mark_if_interrupted(*, session: Session, plan: Plan) -> Plan:
    """An execution whose worker is gone is marked ``interrupted`` (read paths call this)."""
    if plan.execution_status not in ("queued", "running"):
        return plan
    if worker_gone(plan, STALE_SECONDS):
        plan.execution_status = "interrupted"
        plan.trace = {**(plan.trace or {}), "ended": "the worker stopped before the plan "
                      "finished; POST /plans/{id}/execute starts it again from the scene's "
                      "start"}
        session.commit()
    return plan
