"""Placement maps of an environment's surfaces and approach densities of its objects
(paper 004), from the simulated scene and the stored evidence.

A surface is named ``<environment>.<surface>``: the environment by name or id, the
surface ``table`` or ``tray`` (:mod:`sim.surfaces` gives their frames). Its layout is the
*current simulated scene*: the final poses of the environment's most recently executed
plan (``source`` says which), else the scene as a plan's execution would lay it out
(every object within reach where the rows have room); the last few scenes are kept by
what they are built of (:data:`SCENES`). Past placements are the stored
successful place actions of the environment whose effects say where on which surface the
object came to rest (``surface``, ``placed_at``: the simulated executor records both);
approaches are the stored successful actions whose effects say which way the hand came
(``approach``), grouped by the tool's shape.
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
from collections import OrderedDict
from contextlib import contextmanager
from typing import Any

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from graph.errors import InvalidReference, NodeNotFound
from graph.models import Action, Affordance, Environment, Object, Plan
from graph.names import name_key
from graph.repositories.objects import objects_of, properties_of
from learning.grasp_density import ApproachDensity, fit
from learning.placement import FINE, choose, valid_rate

__all__ = ["SURFACES", "list_surfaces", "place_density", "grasp_density", "past_placements",
           "approach_densities", "shape_of"]

SURFACES = ("table", "tray")
#: The most samples one grasp-density answer draws.
MAX_SAMPLES = 1000


def shape_of(obj: Object) -> str:
    from sim.bodies import spec_of

    return spec_of(obj.name, properties_of(obj), obj.attributes or {}).shape


def _environment(session: Session, ref: str) -> Environment:
    row = session.get(Environment, int(ref)) if ref.isdigit() else session.scalars(
        select(Environment).where(Environment.name_key == name_key(ref))).first()
    if row is None:
        raise NodeNotFound(f"No environment {ref!r}.", field="surface_id")
    return row


def parse_surface_id(session: Session, surface_id: str) -> tuple[Environment, str]:
    environment, _, surface = surface_id.rpartition(".")
    if not environment or surface not in SURFACES:
        raise NodeNotFound(
            f"No surface {surface_id!r}: a surface is <environment>.<{'|'.join(SURFACES)}>.",
            field="surface_id")
    return _environment(session, environment), surface


def _successes(session: Session, environment_id: int | None, affordance: str | None = None):
    query = select(Action).where(Action.success.is_(True))
    if environment_id is not None:
        query = query.where(Action.environment_id == environment_id)
    if affordance is not None:
        query = query.join(Affordance, Action.affordance_id == Affordance.id).where(
            Affordance.name_key == name_key(affordance))
    return session.scalars(query.order_by(Action.id)).all()


def _numbers(value: Any, count: int) -> bool:
    """``value`` is a list of ``count`` finite numbers."""
    return isinstance(value, list) and len(value) == count and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        for v in value)


def past_placements(session: Session, environment: Environment
                    ) -> dict[tuple[str, str], list[tuple[float, float]]]:
    """Where on each surface objects of each shape came to rest in successful places."""
    out: dict[tuple[str, str], list[tuple[float, float]]] = {}
    shapes: dict[int, str] = {}
    for action in _successes(session, environment.id, "place"):
        effects = action.effects or {}
        point, surface = effects.get("placed_at"), effects.get("surface")
        if surface not in SURFACES or not _numbers(point, 2):
            continue   # effects are free-form: what does not say a point is not one
        if action.tool_id not in shapes:
            shapes[action.tool_id] = shape_of(action.tool)
        out.setdefault((surface, shapes[action.tool_id]), []).append(
            (float(point[0]), float(point[1])))
    return out


def approach_densities(session: Session) -> dict[str, ApproachDensity]:
    """The von Mises–Fisher density of successful approaches per shape (every
    environment: a shape is grasped alike wherever it stands)."""
    by_shape: dict[str, list] = {}
    shapes: dict[int, str] = {}
    for action in _successes(session, None):
        approach = (action.effects or {}).get("approach")
        if not _numbers(approach, 3) or math.hypot(*approach) < 1e-9:
            continue
        if action.tool_id not in shapes:
            shapes[action.tool_id] = shape_of(action.tool)
        by_shape.setdefault(shapes[action.tool_id], []).append(approach)
    return {shape: fit(directions) for shape, directions in by_shape.items()}


def _latest_execution(session: Session, environment: Environment) -> Plan | None:
    return session.scalars(
        select(Plan).where(Plan.environment_id == environment.id,
                           Plan.execution_status.in_(("done", "failed", "cancelled")))
        .order_by(Plan.heartbeat_at.desc().nulls_last(), Plan.id.desc())).first()


class _Scenes:
    """The simulated scenes last answered from, by what they are built of, so a second
    question about the same scene (the dashboard's next object, the other surface) does
    not build and settle it again. A scene is used by one request at a time."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.entries: OrderedDict[str, dict] = OrderedDict()
        self.lock = threading.Lock()
        self.built = 0   # scenes built, for tests and the bench

    @contextmanager
    def use(self, key: str, build):
        with self.lock:
            entry = self.entries.get(key)
            if entry is not None:
                self.entries.move_to_end(key)
        if entry is None:
            table, source = build()
            entry = {"table": table, "source": source, "lock": threading.Lock(),
                     "closed": False}
            evicted = []
            with self.lock:
                self.built += 1
                self.entries[key] = entry
                while len(self.entries) > self.size:
                    evicted.append(self.entries.popitem(last=False)[1])
            for old in evicted:
                self._close(old)
        with entry["lock"]:
            if not entry["closed"]:
                yield entry["table"], entry["source"]
                return
        # Evicted between finding and using it: this request builds its own.
        table, source = build()
        try:
            yield table, source
        finally:
            table.close()

    def clear(self) -> None:
        with self.lock:
            entries, self.entries = list(self.entries.values()), OrderedDict()
        for entry in entries:
            self._close(entry)

    @staticmethod
    def _close(entry: dict) -> None:
        """Close a scene no longer kept, once no request uses it."""
        with entry["lock"]:
            entry["closed"] = True
            entry["table"].close()


#: A few scenes (each a PyBullet world with the PR2): an environment's table and tray
#: share one.
SCENES = _Scenes(size=3)


def _scene_key(session: Session, environment: Environment, plan: Plan | None) -> str:
    """What the scene is built of: the environment's objects as they are now and, for an
    executed plan, its final poses and the settings it was laid out with."""
    objects = [(o.id, o.name, sorted(properties_of(o).items()), o.attributes or {})
               for o in session.scalars(objects_of(environment)).all()]
    executed = None
    if plan is not None and (plan.trace or {}).get("poses"):
        executed = {"plan": plan.id, "poses": plan.trace["poses"],
                    "seed": plan.trace["settings"].get("seed", 0),
                    "handled": plan.result["handled"], "left_out": plan.result["left_out"],
                    "tray": plan.request.get("tray")}
    text = json.dumps([environment.id, objects, executed], sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _scene(session: Session, environment: Environment):
    """The environment's simulated scene now (a Tabletop, kept in :data:`SCENES`) and
    where its layout comes from."""
    plan = _latest_execution(session, environment)
    return SCENES.use(_scene_key(session, environment, plan),
                      lambda: _build_scene(session, environment, plan))


def _build_scene(session: Session, environment: Environment, plan: Plan | None):
    import pybullet as pb

    from app.services.plan_execution import tabletop_for_plan
    from app.services.plans import tray_of
    from sim.bodies import spec_of
    from sim.tabletop import Tabletop

    if plan is not None and (plan.trace or {}).get("poses"):
        table = tabletop_for_plan(session, plan, list(plan.result["handled"]),
                          int(plan.trace["settings"].get("seed", 0)))
        scene = table.scene
        for name, pose in plan.trace["poses"].items():
            if name in scene.bodies:
                pb.resetBasePositionAndOrientation(scene.bodies[name], pose[:3], pose[3:],
                                                   physicsClientId=scene.client)
        return table, {"source": "execution", "plan": plan.id}
    objects = list(session.scalars(objects_of(environment)).all())
    tray, _ = tray_of(objects, None)
    specs = [spec_of(o.name, properties_of(o), o.attributes or {}) for o in objects
             if tray is None or o.id != tray.id]
    tray_spec = spec_of(tray.name, properties_of(tray), tray.attributes or {}) if tray else None
    table = Tabletop(specs, tray_spec, reachable=[s.name for s in specs], snapshots=False)
    return table, {"source": "laid out", "plan": None}


def _grid_json(values: np.ndarray, digits: int) -> list[list[Any]]:
    return [[None if not np.isfinite(v) else round(float(v), digits) for v in row]
            for row in values]


def list_surfaces(*, session: Session, environment: Environment) -> list[dict]:
    from app.services.plans import tray_of
    from sim.surfaces import TABLE_SURFACE

    from sim.bodies import spec_of
    from sim.tabletop import default_tray

    objects = list(session.scalars(objects_of(environment)).all())
    tray, _ = tray_of(objects, None)
    spec = spec_of(tray.name, properties_of(tray), tray.attributes or {}) if tray else \
        default_tray()
    wall = max(spec.wall, 0.0)   # the inside, as the place density maps it
    size = sorted(spec.dimensions[:2], reverse=True)
    return [{"id": f"{environment.name}.table", "environment": environment.name,
             "surface": "table", "size_m": list(TABLE_SURFACE.size)},
            {"id": f"{environment.name}.tray", "environment": environment.name,
             "surface": "tray", "size_m": [round(v - 2 * wall, 4) for v in size],
             "object": tray.name if tray else None}]


def place_density(*, session: Session, surface_id: str, object_ref: str | None,
                  resolution: float) -> dict:
    """The surface's occupancy, signed distance field and, for an object, where it fits,
    the learned density over those points (or the heuristic's choice) and the point the
    executor would take."""
    from learning.placement import surface_map
    from sim.surfaces import footprints, frames, reach_of

    environment, name = parse_surface_id(session, surface_id)
    obj = None
    if object_ref is not None:
        query = select(Object).where(Object.environment_id == environment.id)
        query = query.where(Object.id == int(object_ref)) if object_ref.isdigit() else \
            query.where(Object.name_key == name_key(object_ref))
        obj = session.scalars(query).first()
        if obj is None:
            raise InvalidReference(f"{environment.name} has no object {object_ref!r}.",
                                   field="object")
    placements = past_placements(session, environment)
    with _scene(session, environment) as (table, source):
        surfaces = frames(table)
        if name not in surfaces:
            raise NodeNotFound(f"{environment.name} has no tray in its scene.",
                               field="surface_id")
        if obj is not None and table.tray is not None and obj.name == table.tray.name:
            raise InvalidReference(f"{obj.name} is the surface itself.", field="object")
        surface = surfaces[name]
        exclude = (obj.name,) if obj is not None else ()
        standing = footprints(table, surface, exclude)
        grid = surface_map(surface.size, standing, resolution)
        out: dict[str, Any] = {
            "id": f"{environment.name}.{name}", "environment": environment.name,
            "surface": name, "size_m": list(surface.size), "resolution_m": resolution,
            "rows": grid.shape[0], "columns": grid.shape[1],
            "frame": ("origin at the surface's centre; x along the world's y (the tray's "
                      "longer side), y along the world's x" if surface.swap else
                      "origin at the surface's centre; x, y along the world's"),
            **source,
            "objects": [{"name": f.name, "centre": [round(v, 4) for v in f.centre],
                         "half": [round(v, 4) for v in f.half], "round": f.round}
                        for f in standing],
            "occupancy": grid.valid.astype(int).tolist(),
            "sdf": _grid_json(grid.sdf, 4),
            "object": None, "shape": None, "placements": 0, "method": None, "point": None,
            "fits": None, "density": None, "model": None, "valid_rate": None}
        if obj is not None:
            spec = table.specs.get(obj.name) or table.scene.specs[obj.name]
            past = placements.get((name, spec.shape), [])
            reach = reach_of(spec, surface)
            here = table.scene.pose(obj.name)[0][:2]
            # Where the executor may put it: on the table within the arm's rows and away
            # from where it stands (Tabletop.free_spot); on the tray anywhere it fits.
            from sim.tabletop import REACH_BAND

            allowed = table.allowed(obj.name, surface, grid, away=table.PUT_DOWN_AWAY,
                                    band=REACH_BAND) if name == "table" else None
            chosen = choose(grid, reach, surface.to_frame(here), past, allowed=allowed)
            out.update({
                "object": obj.name, "shape": spec.shape, "placements": len(past),
                "method": chosen.method, "reach_m": [round(v, 4) for v in reach],
                "point": None if chosen.point is None else [round(v, 4) for v in chosen.point],
                "fits": chosen.mask.astype(int).tolist(),
                "density": None if chosen.density is None else _grid_json(chosen.density, 6),
                "model": None if chosen.model is None else chosen.model.as_dict(),
                "valid_rate": None if chosen.point is None else valid_rate(
                    [chosen.point], surface.size, standing, reach=reach,
                    resolution=max(resolution / FINE, 0.001))})
        return out


def grasp_density(*, session: Session, obj: Object, samples: int, seed: int) -> dict:
    """The approach density of the object's shape, with ``samples`` draws from it."""
    shape = shape_of(obj)
    density = approach_densities(session).get(shape)
    out: dict[str, Any] = {"object": obj.name, "object_id": obj.id, "shape": shape,
                           "grasps": 0, "mean_direction": None, "concentration": None,
                           "spread_deg_95": None, "samples": []}
    if density is not None:
        out.update(density.as_dict())
        drawn = density.sample(samples, np.random.default_rng(seed)) if samples else []
        out["samples"] = [[round(float(v), 5) for v in d] for d in drawn]
    return out
