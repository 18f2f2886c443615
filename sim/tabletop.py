"""A persistent scene for plans: an environment's objects laid out on the table, the tray
at its place, and the state carried from step to step.

Layout (world frame, metres, as :mod:`sim.scene`): the table's top spans y −0.75 to 0.75
from x 0.45 on. The tray lies in the middle of the front edge, its longer side along y,
centred at ``TRAY_XY``. The objects the plan handles stand in a row at x = ``ROW_X`` on
both sides of it, ``GAP`` apart and ``GAP`` from the tray (room for the open fingers),
taken in the order given while they fit, the shortest on the tray's −y side and the rest
on its +y side, the heights rising with y (the right arm's forearm comes down on the −y
side of what the hand takes or where it puts it); then in a second row (objects
at most ``ROW_DEPTH`` deep) from both ends of the table, never behind the tray nor behind
a front-row object deeper than the rows; the others stand in a back row out of the arm's
reach (scenery). When the rows cannot hold them all, those too deep for the second row
go first, if fewer are then left over. Positions are seeded: ``noise`` shifts each object
uniformly. ``spare`` objects (what a replan may take up) are laid out after the
``reachable`` ones, where the rows still have room.

The PR2 drives along the table (:meth:`sim.robot.PR2.move_base`) so that every grasp and
every release happens where the single-attempt primitives perform them (the object at
``TOOL_XY`` and the target at ``TARGET_XY`` relative to the base): a step is the same
motion the calibration measured, in a scene that keeps what earlier steps did; where
something taller than the calibrated carrying height stands between the held object and
its target, the object travels above it (by the calibration's ``CLEARANCE``) and comes
down over the target to that height before the measured release. Each step
is recorded and judged by the perception pipeline and :func:`sim.judge.judge`, never by
labels; the layout for replanning is read back from the bodies' poses and contacts.

Two simplifications, both stated where they are made: the tray is a fixture (static), and
while the base drives the arm does not collide with the objects it travels above.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pybullet as pb

from learning.grasp_density import ApproachDensity
from learning.perception import segment
from learning.placement import choose
from sim.bodies import BodySpec, build
from sim.judge import judge
from sim.primitives import (
    CLEARANCE,
    LIFT,
    PERCEPTION,
    TARGET_XY,
    TOOL_XY,
    grasp_and_lift,
    lower_and_release,
)
from sim.scene import TABLE_TOP, Scene
from sim.grasps import hand_footprint
from sim.surfaces import footprints, frames, map_of, reach_of

__all__ = ["Tabletop", "StepOutcome", "TRAY_XY", "ROW_X", "default_tray", "tray_frame"]

TRAY_XY = (0.64, 0.0)
ROW_X = 0.62
#: The second row, behind the first (the base comes closer to the table to reach it).
ROW2_X = 0.76
#: Objects deeper than this (m) along x stand only in the first row or at the back.
ROW_DEPTH = 0.10
BACK_X = 1.05
GAP = 0.08
TABLE_Y = (-0.74, 0.74)
#: Below this height (m) an object has left the table.
FALLEN = TABLE_TOP - 0.05
#: Height (m) above the tallest object at which the hand travels while the base drives.
SAFE = 0.06
#: Speed (m/s) at which the hand rises to that height.
RAISE = 0.15
#: Half the width (m) of the PR2's hand and wrist around a held object, for what its way
#: to the target must clear.
HAND_HALF_WIDTH = 0.05
#: How far (m) a resting object's bottom may be from its support's top (or inside it).
REST = 0.015
#: The world x (m) where the arm puts things down on the table: the two rows.
REACH_BAND = (ROW_X - 0.03, ROW2_X + 0.03)
#: Approach directions drawn from a shape's density for one grasp (tried in order).
APPROACH_DRAWS = 8


def tray_frame(reach: Sequence[float]) -> tuple[float, float, float, float]:
    """A reach (−x, +x, −y, +y from a centre, world) in the tray's frame: the tray lies with
    its longer side along the world's y (:meth:`Tabletop.slot_world`)."""
    return (float(reach[2]), float(reach[3]), float(reach[0]), float(reach[1]))


def _free_spans(span: tuple[float, float], blocked: Sequence[tuple[float, float]]
                ) -> list[tuple[float, float]]:
    """What of ``span`` the ``blocked`` intervals leave free, in order."""
    free, low = [], span[0]
    for a, b in sorted(blocked):
        if a > low:
            free.append((low, min(a, span[1])))
        low = max(low, b)
    if low < span[1]:
        free.append((low, span[1]))
    return [(a, b) for a, b in free if b > a]


def default_tray(name: str = "Tray") -> BodySpec:
    """A 45 × 32 × 3 cm plastic tray (breakfast's), for environments without one."""
    return BodySpec(name=name, dimensions=(0.45, 0.32, 0.03), mass=0.7, shape="cuboid",
                    depth=0.006, wall=0.002, friction=0.4, contact=None,
                    rgba=(0.05, 0.05, 0.05, 1.0))


@dataclass
class StepOutcome:
    """One executed manoeuvre (pick, carry and its release) and what it did."""

    action: str
    tool: str
    affected: str | None
    success: bool
    reason: str
    failure: str | None
    effects: dict = field(default_factory=dict)
    before_png: bytes | None = None
    after_png: bytes | None = None
    wall_seconds: float = 0.0


class Tabletop:
    def __init__(self, objects: Sequence[BodySpec], tray: BodySpec | None = None, *,
                 reachable: Sequence[str] = (), spare: Sequence[str] = (), seed: int = 0,
                 noise: float = 0.0, snapshots: bool = True, with_tray: bool = True,
                 placements: Mapping[tuple[str, str], Sequence[Sequence[float]]] | None = None,
                 approaches: Mapping[str, ApproachDensity] | None = None) -> None:
        """``placements``: past successful placements (surface frame) by (surface, shape),
        from which :meth:`place_point` learns where to put an object down;
        ``approaches``: approach densities by shape, from which the grasps are drawn."""
        self.scene = Scene(seed=seed)
        self.placements = {k: [tuple(p) for p in v] for k, v in (placements or {}).items()}
        self.approaches = dict(approaches or {})
        self.snapshots = snapshots
        self.tray = (tray or default_tray()) if with_tray else None
        self.specs = {s.name: s for s in objects}
        self.tray_half = (0.0, 0.0)
        if self.tray is not None:
            self._place_tray()
        self._lay_out(objects, set(reachable), list(spare), noise)
        self.scene.settle(0.3)

    def close(self) -> None:
        self.scene.close()

    def __enter__(self) -> "Tabletop":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- layout ------------------------------------------------------------------------

    def _place_tray(self) -> None:
        scene, tray = self.scene, self.tray
        position = (*TRAY_XY, TABLE_TOP + tray.dimensions[2] / 2 + 0.001)
        # A fixture (mass 0: static): the arm's stiff position control pushing into a
        # failed tower would otherwise shove the tray, and all it holds, off the table.
        body = build(replace(tray, mass=0.0), position, scene.client, yaw=math.pi / 2)
        scene.bodies[tray.name], scene.specs[tray.name] = body, tray
        # Its longer side lies along y: the tray frame's x is the world's y.
        self.tray_half = (tray.dimensions[1] / 2, tray.dimensions[0] / 2)

    def _lay_out(self, objects: Sequence[BodySpec], reachable: set[str], spare: list[str],
                 noise: float) -> None:
        rng = self.scene.rng
        by_name = {s.name: s for s in objects}
        front = [s for s in objects if s.name in reachable]
        front += [by_name[n] for n in dict.fromkeys(spare) if n in by_name and n not in reachable]
        placed, over = self._rows(front)
        if over:
            # Those the second row has no depth for first (a reachable object sent to the
            # back row is reached for across the tray), the order kept otherwise.
            deep_first = sorted(front, key=lambda s: s.dimensions[0] <= ROW_DEPTH)
            again = self._rows(deep_first)
            if len(again[1]) < len(over):
                placed, over = again
        self.positions: dict[str, tuple[float, float]] = {}
        for spec, xy in placed:
            self._add(spec, xy, noise, rng)
        back = TABLE_Y[0]
        laid = {s.name for s in front}
        for spec in [s for s in objects if s.name not in laid] + over:
            width = spec.dimensions[1]
            y, back = back + width / 2, back + width + GAP / 2
            self._add(spec, (BACK_X + spec.dimensions[0] / 2, min(y, TABLE_Y[1])), 0.0, rng)

    def _rows(self, front: Sequence[BodySpec]) -> tuple[list, list[BodySpec]]:
        """Places in the front rows for ``front`` in this order, and those left over.

        Each object stands ``GAP`` from its neighbours and from the tray (the open fingers
        reach past the object's sides). The front row holds the shortest on the tray's −y
        side and the rest on its +y side, the heights rising with y; the second row takes
        objects at most ``ROW_DEPTH`` deep, from both ends of the table, never behind the
        tray (out of reach past it) nor behind a front-row object deeper than
        ``ROW_DEPTH`` (it reaches back into the second row)."""
        beside_tray = GAP if self.tray is not None else GAP / 2
        start_left = TRAY_XY[1] - self.tray_half[1] - beside_tray    # cursor going −y
        start_right = TRAY_XY[1] + self.tray_half[1] + beside_tray   # cursor going +y
        # The heights rise with y along the table: the right arm's forearm comes down on
        # the −y side of what the hand takes or where it puts it, and a much taller object
        # there stops it (the butter with the 30 cm cereal box 11 cm to its −y side was
        # missed; the box beside the tray's −y edge was swept over by a bowl placed there).
        # So the shortest go to the −y side, as many as it holds, the rest to the +y side;
        # an object joins the front row if they still all fit so.
        def holds(group, start, end) -> bool:
            return not group or sum(s.dimensions[1] for s in group) + GAP * (len(group) - 1) \
                <= abs(end - start)

        def split(members):
            rows = sorted(members, key=lambda s: s.dimensions[2])
            for k in range(len(rows), -1, -1):
                if holds(rows[:k], start_left, TABLE_Y[0]) and \
                        holds(rows[k:], start_right, TABLE_Y[1]):
                    return {-1: rows[:k][::-1], 1: rows[k:]}
            return None

        members: list[BodySpec] = []
        sides: dict[int, list[BodySpec]] = {-1: [], 1: []}
        deferred = []
        for spec in front:
            trial = split([*members, spec])
            if trial is None:
                deferred.append(spec)
            else:
                members.append(spec)
                sides = trial
        placed = []
        for side, start in ((-1, start_left), (1, start_right)):
            cursor = start
            for spec in sides[side]:
                width = spec.dimensions[1]
                placed.append((spec, (ROW_X, cursor + side * width / 2)))
                cursor += side * (width + GAP)
        # The spans of y the second row may use: the table's ends, short of the tray and
        # of the front row's objects deeper than the rows are laid out for (they reach back
        # within GAP / 2 of the second row).
        near = ROW2_X - ROW_DEPTH / 2 - GAP / 2
        blocked = [(y - s.dimensions[1] / 2 - GAP, y + s.dimensions[1] / 2 + GAP)
                   for s, (x, y) in placed if x + s.dimensions[0] / 2 > near]
        if self.tray is not None:
            blocked.append((TRAY_XY[1] - self.tray_half[1] - GAP / 2,
                            TRAY_XY[1] + self.tray_half[1] + GAP / 2))
        free = _free_spans((TABLE_Y[0] + GAP / 2, TABLE_Y[1] - GAP / 2), blocked)
        over = []
        for spec in deferred:
            width = spec.dimensions[1]
            if spec.dimensions[0] > ROW_DEPTH:
                over.append(spec)
                continue
            # From the ends of the table inwards: the outermost span with room.
            fits = [i for i, (low, high) in enumerate(free) if high - low >= width]
            if not fits:
                over.append(spec)
                continue
            i = min(fits, key=lambda i: min(free[i][0] - TABLE_Y[0], TABLE_Y[1] - free[i][1]))
            low, high = free[i]
            if low - TABLE_Y[0] <= TABLE_Y[1] - high:
                y, free[i] = low + width / 2, (low + width + GAP, high)
            else:
                y, free[i] = high - width / 2, (low, high - width - GAP)
            placed.append((spec, (ROW2_X, y)))
        return placed, over

    def _add(self, spec: BodySpec, xy, noise: float, rng) -> None:
        x, y = (float(v) + float(rng.uniform(-noise, noise)) if noise else float(v) for v in xy)
        self.scene.add(spec, (x, y))
        self.positions[spec.name] = (x, y)

    def tray_point(self, world_xy: Sequence[float]) -> tuple[float, float]:
        """A point of the world in the tray frame (the inverse of :meth:`slot_world`)."""
        return (float(world_xy[1]) - TRAY_XY[1], float(world_xy[0]) - TRAY_XY[0])

    def slot_world(self, slot_xy: Sequence[float]) -> tuple[float, float]:
        """A point of the tray frame (x along its longer side) in the world."""
        return (TRAY_XY[0] + float(slot_xy[1]), TRAY_XY[1] + float(slot_xy[0]))

    # --- a step ------------------------------------------------------------------------

    def _drive_to(self, xy, relative, held: int | None = None) -> None:
        """Raise the hand above everything on the table, then drive so that ``xy`` is at
        ``relative`` to the base (the arm would sweep through the row otherwise)."""
        scene = self.scene
        robot = scene.robot
        hand, orientation = robot.tool_pose()
        # What the hand could sweep through: the front rows and the tray (the back row
        # stands beyond the hand's path).
        others = [n for n in scene.bodies
                  if scene.bodies[n] != held and scene.pose(n)[0][0] < BACK_X - 0.1]
        safe = max([scene.top(n) for n in others] or [TABLE_TOP]) + SAFE
        if held is not None:
            safe += hand[2] - scene.bottom(next(n for n, b in scene.bodies.items() if b == held))
        if hand[2] < safe:   # slowly: a rim grasp holds by friction alone
            robot.move([hand[0], hand[1], safe], orientation, max(0.5, (safe - hand[2]) / RAISE))
        robot.move_base((xy[0] - relative[0], xy[1] - relative[1]), held=held,
                        others=[b for b in scene.bodies.values() if b != held])

    def perform(self, action: str, tool: str, affected: str | None = None,
                slot_xy: Sequence[float] | None = None,
                table_xy: Sequence[float] | None = None) -> StepOutcome:
        """Pick ``tool``, carry it to the tray and place it at ``slot_xy`` (tray frame),
        or stack it on / insert it into ``affected`` (wherever it stands). A place
        succeeds when the object rests on the tray, upright (a ball may roll away from its
        slot's centre and still be on the tray: ``effects["slot_miss_m"]`` says how far).

        With ``table_xy`` a place puts it down on the table there instead, judged as the
        calibrated place (within ``PLACE_TOLERANCE``); ``carry`` lifts it, carries it 30 cm
        and holds it 1 s, as the calibrated carry, then puts it down on a free spot (after
        the judgement)."""
        scene = self.scene
        started = time.perf_counter()
        self.settle()
        gone = [n for n in (tool, affected) if n is not None and scene.bottom(n) < FALLEN]
        if gone:   # a plan made before it fell: nothing to reach for on the floor
            return StepOutcome(action, tool, affected, False,
                               f"{gone[0]} is no longer on the table", "unreachable",
                               {"executor": "sim", "failure": "unreachable", "grasped": False},
                               wall_seconds=time.perf_counter() - started)
        placement = None
        if action == "place" and table_xy is None:
            # Where on the tray, decided before the grasp (only the tool moves until the
            # release, and it is left out of the map): with no room, nothing is picked up.
            # A planned slot the open hand cannot clear any more is no room either:
            # releasing there anyway knocks over what stands beside it.
            tray_xy, placement = self._tray_target(tool, slot_xy, scene.pose(tool)[0])
            if placement["method"] == "no_room":
                return StepOutcome(action, tool, affected, False, "no room on the tray",
                                   "not_attempted", {"executor": "sim",
                                                     "failure": "not_attempted",
                                                "grasped": False, "placement": placement},
                                   wall_seconds=time.perf_counter() - started)
        before = scene.snapshot() if self.snapshots else None
        start_poses = {n: scene.pose(n) for n in scene.bodies}
        self._drive_to(scene.pose(tool)[0][:2], TOOL_XY)
        scene.start_recording()
        # The lift of the calibrated attempts; the hand rises further before the drive.
        hold = grasp_and_lift(scene, tool, TABLE_TOP, self._approaches(tool))
        released, target_xy = None, None
        if hold.failure is None and action == "carry":
            now, orientation = scene.robot.tool_pose()
            scene.robot.move([now[0], now[1] + 0.30, now[2]], orientation, 0.8)
            scene.settle(1.0)
        elif hold.failure is None:
            if action == "place" and table_xy is not None:
                target_xy, surface = (float(table_xy[0]), float(table_xy[1])), TABLE_TOP
            elif action == "place":
                target_xy = tray_xy
                surface = scene.top(self.tray.name) - self.tray.dimensions[2] * 0.2
            else:
                target_xy = tuple(scene.pose(affected)[0][:2])
                surface = scene.top(affected)
            self._drive_to(target_xy, TARGET_XY, held=scene.bodies[tool])
            # Down again, slowly, to the height the calibrated attempts carry at, so the
            # release is the motion they measured (not a fall from the travel height).
            # Where something taller stands along the way, the held object travels above
            # it (its bottom clearing it as the calibrated attempts clear the tallest
            # object of their scene) to over the target first, and comes down there.
            robot = scene.robot
            hand, orientation = robot.tool_pose()
            base = TABLE_TOP if table_xy is not None else scene.top(affected or self.tray.name)
            carry_z = max(TABLE_TOP + LIFT, base + CLEARANCE) + hold.offset
            along = self._along(scene.pose(tool)[0][:2], target_xy, tool)
            travel_z = max([carry_z] + [scene.top(n) + CLEARANCE + hold.offset for n in along])
            if hand[2] > travel_z:
                robot.move([hand[0], hand[1], travel_z], orientation,
                           max(0.5, (hand[2] - travel_z) / RAISE))
            if travel_z > carry_z + 1e-3:
                hand, _ = robot.tool_pose()
                shift = scene.pose(tool)[0][:2] - hand[:2]   # a rim grasp holds off centre
                over = (target_xy[0] - shift[0], target_xy[1] - shift[1])
                robot.move([over[0], over[1], hand[2]], orientation, 1.0)
                robot.move([over[0], over[1], carry_z], orientation,
                           max(0.5, (hand[2] - carry_z) / RAISE))
            drop = 0.01 if action in ("place", "stack") else 0.02
            released = lower_and_release(scene, tool, target_xy, surface, hold, drop,
                                         1.0 if action == "place" else 2.0)
        else:
            scene.settle(0.5)
        stream = scene.stream()
        scene.recording = False
        segments = segment(stream, PERCEPTION)
        final = {n: scene.pose(n) for n in scene.bodies}
        contacts = scene.contacts()
        if action in ("carry",) or (action == "place" and table_xy is not None):
            success, reason, failure = judge(
                action, tool, None, segments, final, contacts, target_xy or (0, 0),
                hold_failure=hold.failure, grasped=hold.grasped, released=released)
        else:
            onto = self.tray.name if action == "place" else affected
            success, reason, failure = self._judge(action, tool, onto, segments, final,
                                                   contacts, target_xy, hold, released)
        after = scene.snapshot() if self.snapshots else None
        effects = {
            "executor": "sim", "grasped": hold.grasped,
            "grasp": hold.grasp.kind if hold.grasp else None,
            "load_kg": round(hold.load_kg, 3), "failure": failure, "reason": reason,
            "displacement_m": {n: round(float(np.linalg.norm(final[n][0] - start_poses[n][0])), 4)
                               for n in final},
            "final_poses": {n: [round(float(v), 4) for v in (*final[n][0], *final[n][1])]
                            for n in final},
            "perceived": [{"action": s.action, "tool": s.tool, "affected": s.affected}
                          for s in segments]}
        if target_xy is not None:
            effects["slot_miss_m" if action == "place" else "target_miss_m"] = round(
                float(np.linalg.norm(final[tool][0][:2] - np.asarray(target_xy))), 4)
        if hold.grasp is not None:
            effects["approach"] = [round(float(v), 5) for v in hold.grasp.approach]
        if action == "place" and target_xy is not None:
            name = "table" if table_xy is not None else "tray"
            surf = frames(self)[name]
            effects["surface"] = name
            effects["placed_at"] = [round(v, 4) for v in surf.to_frame(final[tool][0][:2])]
            if placement is not None:
                effects["placement"] = placement
        if action == "carry" and hold.failure is None:
            self._put_back(tool, hold)
        return StepOutcome(action, tool, affected, success, reason, failure, effects, before,
                           after, time.perf_counter() - started)

    def _approaches(self, tool: str):
        """Approach directions for ``tool``'s grasp, drawn from its shape's density."""
        density = self.approaches.get(self.specs[tool].shape if tool in self.specs else
                                      self.scene.specs[tool].shape)
        return None if density is None else density.sample(APPROACH_DRAWS, self.scene.rng)

    def place_point(self, name: str, surface: str = "table", *, hand=None, away: float = 0.0,
                    band: tuple[float, float] | None = None, learned: bool = True
                    ) -> dict | None:
        """Where to put ``name`` down on ``surface`` now (:mod:`learning.placement`): the
        most likely point of the density learned from the past placements of its shape
        there, where it fits, else the point where it fits nearest ``hand`` (world xy;
        default: where it stands, which is where the hand takes it). ``away``: at least
        this far from where it stands; ``band``: the world x the arm reaches; ``learned``
        False: the heuristic alone. A dict with ``world`` and ``point`` (surface frame),
        ``method``, ``surface``; None: no room."""
        scene = self.scene
        surf, grid = map_of(self, surface, exclude=(name,))
        spec = self.specs.get(name) or scene.specs[name]
        here = scene.pose(name)[0][:2]
        allowed = self.allowed(name, surf, grid, away=away, band=band)
        hand_xy = surf.to_frame(here if hand is None else hand)
        past = self.placements.get((surface, spec.shape), ()) if learned else ()
        chosen = choose(grid, reach_of(spec, surf), hand_xy, past, allowed=allowed)
        if chosen.point is None:
            return None
        return {"surface": surface, "method": chosen.method,
                "point": [round(v, 4) for v in chosen.point],
                "world": [round(v, 4) for v in surf.to_world(chosen.point)],
                "placements": len(past)}

    def allowed(self, name: str, surf, grid, *, away: float = 0.0,
                band: tuple[float, float] | None = None) -> np.ndarray:
        """The cells of ``grid`` (surface ``surf``) at least ``away`` from where ``name``
        stands and, with ``band``, within that world x: where the arm may put it down."""
        here = self.scene.pose(name)[0][:2]
        x, y = grid.centres()
        wx, wy = (surf.centre[0] + y, surf.centre[1] + x) if surf.swap else \
            (surf.centre[0] + x, surf.centre[1] + y)
        mask = np.hypot(wx - here[0], wy - here[1]) >= away
        if band is not None:
            mask &= (wx >= band[0]) & (wx <= band[1])
        return mask

    def _tray_target(self, tool: str, slot_xy, start) -> tuple[tuple[float, float], dict]:
        """Where on the tray to release ``tool``: the planned slot while the object still
        fits there (its reach clear of what stands on the tray now), else the fitting point
        nearest the slot (the heuristic: the rest of the plan's packing stays where it
        was; a density's mode could be anywhere on the tray); without a slot, the point
        the placement density chooses (or the heuristic's, nearest where the object was
        taken)."""
        spec = self.specs.get(tool) or self.scene.specs[tool]
        if slot_xy is not None:
            # The plan's packing kept the slot on the tray with its margins; what can have
            # changed since is what stands there: the open hand's rectangle must clear the
            # footprints (their boxes) of everything on the tray now.
            surf = frames(self)["tray"]
            r = surf.reach(hand_footprint(spec))
            x, y = (float(v) for v in slot_xy)
            clear = all(x + r[1] <= f.centre[0] - f.half[0] or x - r[0] >= f.centre[0] + f.half[0]
                        or y + r[3] <= f.centre[1] - f.half[1]
                        or y - r[2] >= f.centre[1] + f.half[1]
                        for f in footprints(self, surf, (tool,)))
            if clear:
                return self.slot_world(slot_xy), {"surface": "tray", "method": "planned",
                                                  "point": [round(x, 4), round(y, 4)]}
        hand = self.slot_world(slot_xy) if slot_xy is not None else start[:2]
        chosen = self.place_point(tool, "tray", hand=hand, learned=slot_xy is None)
        if chosen is None:   # no room left: the step is refused (the slot is kept to say so)
            point = tuple(slot_xy) if slot_xy is not None else (0.0, 0.0)
            return self.slot_world(point), {"surface": "tray", "method": "no_room",
                                            "point": [round(float(v), 4) for v in point]}
        if slot_xy is not None:
            chosen["instead_of"] = [round(float(v), 4) for v in slot_xy]
        return tuple(chosen["world"]), chosen

    def _along(self, start, goal, held: str) -> list[str]:
        """The objects a held ``held`` would sweep through on a straight line from
        ``start`` to ``goal`` (its centre), the hand's width included: those whose
        footprint comes within half the held object's footprint plus ``HAND_HALF_WIDTH``
        of the line."""
        scene = self.scene
        reach = float(np.hypot(*scene.specs[held].dimensions[:2])) / 2 + HAND_HALF_WIDTH
        a, b = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        # Points along the segment (every few mm): the nearest of them to a footprint.
        points = a + np.linspace(0.0, 1.0, 41)[:, None] * (b - a)
        out = []
        for name, body in scene.bodies.items():
            if name == held:
                continue
            low, high = (np.array(v[:2]) for v in pb.getAABB(body, physicsClientId=scene.client))
            gap = np.maximum(np.maximum(low - points, points - high), 0.0)
            if float(np.min(np.hypot(gap[:, 0], gap[:, 1]))) < reach:
                out.append(name)
        return out

    def _judge(self, action, tool, onto, segments, final, contacts, target_xy, hold, released):
        hollow = onto is None or self.scene.specs[onto].depth > 0
        if action != "place":
            return judge(action, tool, onto, segments, final, contacts, target_xy or (0, 0),
                         hold_failure=hold.failure, grasped=hold.grasped, released=released,
                         hollow=hollow)
        # On the tray, perception sees the object resting on (or in) the tray: a stack or an
        # insert with the tray, judged as one; then it must have settled on its slot.
        mine = [s for s in segments if s.tool == tool]
        seen = mine[-1].action if mine and mine[-1].affected == onto else "stack"
        kind = seen if seen in ("stack", "insert") else "stack"
        success, reason, failure = judge(kind, tool, onto, segments, final, contacts,
                                         target_xy or (0, 0), hold_failure=hold.failure,
                                         grasped=hold.grasped, released=released,
                                         hollow=hollow)
        if failure == "fell_in":      # resting in the tray's shallow well is on the tray
            success, reason, failure = True, "perceived place in the tray", None
        if success:
            return True, "perceived place on the tray", None
        return success, reason, failure

    def _put_back(self, name: str, hold) -> None:
        """Put a carried object down on a free spot of the table (after a carry)."""
        scene = self.scene
        if not any(c[3] in scene.robot.pads for c in pb.getContactPoints(
                scene.robot.id, scene.bodies[name], physicsClientId=scene.client)):
            scene.robot.release()
            return
        spot = self.free_spot(name)
        if spot is None:
            scene.robot.release()
            return
        self._drive_to(spot, TARGET_XY, held=scene.bodies[name])
        lower_and_release(scene, name, spot, TABLE_TOP, hold, 0.01, 0.5)

    def free_spot(self, name: str, *, away: float | None = None) -> tuple[float, float] | None:
        """A point of the table within the arm's rows where ``name`` and the open hand
        releasing it stand clear of everything, at least ``away`` from where it is now:
        :meth:`place_point` on the table (learned or nearest the hand)."""
        away = self.PUT_DOWN_AWAY if away is None else away
        chosen = self.place_point(name, "table", away=away, band=REACH_BAND)
        return None if chosen is None else tuple(chosen["world"])

    #: How far from where it stands a put-down on the table goes (:meth:`free_spot`).
    PUT_DOWN_AWAY = 0.15

    def put_down(self, name: str) -> StepOutcome:
        """Take ``name`` from wherever it rests and put it down on a free spot of the
        table (a set-up move), judged as a place."""
        spot = self.free_spot(name)
        if spot is None:
            return StepOutcome("place", name, None, False, "no free spot on the table",
                               "not_attempted", {"executor": "sim",
                                                 "failure": "not_attempted"})
        return self.perform("place", name, table_xy=spot)

    # --- what the scene looks like -----------------------------------------------------

    def settle(self, limit: float = 3.0) -> None:
        """Let the scene come to rest (up to ``limit`` s): what an earlier step knocked
        over stops rolling before the next step is recorded."""
        scene = self.scene
        for _ in range(int(limit / 0.1)):
            moving = any(np.linalg.norm(pb.getBaseVelocity(b, physicsClientId=scene.client)[0])
                         > 0.01 for b in scene.bodies.values())
            if not moving:
                return
            scene.settle(0.1)

    def observe(self) -> dict:
        """Where the objects are now, for replanning: ``on_tray`` (resting on the tray
        itself), ``positions`` (where those stand, tray frame), ``stacked`` / ``inside``
        (object → what it rests on / in), ``away`` (fell off the table); the others stand
        on the table."""
        scene = self.scene
        tray = self.tray.name if self.tray is not None else None
        touching: dict[str, set[str]] = {}
        for a, b in scene.contacts():
            touching.setdefault(a, set()).add(b)
            touching.setdefault(b, set()).add(a)
        boxes = {n: pb.getAABB(scene.bodies[n], physicsClientId=scene.client) for n in scene.bodies}
        on_tray, stacked, inside, away = [], {}, {}, []
        for name in self.specs:
            low, high = boxes[name]
            if low[2] < FALLEN:
                away.append(name)
                continue
            centre = (np.asarray(low[:2]) + np.asarray(high[:2])) / 2
            supports = []
            for other in touching.get(name, ()):
                if other not in boxes or other == name:
                    continue
                olow, ohigh = boxes[other]
                if not (olow[0] <= centre[0] <= ohigh[0] and olow[1] <= centre[1] <= ohigh[1]):
                    continue
                if low[2] < olow[2] - REST:
                    continue   # it reaches below the other's bottom: the other rests on it
                if low[2] < ohigh[2] - REST and scene.specs[other].depth > 0:
                    supports.append(("inside", other, ohigh[2]))
                elif abs(low[2] - ohigh[2]) <= REST or low[2] >= olow[2] + REST:
                    supports.append(("on", other, ohigh[2]))
            if not supports:
                continue
            kind, other, _ = max(supports, key=lambda s: s[2])   # the highest support
            if other == tray:
                on_tray.append(name)
            elif kind == "inside":
                inside[name] = other
            else:
                stacked[name] = other
        positions = {}
        for name in on_tray:
            low, high = boxes[name]
            point = self.tray_point(((low[0] + high[0]) / 2, (low[1] + high[1]) / 2))
            positions[name] = [round(v, 4) for v in point]
        return {"on_tray": sorted(on_tray), "positions": positions, "stacked": stacked,
                "inside": inside, "away": sorted(away)}

    def snapshot(self) -> bytes:
        return self.scene.snapshot()

    def poses(self) -> dict[str, list[float]]:
        """Every body's position and orientation (x, y, z, qx, qy, qz, qw) now."""
        return {n: [round(float(v), 4) for v in (*p, *q)]
                for n, (p, q) in ((n, self.scene.pose(n)) for n in self.scene.bodies)}
