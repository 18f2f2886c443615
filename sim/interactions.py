"""Paper 000's actions as PR2 primitives, performed by actors of different embodiments,
and the effect detectors that measure what they did.

Actors (``EMBODIMENTS``; ``data/actors.json`` names who has which):

- ``pr2-right-arm``: the right arm with its gripper (the PR2, and the person who
  teleoperates it, ``human-teleop``, whose motions vary more: ``HUMAN_VARIATION``);
- ``pr2-left-arm-no-gripper``: the left arm used without its gripper, the fingers fixed
  wide open in the model, so it can only push.

Actions (the hand points down; in a pushing action its fingers are one behind the
other along the motion, and the leading finger's outer face pushes):

- ``push``: from behind the object, forward (+x) at constant velocity, gripper open;
- ``pull``: grasp the object (:func:`sim.primitives.take`), then draw it towards the robot
  (−x) at constant velocity, sliding on the table, and let go;
- ``move_aside``: grasp, lift 2 cm, move sideways (+y) at constant velocity, set down, let go;
- ``poke``: from behind, forward with constant acceleration from rest, no grasp;
- ``side_push``: from the object's side, sideways (+y) at constant velocity, no grasp.

Actions that grasp need a gripper; an actor without one is refused (``InvalidParameter``).

Effect detectors (``Interaction.effects``, all measured, none read from labels):

- ``displacement_m``: how far the object's base moved on the table (translation only);
  ``final_x``, ``final_y``, ``final_z``: where it ended;
- ``end_effector_x``, ``_y``, ``_z``: the tool frame at the end of the action's motion;
- ``mark_visible`` (with a mark): whether a red mark on the table under the object is seen
  by the head camera after the arm has withdrawn, rendered (TinyRenderer) from the wide
  stereo camera's position looking down at the workspace, as the PR2 tilts its head to
  look at a table; the mark counts as visible when at least ``VISIBLE_SHARE`` of the
  pixels it covers unoccluded (rendered before the object is put on it) show it
  (the renderer's segmentation mask).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pybullet as pb

from learning.errors import InvalidParameter
from sim.bodies import BodySpec
from sim.primitives import DOWN_SEED, REACH, take
from sim.robot import ARM_START, DOWN, mirrored
from sim.scene import TABLE_TOP, Scene

__all__ = ["ACTIONS", "GRASPING", "EMBODIMENTS", "Embodiment", "Interaction", "interact",
           "HUMAN_VARIATION", "VISIBLE_SHARE", "MARK_SIZE", "PERCEPTION_SD", "add_mark",
           "mark_pixels"]

ACTIONS = ("push", "pull", "move_aside", "poke", "side_push")
#: Actions that hold the object, and so need a gripper.
GRASPING = ("pull", "move_aside")
#: Share of the unoccluded mark's pixels that must show it for it to count as visible.
VISIBLE_SHARE = 0.5
#: The mark's side (m): a red square on the table, drawn only (no collision).
MARK_SIZE = 0.05
#: A teleoperator's motions vary: the distance scaled by 1 ± this (uniform, seeded), and
#: the hand placed by eye through the robot's camera, off by ``HUMAN_PLACEMENT_SD`` (m).
HUMAN_VARIATION = 0.15
HUMAN_PLACEMENT_SD = 0.015
#: Where the hand starts behind or beside the object (m from its side), and how high the
#: tool frame travels above the table in pushing actions (the fingertips reach 6 mm lower).
STANDOFF, PUSH_HEIGHT = 0.04, 0.03
#: Above the start point, the hand arrives in joint space, then goes straight down (m).
ABOVE = 0.12
#: The head camera's lens ahead of its optical frame, towards the table (m).
LENS = 0.1
#: How far off (m, standard deviation per axis) the robot sees an object's position: the
#: error of a tabletop segmentation from the head's stereo camera at about a metre.
PERCEPTION_SD = 0.01
#: The farthest the fingers reach ahead of the tool frame (m), where the hand first goes.
MAX_LEAD = 0.12
#: Seconds per metre of a constant-velocity action (0.1 m/s).
SECONDS_PER_M = 10.0


@dataclass(frozen=True)
class Embodiment:
    """Which arm acts and whether its gripper works."""

    side: str
    gripper: bool


EMBODIMENTS = {
    "pr2-right-arm": Embodiment("r", True),
    "pr2-left-arm-no-gripper": Embodiment("l", False),
}


@dataclass
class Interaction:
    actor: str
    action: str
    object: str
    effects: dict = field(default_factory=dict)
    failure: str | None = None
    snapshot: bytes | None = None


def _yawed(direction: Sequence[float]) -> tuple[float, ...]:
    """The hand pointing down, its fingers one behind the other along ``direction`` (x, y):
    the leading finger's outer face pushes. (Spread across the motion, the open fingers
    would take an object narrower than the 9 cm opening between them and wedge it.)"""
    yaw = math.atan2(direction[1], direction[0]) + math.pi / 2
    turn = pb.getQuaternionFromEuler([0, 0, yaw])
    return pb.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], DOWN)[1]


def _above(scene: Scene, point: Sequence[float], orientation) -> bool:
    """The hand ``ABOVE`` over ``point``, arrived in joint space; False if out of reach."""
    robot = scene.robot
    above = [point[0], point[1], point[2] + ABOVE]
    seed = DOWN_SEED if robot.side == "r" else mirrored(DOWN_SEED)
    q, error = robot.solve(above, orientation, (seed,))
    if error > REACH:
        return False
    robot.move(above, orientation, 0.8, joint_space=True, seed=q)
    return True


def _lead(scene: Scene, direction: np.ndarray, below: float) -> float:
    """How far ahead of the tool frame, along ``direction``, the hand's fingers reach
    (their bounding boxes, below the height ``below``): the face that pushes."""
    robot = scene.robot
    tool = robot.tool_pose()[0]
    lead = 0.0
    for link in [*robot.fingers, *robot.tips]:
        lo, hi = (np.array(v) for v in pb.getAABB(robot.id, link, physicsClientId=scene.client))
        if lo[2] < below:
            corners = np.array([[x, y] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])])
            lead = max(lead, float(np.max((corners - tool[:2]) @ direction[:2])))
    return lead


def _sweep(scene: Scene, name: str, direction, distance: float, profile: str,
           centre: np.ndarray) -> str | None:
    """Bring the hand's leading face ``STANDOFF`` behind the object's side facing
    ``direction`` (the object seen at ``centre``) and sweep it ``distance`` past where
    that side was, along ``direction``, no grasp."""
    spec = scene.specs[name]
    d = np.array([direction[0], direction[1], 0.0])
    reach = abs(d[0]) * spec.dimensions[0] / 2 + abs(d[1]) * spec.dimensions[1] / 2
    height = TABLE_TOP + min(PUSH_HEIGHT, max(0.01, spec.dimensions[2] - 0.01))
    orientation = _yawed(direction)
    back = reach + STANDOFF + MAX_LEAD
    if not _above(scene, [centre[0] - d[0] * back, centre[1] - d[1] * back, height],
                  orientation):
        return "unreachable"
    # how far the fingers reach ahead is measured on the hand itself, below the top
    lead = _lead(scene, d, TABLE_TOP + spec.dimensions[2] + ABOVE)
    back = reach + STANDOFF + lead
    start = [centre[0] - d[0] * back, centre[1] - d[1] * back, height]
    travel = distance + STANDOFF
    end = [start[0] + d[0] * travel, start[1] + d[1] * travel, height]
    robot = scene.robot
    for point in (start, end):
        if robot.ik(point, orientation, 300)[1] > REACH:
            return "unreachable"   # checked before moving: the arm does not lunge at it
    robot.move([start[0], start[1], height + ABOVE], orientation, 0.3)
    robot.move(start, orientation, 0.4)
    seconds = travel * SECONDS_PER_M
    if profile == "accelerating":
        seconds *= 0.6   # from rest to over three times the push's speed: a sharp poke
    robot.move(end, orientation, seconds, profile=profile)
    return None


def _hold_and_move(scene: Scene, name: str, shift: Sequence[float], lift: float) -> str | None:
    """Grasp, lift by ``lift``, move by ``shift`` (x, y) at constant velocity, set down
    and let go."""
    robot = scene.robot
    hold = take(scene, name)
    if hold.failure is not None:
        return hold.failure
    if not hold.grasped:
        return "missed"
    orientation = hold.grasp.orientation
    here = robot.tool_pose()[0]
    if lift:
        robot.move([here[0], here[1], here[2] + lift], orientation, 0.3)
    now = robot.tool_pose()[0]
    distance = float(np.hypot(*shift))
    end = [now[0] + shift[0], now[1] + shift[1], now[2]]
    if robot.ik(end, orientation, 300)[1] > REACH:
        return "unreachable"
    robot.move(end, orientation, distance * SECONDS_PER_M, profile="constant")
    if lift:
        now = robot.tool_pose()[0]
        robot.move([now[0], now[1], now[2] - lift], orientation, 0.3)
    return None


def _withdraw(scene: Scene) -> None:
    """Open, go up and bring the arm back to its start posture (out of the head's view)."""
    robot = scene.robot
    robot.release()
    for _ in range(36):
        scene.step()
    here, orientation = robot.tool_pose()
    robot.move([here[0], here[1], here[2] + 0.12], orientation, 0.4)
    robot.move_joints(ARM_START if robot.side == "r" else mirrored(ARM_START), 1.0)
    scene.settle(0.5)


def _head_view(scene: Scene, size: tuple[int, int] = (320, 240)):
    """What the head camera sees: (rgb, segmentation) at ``size``."""
    robot = scene.robot
    frame = np.array(pb.getLinkState(robot.id, robot.links["wide_stereo_optical_frame"],
                                     physicsClientId=scene.client)[4])
    target = np.array([0.65, 0.0, TABLE_TOP])
    # the lens is in front of the frame, outside the head's shell
    eye = frame + LENS * (target - frame) / np.linalg.norm(target - frame)
    view = pb.computeViewMatrix(eye.tolist(), target.tolist(), [0, 0, 1])
    projection = pb.computeProjectionMatrixFOV(55, size[0] / size[1], 0.05, 5)
    _, _, rgb, _, seg = pb.getCameraImage(size[0], size[1], view, projection,
                                          renderer=pb.ER_TINY_RENDERER,
                                          physicsClientId=scene.client)
    return (np.reshape(np.asarray(rgb, dtype=np.uint8), (size[1], size[0], 4)),
            np.reshape(np.asarray(seg), (size[1], size[0])))


def add_mark(scene: Scene, xy: Sequence[float]) -> int:
    """A red square drawn on the table at ``xy`` (no collision shape)."""
    visual = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[MARK_SIZE / 2, MARK_SIZE / 2,
                                                             0.0005],
                                  rgbaColor=[0.9, 0.05, 0.05, 1], physicsClientId=scene.client)
    return pb.createMultiBody(0, -1, visual, [xy[0], xy[1], TABLE_TOP + 0.002],
                              physicsClientId=scene.client)


def mark_pixels(scene: Scene, mark: int) -> int:
    return int(np.count_nonzero(_head_view(scene)[1] == mark))


def interact(actor: str, embodiment: str, action: str, spec: BodySpec,
             xy: Sequence[float], *, mark: bool = False, distance: float = 0.15,
             to_x: float | None = None, perception_sd: float = PERCEPTION_SD,
             base_x: float = 0.0, seed: int = 0, human: bool = False,
             snapshot: bool = False) -> Interaction:
    """``actor`` (of ``embodiment``) performs ``action`` on the object ``spec`` standing
    at ``xy``, on a fresh scene; ``mark``: a red mark under the object's centre.

    ``distance``: how far the object is to be moved (m): the hand sweeps that far past
    the object's side, or moves that far holding it. ``to_x``: instead, as far as brings
    the object's centre, as the robot sees it, to x = ``to_x`` (push and poke forward,
    pull back). The robot sees the object's position with Gaussian error
    ``perception_sd`` (m, per axis; seeded), and acts on what it sees. ``base_x``: the
    robot drives this far towards the table first (its reach ends about 0.70 m ahead of
    the base at the table's height)."""
    if action not in ACTIONS:
        raise InvalidParameter(f"unknown action {action!r}; one of {', '.join(ACTIONS)}",
                               field="action")
    if embodiment not in EMBODIMENTS:
        raise InvalidParameter(f"unknown embodiment {embodiment!r}", field="embodiment")
    body = EMBODIMENTS[embodiment]
    if action in GRASPING and not body.gripper:
        raise InvalidParameter(f"{actor} has no gripper to {action} with", field="action")
    rng = np.random.default_rng(seed)
    if human:
        distance *= 1 + rng.uniform(-HUMAN_VARIATION, HUMAN_VARIATION)
        perception_sd = max(perception_sd, HUMAN_PLACEMENT_SD)
    with Scene(seed=seed, side=body.side, gripper=body.gripper) as scene:
        if base_x:
            scene.robot.move_base((base_x, 0.0))
        marked = add_mark(scene, xy) if mark else None
        unoccluded = mark_pixels(scene, marked) if marked is not None else 0
        scene.add(spec, xy)
        scene.settle(0.3)
        start = scene.pose(spec.name)[0]
        seen = start + np.array([*rng.normal(0.0, perception_sd, 2), 0.0])
        if to_x is not None:
            distance = float(abs(to_x - seen[0]))
        if action == "push":
            failure = _sweep(scene, spec.name, (1.0, 0.0), distance, "constant", seen)
        elif action == "poke":
            failure = _sweep(scene, spec.name, (1.0, 0.0), distance, "accelerating", seen)
        elif action == "side_push":
            failure = _sweep(scene, spec.name, (0.0, 1.0), distance, "constant", seen)
        elif action == "pull":
            failure = _hold_and_move(scene, spec.name, (-distance, 0.0), 0.0)
        else:
            failure = _hold_and_move(scene, spec.name, (0.0, distance), 0.02)
        hand = scene.robot.tool_pose()[0]
        _withdraw(scene)
        final = scene.pose(spec.name)[0]
        effects = {
            "object_x_start": round(float(start[0]), 4),
            "displacement_m": round(float(np.linalg.norm(final[:2] - start[:2])), 4),
            "final_x": round(float(final[0]), 4), "final_y": round(float(final[1]), 4),
            "final_z": round(float(final[2]), 4),
            "end_effector_x": round(float(hand[0]), 4),
            "end_effector_y": round(float(hand[1]), 4),
            "end_effector_z": round(float(hand[2]), 4),
        }
        if marked is not None:
            shown = mark_pixels(scene, marked)
            effects["mark_visible"] = bool(unoccluded and shown >= VISIBLE_SHARE * unoccluded)
            effects["mark_pixels"] = [shown, unoccluded]
        if failure is not None:
            effects["failure"] = failure
        picture = scene.snapshot() if snapshot else None
    return Interaction(actor, action, spec.name, effects, failure, picture)
