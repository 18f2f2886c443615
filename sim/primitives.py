"""The four primitives as motions of the PR2's right arm, and their outcome as perceived.

Each attempt builds a fresh scene (the tool at ``TOOL_XY``, the affected object or the
place target at ``TARGET_XY``), records the stream the perception pipeline reads and
decides success from it alone:

- carry: grasp, lift 15 cm, move 30 cm, hold 1 s; succeeds iff perceived as a carry
  (still in the gripper, lifted and carried);
- place: carry to the target, lower, release; succeeds iff perceived as a place, upright,
  and settled within ``PLACE_TOLERANCE`` of the target after 1 s;
- stack: place the tool on top of the affected object; succeeds iff perceived as a stack
  on it 2 s after the release, touching it and not the table;
- insert: release the tool above the affected object's opening; succeeds iff perceived
  as an insert into it, touching it and not the table (a tool that fell beside a ball
  can sit inside the ball's bounding box).

Grasps come from the approach's geometry: the gripper points down and closes across the
object's narrower horizontal side, the tool frame 2.5 cm below the top (at least 1.5 cm
above the table: the fingertips reach 6 mm below it). The descent stops if anything but
the pads' inner faces touches the object.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pybullet as pb

from learning.errors import InvalidParameter, UnknownAffordance
from learning.perception import (
    ACTIONS,
    SINGLE_OBJECT_ACTIONS,
    Segment,
    Stream,
    Thresholds,
    segment,
)
from sim.bodies import BodySpec
from sim.robot import DOWN
from sim.scene import TABLE_TOP, Scene

__all__ = ["Attempt", "attempt", "TOOL_XY", "TARGET_XY", "PLACE_TOLERANCE", "AFFORDANCES"]

TOOL_XY = (0.62, -0.22)
TARGET_XY = (0.62, 0.08)
PLACE_TOLERANCE = 0.05
LIFT = 0.15
#: How far the held object's bottom clears the tallest object on the way to the target (m).
CLEARANCE = 0.04
AFFORDANCES = ACTIONS
PERCEPTION = Thresholds()


@dataclass
class Attempt:
    affordance: str
    tool: str
    affected: str | None
    success: bool
    reason: str
    segments: list[Segment]
    stream: Stream
    effects: dict = field(default_factory=dict)
    before_png: bytes | None = None
    after_png: bytes | None = None
    wall_seconds: float = 0.0
    sim_seconds: float = 0.0


def _orientation(spec: BodySpec):
    """Down, closing across the narrower horizontal side (DOWN closes along world y)."""
    if spec.dimensions[1] <= spec.dimensions[0]:
        return DOWN
    turn = pb.getQuaternionFromEuler([0, 0, math.pi / 2])
    return pb.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], DOWN)[1]


def _grasp_and_lift(scene: Scene, name: str, clearance: float) -> tuple[bool, float, object]:
    """Approach from above, descend, close, lift by ``LIFT`` and at least until the held
    object's bottom is at ``clearance``; (grasped, tool frame height above the object's
    bottom at the grasp, orientation)."""
    robot, spec = scene.robot, scene.specs[name]
    position, _ = scene.pose(name)
    orientation = _orientation(spec)
    top = scene.top(name)
    z = max(top - 0.025, TABLE_TOP + 0.015)
    robot.move([position[0], position[1], top + 0.12], orientation, 0.8, joint_space=True)
    robot.move([position[0], position[1], z], orientation, 0.5, guard=scene.bodies[name])
    grasped = robot.close(scene.bodies[name])
    held_z = robot.tool_pose()[0][2]
    offset = held_z - scene.bottom(name)
    robot.move([position[0], position[1], max(held_z + LIFT, clearance + offset)], orientation,
               0.5)
    return grasped, offset, orientation


def _lower_and_release(scene: Scene, name: str, xy, surface: float, offset: float,
                       orientation, drop: float, settle: float) -> None:
    """Bring the held object above ``xy`` with its bottom ``drop`` above ``surface``,
    open, retreat and wait ``settle`` seconds. Where the object's bottom is below the
    hand is seen again above the target (it may have slid or tilted in the grasp since)."""
    robot = scene.robot
    now, _ = robot.tool_pose()
    robot.move([xy[0], xy[1], now[2]], orientation, 0.8, joint_space=True)
    if robot.grip_force() > 1.0:
        offset = robot.tool_pose()[0][2] - scene.bottom(name)
    robot.move([xy[0], xy[1], surface + drop + offset], orientation, 0.4)
    robot.release()
    for _ in range(36):
        scene.step()
    robot.move([xy[0], xy[1], surface + drop + offset + 0.12], orientation, 0.3)
    scene.settle(settle)


def attempt(affordance: str, tool: BodySpec, affected: BodySpec | None = None, *,
            seed: int = 0, noise: float = 0.0, snapshots: bool = False) -> Attempt:
    """Try ``affordance`` with ``tool`` (and ``affected``) on a fresh scene.

    ``noise``: uniform pose noise (m) of the objects' start positions, from ``seed``.
    """
    if affordance not in AFFORDANCES:
        raise UnknownAffordance(f"unknown affordance {affordance!r}", field="affordance")
    if (affected is None) != (affordance in SINGLE_OBJECT_ACTIONS):
        raise InvalidParameter(
            f"{affordance} takes {'no' if affected is None else 'an'} affected object",
            field="affected")
    started = time.perf_counter()
    with Scene(seed=seed) as scene:
        scene.add(tool, TOOL_XY, noise=noise)
        if affected is not None:
            scene.add(affected, TARGET_XY, noise=noise)
        scene.settle(0.2)
        before = scene.snapshot() if snapshots else None
        start_positions = {n: scene.pose(n)[0] for n in scene.bodies}
        scene.start_recording()
        tallest = max(scene.top(n) for n in scene.bodies)
        grasped, offset, orientation = _grasp_and_lift(scene, tool.name, tallest + CLEARANCE)
        if affordance == "carry":
            now, _ = scene.robot.tool_pose()
            scene.robot.move([now[0], now[1] + 0.30, now[2]], orientation, 0.8)
            scene.settle(1.0)
        elif affordance == "place":
            _lower_and_release(scene, tool.name, TARGET_XY, TABLE_TOP, offset, orientation,
                               0.01, 1.0)
        else:
            assert affected is not None
            target = scene.pose(affected.name)[0]
            drop = 0.01 if affordance == "stack" else 0.02
            _lower_and_release(scene, tool.name, target[:2], scene.top(affected.name), offset,
                               orientation, drop, 2.0)
        stream = scene.stream()
        after = scene.snapshot() if snapshots else None
        final = {n: scene.pose(n) for n in scene.bodies}
        contacts = scene.contacts()
        sim_seconds = scene.t
    segments = segment(stream, PERCEPTION)
    success, reason = _judge(affordance, tool.name, affected.name if affected else None,
                             segments, final, contacts)
    effects = {
        "grasped": grasped,
        "displacement_m": {n: round(float(np.linalg.norm(final[n][0] - start_positions[n])), 4)
                           for n in final},
        "final_poses": {n: [round(float(v), 4) for v in (*final[n][0], *final[n][1])]
                        for n in final},
        "contacts": contacts,
        "perceived": [{"action": s.action, "tool": s.tool, "affected": s.affected,
                       "start": round(s.start, 3), "end": round(s.end, 3)} for s in segments],
    }
    return Attempt(affordance, tool.name, affected.name if affected else None, success, reason,
                   segments, stream, effects, before, after, time.perf_counter() - started,
                   sim_seconds)


def _judge(affordance: str, tool: str, affected: str | None, segments: list[Segment],
           final, contacts: list[list[str]]) -> tuple[bool, str]:
    mine = [s for s in segments if s.tool == tool]
    if not mine:
        return False, "the tool never moved with the gripper"
    last = mine[-1]
    if last.action != affordance:
        why = last.evidence.get("failed") if last.evidence else None
        return False, f"perceived {last.action or 'no action'}" + (f" ({why})" if why else "")
    if affected is not None and last.affected != affected:
        return False, f"perceived {affordance} with {last.affected}, not {affected}"
    if affordance == "place":
        miss = float(np.linalg.norm(final[tool][0][:2] - np.array(TARGET_XY)))
        if miss > PLACE_TOLERANCE:
            return False, f"settled {miss:.3f} m from the target"
    if affected is not None:
        # Perception reads bounding boxes: a tool that fell beside a ball can sit inside the
        # ball's box, under its bulge. Resting on or in the affected object means touching
        # it and nothing below it.
        touching = {b for pair in contacts if tool in pair for b in pair if b != tool}
        if affected not in touching:
            return False, f"perceived {affordance} but not touching {affected}"
        below = sorted(touching & {"table", "floor"})
        if below:
            return False, f"perceived {affordance} but touching the {below[0]}"
    return True, f"perceived {affordance}"
