"""Task plans from the learned predictions: the tray task's inputs read from the store,
planned by :mod:`planner`, stored with their PDDL."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.schemas.common import Page
from app.schemas.plans import PlanIn, PlanRead
from app.services import substitution
from graph.beliefs import beliefs_by_name, current_universe, load_all
from graph.errors import InvalidReference
from graph.learning_store import object_codes
from graph.models import Actor, Environment, Object, Plan
from graph.names import name_key
from graph.repositories.common import get_node_by_name, page
from graph.repositories.events import emit
from graph.repositories.objects import objects_of, properties_of
from learning.explanations import explain_pair_texts
from learning.presupposition import end_to_end_pairs, explained
from planner.task import TRAY_SIZE, Item, Layout, Prediction, TrayTask
from sim.bodies import spec_of

__all__ = ["create_plan", "list_plans", "plan_read", "tray_of", "task_of", "replan", "item_of",
           "AFFORDANCES"]

AFFORDANCES = ("carry", "place", "stack", "insert")


def tray_of(objects: list[Object], name: str | None) -> tuple[Object | None, tuple[float, float]]:
    """The object used as the tray and its footprint (x, y; the default tray if none)."""
    if name is None:
        chosen = next((o for o in objects if o.name_key == "tray"), None)
    else:
        chosen = next((o for o in objects if o.name_key == name_key(name)), None)
        if chosen is None:
            raise InvalidReference(f"The environment has no object named {name!r}.",
                                   field="tray")
    if chosen is None:
        return None, TRAY_SIZE
    dims = spec_of(chosen.name, properties_of(chosen), chosen.attributes or {}).dimensions
    return chosen, (max(dims[0], dims[1]), min(dims[0], dims[1]))


def item_of(spec) -> Item:
    """The planner's view of a body: its footprint, and how far it and the open hand reach
    on the tray (the simulator's grasp geometry, in the tray's frame)."""
    from sim.grasps import hand_footprint   # the simulator's geometry, not its physics
    from sim.tabletop import tray_frame

    x, y, z = (float(v) for v in spec.dimensions)
    return Item(spec.name, (x, y), z, reach=tray_frame(hand_footprint(spec)),
                body=tray_frame((x / 2, x / 2, y / 2, y / 2)))


def _predictions(session: Session, objects: list[Object], trust: float
                 ) -> tuple[dict, dict, np.ndarray]:
    """Every vote ``POST /predictions`` gives for these objects, keyed like the planner's
    (affordance, tool, affected); explanations for the single-role ones (pairs are
    explained for the steps that use them)."""
    universe = current_universe(session)
    codes = object_codes(universe, objects)
    loaded = load_all(session, list(AFFORDANCES), universe=universe)
    beliefs = beliefs_by_name(session, universe=universe)
    names = [o.name for o in objects]
    out: dict = {}
    for affordance in ("carry", "place"):
        belief = loaded[affordance].belief
        certainty, texts = explained(beliefs, belief, codes, threshold=trust)
        for name, c, text in zip(names, certainty.tolist(), texts):
            out[(affordance, name, None)] = Prediction(affordance, name, None, c, text)
    for affordance in ("stack", "insert"):
        votes = end_to_end_pairs(beliefs, loaded[affordance].belief, codes, codes)
        for i, tool in enumerate(names):
            for j, affected in enumerate(names):
                if i != j:
                    out[(affordance, tool, affected)] = Prediction(
                        affordance, tool, affected, float(votes[i, j]))
    return out, {a: loaded[a].belief for a in AFFORDANCES}, codes


def _override(predictions: dict, data: PlanIn, names: set[str]) -> None:
    by_key = {name_key(n): n for n in names}
    for i, o in enumerate(data.overrides):
        tool = by_key.get(name_key(o.tool))
        if tool is None:
            raise InvalidReference(f"No object named {o.tool!r} in the plan's environment.",
                                   field=f"overrides.{i}.tool")
        affected = None
        if o.affordance in ("stack", "insert"):
            affected = by_key.get(name_key(o.affected)) if o.affected else None
            if affected is None or affected == tool:
                raise InvalidReference(f"{o.affordance} needs an affected object of the "
                                       "environment other than the tool.",
                                       field=f"overrides.{i}.affected")
        elif o.affected is not None:
            raise InvalidReference(f"{o.affordance} takes no affected object.",
                                   field=f"overrides.{i}.affected")
        predictions[(o.affordance, tool, affected)] = Prediction(
            o.affordance, tool, affected, o.certainty,
            f"forced to {o.certainty:g} by the request (trust override)", forced=True)


def task_of(session: Session, environment: Environment, data: PlanIn, *,
            layout: Layout | None = None, blocked: frozenset = frozenset()
            ) -> tuple[TrayTask, dict, list[Object], Object | None,
                       substitution.Substitutions | None]:
    objects = list(session.scalars(objects_of(environment)).all())
    tray, size = tray_of(objects, data.tray)
    objects = [o for o in objects if tray is None or o.id != tray.id]
    actor = get_node_by_name(session, Actor, data.actor, field="actor")
    unavailable = substitution.resolve(session, data.unavailable, objects)
    predictions, beliefs, _ = _predictions(session, objects, data.trust)
    _override(predictions, data, {o.name for o in objects})
    subs = (None if unavailable.empty else substitution.restrict(
        session, predictions, actor=actor, unavailable=unavailable, objects=objects,
        theta=data.theta, trust=data.trust))
    items = [item_of(spec_of(o.name, properties_of(o), o.attributes or {})) for o in objects]
    task = TrayTask(tuple(items), predictions, trust=data.trust, tray=size, slots=data.slots,
                    layout=layout or Layout(), blocked=blocked, partial=data.partial,
                    max_tower=data.max_tower, room=data.room)
    return task, beliefs, objects, tray, subs


def _plan_tray(task: TrayTask, engine: str, timeout: float):
    """:func:`planner.tray.plan_tray`; unified-planning loads with the first plan, not
    with the service."""
    from planner.tray import plan_tray

    return plan_tray(task, engine=engine, timeout=timeout)


def _explain_pairs(plan, beliefs: dict, objects: list[Object], session: Session,
                   trust: float) -> None:
    """Fill in the explanation of each pair prediction a step relies on."""
    universe = current_universe(session)
    index = {o.name: i for i, o in enumerate(objects)}
    codes = object_codes(universe, objects)
    for n, step in enumerate(plan.steps):
        if step.action not in ("stack", "insert") or not step.relies_on:
            continue
        p = step.relies_on[0]
        if p.forced:
            continue
        [(_, text)] = explain_pair_texts(beliefs[step.action], codes[[index[p.tool]]],
                                         codes[[index[p.affected]]], np.array([p.certainty]),
                                         threshold=trust)
        plan.steps[n] = replace(step, relies_on=(replace(p, explanation=text),))


def _result(plan, tray: Object | None, size: tuple[float, float]) -> dict:
    return {"validated": plan.validated, "seconds": round(plan.seconds, 4),
            "steps": [s.as_dict() for s in plan.steps], "handled": list(plan.handled),
            "already_on_tray": list(plan.already),
            "left_out": [o.as_dict() for o in plan.left_out],
            "slots": [[round(x, 4), round(y, 4)] for x, y in plan.slots],
            "reasons": plan.reasons,
            "tray": {"object": tray.name if tray else None, "size_m": list(size)}}


def _store(session: Session, environment: Environment, data: PlanIn, task: TrayTask,
           plan, tray: Object | None, subs: substitution.Substitutions | None, *,
           parent: Plan | None = None,
           extra: dict | None = None) -> Plan:
    result = _result(plan, tray, task.tray)
    substitution.annotate(result["steps"], subs, data.actor)
    row = Plan(environment=environment, parent_id=parent.id if parent else None,
               goal=data.goal, engine=data.planner, trust=data.trust, status=plan.status,
               request={**data.model_dump(mode="json"), **(extra or {})},
               result=result, domain_pddl=plan.domain_pddl,
               problem_pddl=plan.problem_pddl)
    session.add(row)
    session.flush()
    emit(session, "plan.created", plan=row.id, environment=environment.name,
         status=plan.status, steps=len(plan.steps), parent=row.parent_id)
    return row


def create_plan(*, session: Session, data: PlanIn) -> Plan:
    """Plan the goal for the environment's objects from the current beliefs; commits."""
    environment = get_node_by_name(session, Environment, data.environment, field="environment")
    task, beliefs, objects, tray, subs = task_of(session, environment, data)
    plan = _plan_tray(task, data.planner, data.timeout_seconds)
    _explain_pairs(plan, beliefs, objects, session, data.trust)
    row = _store(session, environment, data, task, plan, tray, subs)
    session.commit()
    return row


def replan(*, session: Session, parent: Plan, layout: Layout, blocked: frozenset) -> Plan:
    """A new plan for ``parent``'s request from the observed ``layout``, with the current
    beliefs and the actions the affordance table filters out; flushed, not committed."""
    data = PlanIn.model_validate({k: v for k, v in parent.request.items()
                                  if k in PlanIn.model_fields})
    task, beliefs, objects, tray, subs = task_of(session, parent.environment, data,
                                                 layout=layout, blocked=blocked)
    plan = _plan_tray(task, data.planner, data.timeout_seconds)
    _explain_pairs(plan, beliefs, objects, session, data.trust)
    extra = {"layout": {"on_tray": list(layout.on_tray), "stacked": dict(layout.stacked),
                        "inside": dict(layout.inside), "away": list(layout.away),
                        "positions": {n: list(p) for n, p in layout.positions.items()}},
             "blocked": [list(b) for b in sorted(blocked, key=str)]}
    return _store(session, parent.environment, data, task, plan, tray, subs, parent=parent,
                  extra=extra)


def list_plans(*, session: Session, environment: str | None, limit: int, offset: int
               ) -> Page[PlanRead]:
    """Plans, newest first (replans included: ``parent_id`` names the plan replaced)."""
    stmt = select(Plan).order_by(Plan.id.desc())
    if environment is not None:
        env = get_node_by_name(session, Environment, environment, field="environment")
        stmt = stmt.where(Plan.environment_id == env.id)
    rows, total = page(session, stmt, limit=limit, offset=offset)
    return Page(items=[plan_read(p) for p in rows], total=total, limit=limit, offset=offset)


def plan_read(plan: Plan) -> PlanRead:
    r = plan.result
    return PlanRead(id=plan.id, environment=plan.environment.name, goal=plan.goal,
                    planner=plan.engine, trust=plan.trust, status=plan.status,
                    validated=r["validated"], seconds=r["seconds"], steps=r["steps"],
                    handled=r["handled"], already_on_tray=r["already_on_tray"],
                    left_out=r["left_out"], slots=r["slots"], reasons=r["reasons"],
                    tray=r["tray"], parent_id=plan.parent_id,
                    execution_status=plan.execution_status, trace=plan.trace,
                    pddl=f"/plans/{plan.id}/pddl", created_at=plan.created_at)
