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
  can sit inside the ball's bounding box), and the affected body is hollow (a tool resting
  on a lumpy solid such as a towel is inside its bounding box too).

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
from sim import limits
from sim.bodies import BodySpec
from sim.grasps import Grasp, aimed, candidates, no_grasp
from sim.judge import PLACE_TOLERANCE, judge
from sim.robot import DOWN, mirrored
from sim.scene import TABLE_TOP, Scene

__all__ = ["Attempt", "attempt", "take", "grasp_and_lift", "lower_and_release", "Hold", "TOOL_XY",
           "TARGET_XY", "PLACE_TOLERANCE", "AFFORDANCES", "CLEARANCE", "LIFT", "PERCEPTION"]

TOOL_XY = (0.62, -0.22)
TARGET_XY = (0.62, 0.08)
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


#: Joint seeds for IK, tried before random restarts: the hand pointing down above the
#: tool's place (solved once from the start posture), and the forearm rolled so the hand
#: points forward, level (side grasps).
DOWN_SEED = (-0.473, 0.184, -1.125, -1.269, 4.386, -1.929, -2.446)
SIDE_SEED = (-0.3, 0.8, -1.5, -1.2, 1.5, -0.6, 0.0)
#: Joint-space motions end this far above the pre-grasp; the rest is a straight line down,
#: so a change of posture never sweeps through the objects on the table.
ABOVE = 0.15
#: Lift this far, hold still and read the load before lifting on (m, s).
TEST_LIFT, TEST_HOLD = 0.03, 0.25
#: The lateral push a gripper gives what it lets go of: speed drawn uniformly from this
#: range (m/s) in a uniformly random horizontal direction (the fingers never part quite
#: evenly); seeded with the scene.
RELEASE_PUSH = (0.05, 0.10)
#: IK position error (m) above which a pose is out of the arm's reach.
REACH = 0.01


@dataclass
class Hold:
    """How a grasp went: ``failure`` is None while the object is held."""

    grasp: Grasp | None
    grasped: bool
    offset: float = 0.0        # tool frame height above the object's bottom at the grasp
    load_kg: float = 0.0
    failure: str | None = None


def _reach(robot, grasp: Grasp):
    """(arm joints, height) of a point ``height`` above the pre-grasp from which the arm
    reaches the pre-grasp and the grasp in straight lines, or None."""
    seeds = (SIDE_SEED, DOWN_SEED) if grasp.kind == "side" else (DOWN_SEED, SIDE_SEED)
    if robot.side == "l":
        seeds = tuple(mirrored(seed) for seed in seeds)
    pre = grasp.pre()
    for lift in (ABOVE, 0.0):   # from above the pre-grasp, or from it where that is too high
        above = (pre[0], pre[1], pre[2] + lift)
        q, error = robot.solve(above, grasp.orientation, seeds)
        if error > REACH:
            continue
        q_pre, error = robot.solve(pre, grasp.orientation, (q,), restarts=0)
        if error < REACH and robot.ik(grasp.position, grasp.orientation, 300,
                                      seed=q_pre)[1] < REACH:
            return q, lift
    return None


def take(scene: Scene, name: str, approaches=None) -> Hold:
    """Choose a grasp (:mod:`sim.grasps`), approach and close on the object where it
    stands; ``failure`` says why there is no grasp to try. ``approaches`` (directions, in
    order: draws from a learned approach density) are tried first, each as
    :func:`sim.grasps.aimed` turns the first candidate; the first the arm reaches is used,
    and the geometric candidates only when it reaches none."""
    robot, spec, body = scene.robot, scene.specs[name], scene.bodies[name]
    position, _ = scene.pose(name)
    options = candidates(spec, position, TABLE_TOP)
    if not options:
        return Hold(None, False, failure=no_grasp(spec))
    if approaches is not None:
        steered = [aimed(spec, position, TABLE_TOP, a) for a in approaches]
        options = [g for g in steered if g is not None] + options
    grasp, seed, lift = None, None, ABOVE
    for option in options:
        found = _reach(robot, option)
        if found is not None:
            grasp, (seed, lift) = option, found
            break
    if grasp is None:
        return Hold(options[0], False, failure="unreachable")
    pre = grasp.pre()
    robot.move([pre[0], pre[1], pre[2] + lift], grasp.orientation, 0.8, joint_space=True,
               seed=seed)
    robot.move(pre, grasp.orientation, 0.4)
    robot.move(grasp.position, grasp.orientation, 0.5, guard=body)
    grasped = robot.close(body)
    held_z = robot.tool_pose()[0][2]
    return Hold(grasp, grasped, held_z - scene.bottom(name))


def grasp_and_lift(scene: Scene, name: str, clearance: float, approaches=None) -> Hold:
    """:func:`take` the object, lift a little and read the load (an object over the
    payload is put down again), then lift by ``LIFT`` and at least until the held object's
    bottom is at ``clearance``."""
    robot, body = scene.robot, scene.bodies[name]
    hold = take(scene, name, approaches)
    if hold.failure is not None:
        return hold
    grasp, offset = hold.grasp, hold.offset
    now = robot.tool_pose()[0]
    robot.move([now[0], now[1], now[2] + TEST_LIFT], grasp.orientation, 0.3)
    loads = []
    for _ in range(int(TEST_HOLD * 240)):
        scene.step()
        loads.append(robot.load(body))
    hold.load_kg = float(np.mean(loads)) / limits.GRAVITY
    if hold.load_kg > limits.PAYLOAD_KG:
        robot.move(now, grasp.orientation, 0.3)   # the arm cannot lift it: put it down
        robot.release()
        robot.move([now[0], now[1], now[2] + 0.10], grasp.orientation, 0.3)
        hold.failure = "too_heavy"
        return hold
    robot.move([now[0], now[1], max(now[2] + LIFT, clearance + offset)], grasp.orientation, 0.5)
    return hold


def _push(scene: Scene, name: str) -> None:
    """The push of the opening fingers (``RELEASE_PUSH``)."""
    speed = float(scene.rng.uniform(*RELEASE_PUSH))
    angle = float(scene.rng.uniform(0, 2 * math.pi))
    body = scene.bodies[name]
    linear, angular = pb.getBaseVelocity(body, physicsClientId=scene.client)
    pb.resetBaseVelocity(body, [linear[0] + speed * math.cos(angle),
                                linear[1] + speed * math.sin(angle), linear[2]], angular,
                         physicsClientId=scene.client)


def lower_and_release(scene: Scene, name: str, xy, surface: float, hold: Hold,
                       drop: float, settle: float) -> tuple[bool, np.ndarray]:
    """Bring the held object above ``xy`` with its bottom ``drop`` above ``surface``,
    open, retreat and wait ``settle`` seconds. Where the object's bottom is below the
    hand is seen again above the target (it may have slid or tilted in the grasp since)."""
    robot = scene.robot
    orientation = hold.grasp.orientation if hold.grasp else DOWN
    offset = hold.offset
    now, _ = robot.tool_pose()
    # The held object's centre, not the hand, goes over ``xy`` (a rim grasp holds it off
    # centre).
    shift = scene.pose(name)[0][:2] - now[:2]
    xy = (float(xy[0] - shift[0]), float(xy[1] - shift[1]))
    robot.move([xy[0], xy[1], now[2]], orientation, 1.0)   # a straight line: no swing
    if robot.grip_force() > 1.0:
        offset = robot.tool_pose()[0][2] - scene.bottom(name)
    robot.move([xy[0], xy[1], surface + drop + offset], orientation, 0.4)
    body = scene.bodies[name]
    held = any(c[3] in robot.pads for c in pb.getContactPoints(robot.id, body,
                                                                 physicsClientId=scene.client))
    at_release = scene.pose(name)[1]
    robot.release()
    parted = False
    for _ in range(36):
        scene.step()
        if not parted and not pb.getContactPoints(robot.id, body, physicsClientId=scene.client):
            _push(scene, name)   # the pads have let go
            parted = True
    back = hold.grasp.approach if hold.grasp else (0.0, 0.0, -1.0)
    here, _ = robot.tool_pose()
    robot.move([here[0] - 0.10 * back[0], here[1] - 0.10 * back[1],
                here[2] - 0.10 * back[2] + 0.04], orientation, 0.3)
    scene.settle(settle)
    return held, at_release


def attempt(affordance: str, tool: BodySpec, affected: BodySpec | None = None, *,
            seed: int = 0, noise: float = 0.0, snapshots: bool = False,
            approaches=None) -> Attempt:
    """Try ``affordance`` with ``tool`` (and ``affected``) on a fresh scene.

    ``noise``: uniform pose noise (m) of the objects' start positions, from ``seed``.
    ``approaches``: directions to grasp from, tried first (:func:`take`).
    """
    if affordance not in AFFORDANCES:
        raise UnknownAffordance(f"unknown affordance {affordance!r}", field="affordance")
    if (affected is None) != (affordance in SINGLE_OBJECT_ACTIONS):
        raise InvalidParameter(
            f"{affordance} takes {'no' if affected is None else 'an'} affected object",
            field="affected")
    started = time.perf_counter()
    refused = next((f"{spec.name}: {spec.unbuildable}" for spec in (tool, affected)
                    if spec is not None and spec.unbuildable), None)
    if refused is not None:
        # Nothing built, nothing tried: evidence about no model (NOT_ATTEMPTED).
        return Attempt(affordance, tool.name, affected.name if affected else None, False,
                       refused, [], Stream(()), {"failure": "not_attempted",
                                                 "grasped": False, "grasp": None,
                                                 "unbuildable": refused},
                       wall_seconds=time.perf_counter() - started)
    with Scene(seed=seed) as scene:
        scene.add(tool, TOOL_XY, noise=noise)
        if affected is not None:
            scene.add(affected, TARGET_XY, noise=noise)
        scene.settle(0.2)
        before = scene.snapshot() if snapshots else None
        start_positions = {n: scene.pose(n)[0] for n in scene.bodies}
        scene.start_recording()
        tallest = max(scene.top(n) for n in scene.bodies)
        hold = grasp_and_lift(scene, tool.name, tallest + CLEARANCE, approaches)
        released = None
        if hold.failure is not None:
            scene.settle(0.5)
        elif affordance == "carry":
            now, _ = scene.robot.tool_pose()
            scene.robot.move([now[0], now[1] + 0.30, now[2]], hold.grasp.orientation, 0.8)
            scene.settle(1.0)
        elif affordance == "place":
            released = lower_and_release(scene, tool.name, TARGET_XY, TABLE_TOP, hold, 0.01,
                                          1.0)
        else:
            assert affected is not None
            target = scene.pose(affected.name)[0]
            drop = 0.01 if affordance == "stack" else 0.02
            released = lower_and_release(scene, tool.name, target[:2],
                                          scene.top(affected.name), hold, drop, 2.0)
        stream = scene.stream()
        after = scene.snapshot() if snapshots else None
        final = {n: scene.pose(n) for n in scene.bodies}
        contacts = scene.contacts()
        sim_seconds = scene.t
    segments = segment(stream, PERCEPTION)
    success, reason, failure = judge(affordance, tool.name, affected.name if affected else None,
                                     segments, final, contacts, TARGET_XY,
                                     hold_failure=hold.failure, grasped=hold.grasped,
                                     released=released,
                                     hollow=affected is None or affected.depth > 0)
    effects = {
        "grasped": hold.grasped,
        "grasp": hold.grasp.kind if hold.grasp else None,
        "approach": [round(v, 5) for v in hold.grasp.approach] if hold.grasp else None,
        "load_kg": round(hold.load_kg, 3),
        "failure": failure,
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
