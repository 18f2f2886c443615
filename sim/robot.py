"""The PR2 from ``example-robot-data``: its right arm driven by inverse kinematics within
joint limits, and its parallel gripper, whose grasps hold only through finger contact.

The model is :mod:`sim.model`'s: the joints an experiment does not move (torso, head,
left arm, base) are fixed in the standing posture. Links without inertial data get 1 kg
in PyBullet; those (tool and sensor frames) are made negligible.

IK is damped least squares on the seven arm joints alone (PyBullet's own solver moves the
torso and breaks the wrist's limits): Jacobian columns of the arm, clamped to the limits,
and joints near a limit moved back in the Jacobian's null space.

The URDF's mimic joints (the right finger and both finger tips follow the left finger),
which PyBullet ignores, are gear constraints, so the fingers close evenly, driven by one
motor as on the PR2. A grasp is held by the pads' friction alone: the fingers close with a
squeeze of about 40 N and keep squeezing; nothing attaches the object to the hand. Whether
it holds through the lift and the motion is Bullet's contact friction (pads 1.0 times the
object's surface friction) against the object's weight and inertia: large objects do not
fit between the pads, heavy and smooth ones slip. ``close`` reports whether both pads
press on the object across the closing axis (recorded as ``grasped`` in the effects).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pybullet as pb

from sim import limits
from sim.model import locked_urdf, pr2_urdf
from sim.quiet import quiet

__all__ = ["PR2", "DOWN"]

#: The arms' joint names without their side's prefix (``r_`` or ``l_``).
_ARM = ("shoulder_pan_joint", "shoulder_lift_joint", "upper_arm_roll_joint",
        "elbow_flex_joint", "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint")
_FINGERS = ("gripper_l_finger_joint", "gripper_r_finger_joint")
_TIPS = ("gripper_l_finger_tip_joint", "gripper_r_finger_tip_joint")
_PARALLEL = ("gripper_l_parallel_root_joint", "gripper_r_parallel_root_joint")
_TOOL = "gripper_tool_frame"
ARM = tuple("r_" + n for n in _ARM)
FINGERS = tuple("r_" + n for n in _FINGERS)
TIPS = tuple("r_" + n for n in _TIPS)
PARALLEL = tuple("r_" + n for n in _PARALLEL)
TOOL = "r_" + _TOOL
LEFT_TUCKED = {"l_shoulder_pan_joint": 1.5, "l_shoulder_lift_joint": 1.2,
               "l_upper_arm_roll_joint": 1.6, "l_elbow_flex_joint": -2.0}
ARM_START = (-0.5, 0.3, 0.0, -1.6, 0.0, -0.8, 0.0)
TORSO = 0.30
#: The posture of the joints an experiment does not move.
STANDING = {"torso_lift_joint": TORSO, **LEFT_TUCKED}
#: The arms are mirror images in the robot's xz plane: a joint turning about z (pan) or x
#: (the rolls) turns the other way on the left, one about y (lift, flex) the same way.
MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def mirrored(q: Sequence[float]) -> tuple[float, ...]:
    """The right arm's joint vector as the left arm's (and back)."""
    return tuple(float(v) for v in np.asarray(q) * MIRROR)


def posture(side: str) -> dict[str, float]:
    """The joints an experiment with the ``side`` arm does not move: the torso raised and
    the other arm tucked."""
    if side == "r":
        return dict(STANDING)
    tucked = {"r_" + name[2:]: value * MIRROR[_ARM.index(name[2:])]
              for name, value in LEFT_TUCKED.items()}
    return {"torso_lift_joint": TORSO, **tucked}


#: Those joints fixed in their posture (:mod:`sim.model`); False loads the full model and
#: holds them with motors, about four times the cost of a step of the robot.
LOCKED = True
#: Fingers geared to one motor (the URDF's mimic joints); False drives each separately,
#: which makes them close unevenly and jitter under load.
GEARED = True
_COLLIDING = ("upper_arm", "elbow", "forearm", "wrist", "gripper")
OPEN = 0.548                       # finger joint at the largest opening (0.09 m)
#: The gripper pointing down; its fingers close along the world's y axis.
DOWN = pb.getQuaternionFromEuler([0, math.pi / 2, 0])
#: Finger motor torque (N·m) that squeezes with about limits.SQUEEZE_N per pad (measured:
#: 2 N·m gives 21 N with each finger driven, half that with the fingers geared to one motor).
SQUEEZE_TORQUE = 8.0
#: A pad contact whose normal (on the object) points up more than this lands on its top.
LANDED = 0.8
#: Within this many radians of a limit, IK moves the joint back in the null space.
LIMIT_MARGIN = 0.3


def _minimum_jerk(s: float) -> float:
    return s * s * s * (10 - 15 * s + 6 * s * s)


#: Share of a straight motion done at time share ``s`` (:meth:`PR2.move`).
PROFILES = {"smooth": _minimum_jerk, "constant": lambda s: s, "accelerating": lambda s: s * s}


class PR2:
    """The PR2 with one arm in use: ``side`` ``"r"`` (the default) or ``"l"``, the other
    arm tucked. ``gripper=False`` is the arm used without its gripper: the fingers are
    fixed wide open in the model (the paper-000 "arm without a gripper"), so ``close``
    never pinches anything."""

    def __init__(self, client: int, step, *, side: str = "r", gripper: bool = True) -> None:
        if side not in ("r", "l"):
            raise ValueError(f"side must be 'r' or 'l', not {side!r}")
        self.client, self._step = client, step
        self.side, self.gripper = side, gripper
        names = {k: tuple(f"{side}_{n}" for n in v) for k, v in
                 (("arm", _ARM), ("fingers", _FINGERS), ("tips", _TIPS),
                  ("parallel", _PARALLEL))}
        hand = names["fingers"] + names["tips"] + names["parallel"]
        moving = names["arm"] + (hand if gripper else ())
        still = {**posture(side), **({} if gripper else dict.fromkeys(hand, OPEN))}
        with quiet():
            path = locked_urdf(moving, still) if LOCKED else pr2_urdf()
            self.id = pb.loadURDF(path, [0, 0, 0], useFixedBase=True, physicsClientId=client)
        c = client
        self.joints: dict[str, int] = {}
        self.links: dict[str, int] = {}
        for i in range(pb.getNumJoints(self.id, physicsClientId=c)):
            info = pb.getJointInfo(self.id, i, physicsClientId=c)
            self.joints[info[1].decode()] = i
            self.links[info[12].decode()] = i
            dyn = pb.getDynamicsInfo(self.id, i, physicsClientId=c)
            if abs(dyn[0] - 1.0) < 1e-9 and max(dyn[2]) < 1e-5:  # a frame without inertia
                pb.changeDynamics(self.id, i, mass=1e-4, localInertiaDiagonal=[1e-8] * 3,
                                  physicsClientId=c)
        self.movable = [i for i in range(pb.getNumJoints(self.id, physicsClientId=c))
                        if pb.getJointInfo(self.id, i, physicsClientId=c)[2] != pb.JOINT_FIXED]
        self.arm = [self.joints[n] for n in names["arm"]]
        self.fingers = [self.joints[n] for n in names["fingers"]]
        self.tips = [self.joints[n] for n in names["tips"]]
        self.parallel = [self.joints[n] for n in names["parallel"]]
        self.pads = set(self.fingers + self.tips)
        self.tool = self.links[f"{side}_{_TOOL}"]
        bounds = [pb.getJointInfo(self.id, i, physicsClientId=c)[8:10] for i in self.arm]
        # Continuous joints report lower 0 > upper -1.
        self.lower = np.array([lo if lo <= hi else -2 * math.pi for lo, hi in bounds])
        self.upper = np.array([hi if lo <= hi else 2 * math.pi for lo, hi in bounds])
        start = ARM_START if side == "r" else mirrored(ARM_START)
        for name, value in {**still, **dict(zip(names["arm"], start))}.items():
            if name not in self.joints or self.joints[name] not in self.movable:
                continue   # fixed in the locked model
            pb.resetJointState(self.id, self.joints[name], value, physicsClientId=c)
        for j in self.fingers + self.tips + self.parallel:
            if j in self.movable:
                pb.resetJointState(self.id, j, OPEN, physicsClientId=c)
        for i in self.movable:  # hold every joint (unlocked, the torso carries ~100 kg)
            q = pb.getJointState(self.id, i, physicsClientId=c)[0]
            force = 10_000 if i == self.joints["torso_lift_joint"] else 500
            pb.setJointMotorControl2(self.id, i, pb.POSITION_CONTROL, targetPosition=q,
                                     force=force, physicsClientId=c)
        for link in self.pads:
            pb.changeDynamics(self.id, link, lateralFriction=limits.PAD_FRICTION,
                              physicsClientId=c)
        # The URDF's <mimic> joints (the other finger and both tips follow the left finger),
        # which PyBullet ignores, as gear constraints: the fingers close evenly, driven by
        # the one motor as on the PR2.
        if GEARED and gripper:
            master = self.fingers[0]
            for follower in (self.fingers[1], *self.tips):
                gear = pb.createConstraint(self.id, master, self.id, follower, pb.JOINT_GEAR,
                                           [0, 0, 1], [0, 0, 0], [0, 0, 0], physicsClientId=c)
                pb.changeConstraint(gear, gearRatio=-1, erp=0.2, maxForce=200,
                                    physicsClientId=c)
                pb.setJointMotorControl2(self.id, follower, pb.VELOCITY_CONTROL, targetVelocity=0,
                                         force=0, physicsClientId=c)
        # Only the right arm from the elbow on can touch the table's objects; the rest of
        # the robot (base, torso, head, left arm) is taken out of collision detection,
        # which halves the cost of a step.
        for name, link in self.links.items():
            if not name.startswith(tuple(f"{side}_{n}" for n in _COLLIDING)):
                pb.setCollisionFilterGroupMask(self.id, link, 0, 0, physicsClientId=c)
        pb.setCollisionFilterGroupMask(self.id, -1, 0, 0, physicsClientId=c)
        self.q = np.array(start)
        self.closing = False

    # --- kinematics ---------------------------------------------------------------------

    def tool_pose(self) -> tuple[np.ndarray, tuple[float, ...]]:
        state = pb.getLinkState(self.id, self.tool, computeForwardKinematics=True,
                                physicsClientId=self.client)
        return np.array(state[4]), state[5]

    def ik(self, position: Sequence[float], orientation: Sequence[float],
           iterations: int = 100, seed: Sequence[float] | None = None) -> tuple[np.ndarray, float]:
        """Arm joints that put the tool frame at the pose (and the remaining position error),
        solved from ``seed`` (default: the current joint targets)."""
        c = self.client
        saved = [pb.getJointState(self.id, i, physicsClientId=c)[:2] for i in self.arm]
        q = np.array(seed, dtype=np.float64) if seed is not None else self.q.copy()
        everything = [pb.getJointState(self.id, i, physicsClientId=c)[0] for i in self.movable]
        columns = [self.movable.index(i) for i in self.arm]
        zeros = [0.0] * len(self.movable)
        target = np.asarray(position, dtype=np.float64)
        error = math.inf
        for _ in range(iterations):
            for i, v in zip(self.arm, q):
                pb.resetJointState(self.id, i, float(v), physicsClientId=c)
            now, rotation = self.tool_pose()
            dp = target - now
            _, delta = pb.multiplyTransforms([0, 0, 0], orientation, [0, 0, 0],
                                             pb.invertTransform([0, 0, 0], rotation)[1])
            axis, angle = pb.getAxisAngleFromQuaternion(delta)
            if angle > math.pi:
                angle -= 2 * math.pi
            error = float(np.linalg.norm(dp))
            if error < 1e-4 and abs(angle) < 1e-3:
                break
            for k, col in enumerate(columns):
                everything[col] = float(q[k])
            linear, angular = pb.calculateJacobian(self.id, self.tool, [0, 0, 0], everything,
                                                   zeros, zeros, physicsClientId=c)
            jacobian = np.vstack([np.array(linear)[:, columns], np.array(angular)[:, columns]])
            e = np.concatenate([dp, np.array(axis) * angle])
            pseudo = jacobian.T @ np.linalg.inv(jacobian @ jacobian.T + 1e-4 * np.eye(6))
            dq = pseudo @ e + (np.eye(7) - pseudo @ jacobian) @ self._away_from_limits(q)
            q = np.clip(q + dq, self.lower, self.upper)
        for i, (position_, velocity) in zip(self.arm, saved):
            pb.resetJointState(self.id, i, position_, velocity, physicsClientId=c)
        return q, error

    def solve(self, position: Sequence[float], orientation: Sequence[float],
              seeds: Sequence[Sequence[float]] = (), restarts: int = 4
              ) -> tuple[np.ndarray, float]:
        """:meth:`ik` from the current targets, then from each of ``seeds``, then from
        ``restarts`` joint vectors drawn within the limits (a fixed generator, so the same
        call gives the same answer): the first solution within 1 mm, else the best.
        Damped least squares alone stalls at joint limits from an unlucky start."""
        rng = np.random.default_rng(7)
        starts = [None, *seeds, *(rng.uniform(np.maximum(self.lower, -math.pi),
                                              np.minimum(self.upper, math.pi))
                                  for _ in range(restarts))]
        best = (self.q.copy(), math.inf)
        for start in starts:
            q, error = self.ik(position, orientation, 300, seed=start)
            if error < best[1]:
                best = (q, error)
            if error < 1e-3:
                break
        return best

    def _away_from_limits(self, q: np.ndarray) -> np.ndarray:
        """A joint motion away from the limits a joint is within ``LIMIT_MARGIN`` of, taken
        in the Jacobian's null space: without it the solver pins the wrist at its flex limit
        when reaching high and then flips the forearm and wrist rolls by half a turn."""
        low = np.clip(self.lower + LIMIT_MARGIN - q, 0.0, None)
        high = np.clip(q - (self.upper - LIMIT_MARGIN), 0.0, None)
        return 0.5 * (low - high)

    def _arm_positions(self) -> np.ndarray:
        return np.array([pb.getJointState(self.id, i, physicsClientId=self.client)[0]
                         for i in self.arm])

    def _command(self, q: np.ndarray) -> None:
        pb.setJointMotorControlArray(self.id, self.arm, pb.POSITION_CONTROL,
                                     targetPositions=q.tolist(), forces=[200.0] * 7,
                                     positionGains=[0.5] * 7, physicsClientId=self.client)

    def move(self, position: Sequence[float], orientation: Sequence[float] = DOWN,
             seconds: float = 1.0, guard: int | None = None, joint_space: bool = False,
             seed: Sequence[float] | None = None, profile: str = "smooth") -> bool:
        """Move the tool frame to the pose: a straight line in Cartesian space (or one IK
        solve and a joint-space path); ``guard``: stop early when the gripper touches that
        body with anything but its pads. False if stopped by the guard.

        Waypoints follow ``profile``: ``smooth``, minimum jerk (10 s^3 - 15 s^4 + 6 s^5):
        the hand speeds up and slows down smoothly, as arm controllers move, so what it
        holds is not jerked at the start and the end of a motion; ``constant``, constant
        velocity; ``accelerating``, constant acceleration from rest (paper 000's push and
        poke)."""
        if profile not in PROFILES:
            raise ValueError(f"profile must be one of {', '.join(PROFILES)}")
        steps = max(1, int(seconds * 10))
        timing = [PROFILES[profile](k / steps) for k in range(1, steps + 1)]
        if joint_space:
            goal, _ = self.ik(position, orientation, iterations=300, seed=seed)
            start = self._arm_positions()
            path = [start + (goal - start) * s for s in timing]
            self.q = goal
        else:
            begin, _ = self.tool_pose()
            path = []
            for s in timing:
                self.q, _ = self.ik(begin + (np.asarray(position) - begin) * s, orientation)
                path.append(self.q)
        previous = self._arm_positions()
        for q in path:
            for k in range(24):
                if k % 4 == 0:   # targets interpolated between waypoints: a smooth motion
                    self._command(previous + (q - previous) * (k + 4) / 24)
                self._step()
                if guard is not None and self._bumped(guard):
                    self.q = self._arm_positions()
                    self._command(self.q)
                    return False
            previous = q
        for _ in range(12):
            self._step()
        return True

    def move_joints(self, q: Sequence[float], seconds: float = 1.0) -> None:
        """Bring the arm to the joint vector ``q`` along a straight joint-space path."""
        goal = np.asarray(q, dtype=float)
        start = self._arm_positions()
        steps = max(1, int(seconds * 10))
        for k in range(1, steps + 1):
            self._command(start + (goal - start) * _minimum_jerk(k / steps))
            for _ in range(24):
                self._step()
        self.q = goal

    def _bumped(self, body: int) -> bool:
        """The gripper touches ``body`` with anything but the pads' inner faces: another
        link, or a fingertip landing on it from above (an object wider than the opening)."""
        return any(c[3] not in self.pads or c[7][2] > LANDED
                   for c in pb.getContactPoints(self.id, body, physicsClientId=self.client))

    # --- gripper ------------------------------------------------------------------------

    def _fingers(self, angle: float, torque: float) -> None:
        if not self.gripper:
            return   # fixed open
        c = self.client
        if GEARED:
            pb.setJointMotorControl2(self.id, self.fingers[0], pb.POSITION_CONTROL,
                                     targetPosition=angle, force=torque, positionGain=0.1,
                                     physicsClientId=c)
            pb.setJointMotorControlArray(self.id, self.parallel, pb.POSITION_CONTROL,
                                         targetPositions=[angle] * 2, forces=[torque] * 2,
                                         physicsClientId=c)
            return
        pb.setJointMotorControlArray(self.id, self.fingers + self.tips, pb.POSITION_CONTROL,
                                     targetPositions=[angle] * 4,
                                     forces=[torque] * 2 + [torque / 4] * 2,
                                     positionGains=[0.1] * 4, physicsClientId=c)
        pb.setJointMotorControlArray(self.id, self.parallel, pb.POSITION_CONTROL,
                                     targetPositions=[angle] * 2, forces=[torque] * 2,
                                     physicsClientId=c)

    def opening(self) -> float:
        """Gap between the pads (m), from the finger angle (0.548 rad ↔ 0.09 m)."""
        if not self.gripper:
            return limits.GRIPPER_OPENING
        angle = pb.getJointState(self.id, self.fingers[0], physicsClientId=self.client)[0]
        return max(0.0, min(limits.GRIPPER_OPENING, angle * limits.GRIPPER_OPENING / OPEN))

    def grip_force(self) -> float:
        """Normal force of the pads on whatever they touch (the gripper's force reading)."""
        total = 0.0
        for contact in pb.getContactPoints(bodyA=self.id, physicsClientId=self.client):
            if contact[3] in self.pads and contact[2] != self.id:
                total += contact[9]
        return total / 2

    def close(self, body: int, seconds: float = 0.6) -> bool:
        """Close on ``body``; True if both pads press on it across the closing axis."""
        if not self.gripper:
            return False
        self._fingers(0.0, SQUEEZE_TORQUE)
        self.closing = True
        closing_axis = self._closing_axis()
        for k in range(int(seconds * 240)):
            self._step()
            if k > 24 and self._pinched(body, closing_axis):
                break
        return self._pinched(body, closing_axis)

    def _closing_axis(self) -> np.ndarray:
        a = pb.getLinkState(self.id, self.tips[0], physicsClientId=self.client)[4]
        b = pb.getLinkState(self.id, self.tips[1], physicsClientId=self.client)[4]
        axis = np.subtract(a, b)
        return axis / (np.linalg.norm(axis) or 1.0)

    def _pinched(self, body: int, axis: np.ndarray) -> bool:
        """Both pads press on ``body`` along the closing axis, the fingers not shut."""
        sides = set()
        for contact in pb.getContactPoints(self.id, body, physicsClientId=self.client):
            link, normal, force = contact[3], np.array(contact[7]), contact[9]
            if link in self.pads and force > 0.2 and abs(normal @ axis) > 0.6:
                sides.add(0 if link in (self.fingers[0], self.tips[0]) else 1)
        return sides == {0, 1} and self.opening() > 0.001

    def load(self, body: int) -> float:
        """The vertical force (N) the gripper bears from ``body``: the sum of the pads'
        normal and friction forces on it, upward (what the arm's effort reading gives)."""
        total = np.zeros(3)
        for contact in pb.getContactPoints(self.id, body, physicsClientId=self.client):
            total += (contact[9] * np.array(contact[7]) + contact[10] * np.array(contact[11])
                      + contact[12] * np.array(contact[13]))
        return -float(total[2])

    def release(self) -> None:
        self._fingers(OPEN, 5.0)
        self.closing = False

    # --- the base -------------------------------------------------------------------------

    def base_xy(self) -> np.ndarray:
        return np.array(pb.getBasePositionAndOrientation(self.id, physicsClientId=self.client)[0][:2])

    def move_base(self, xy: Sequence[float], *, held: int | None = None, speed: float = 0.3,
                  step: float = 0.01, others: Sequence[int] = ()) -> None:
        """Drive the base (facing +x) to ``xy`` at ``speed`` m/s, parallel to the table.

        The base is moved kinematically, ``step`` metres at a time (its wheels are not
        simulated); the arm keeps its joint targets, so the hand moves with the base. A
        ``held`` body keeps its pose relative to the hand through the drive, as the closed
        gripper keeps it on a real robot (a teleported hand would otherwise leave it
        behind between two physics steps). The arm does not collide with ``others`` during
        the drive: it travels above them, and a kinematic step into a body it grazes would
        throw the body with a penalty impulse no real contact gives."""
        c = self.client
        start = self.base_xy()
        goal = np.asarray(xy, dtype=float)
        distance = float(np.linalg.norm(goal - start))
        if distance < 1e-6:
            return
        relative = None
        if held is not None:
            hand = self.tool_pose()
            body = pb.getBasePositionAndOrientation(held, physicsClientId=c)
            inverse = pb.invertTransform(hand[0], hand[1])
            relative = pb.multiplyTransforms(inverse[0], inverse[1], body[0], body[1])
        count = max(1, math.ceil(distance / step))
        ticks = max(1, round(distance / count / speed * 240))
        z = pb.getBasePositionAndOrientation(self.id, physicsClientId=c)[0][2]
        links = [-1, *range(pb.getNumJoints(self.id, physicsClientId=c))]
        self._collide(links, others, False)
        for k in range(1, count + 1):
            x, y = start + (goal - start) * k / count
            pb.resetBasePositionAndOrientation(self.id, [x, y, z], [0, 0, 0, 1],
                                               physicsClientId=c)
            if relative is not None:
                hand = self.tool_pose()
                position, orientation = pb.multiplyTransforms(hand[0], hand[1], *relative)
                pb.resetBasePositionAndOrientation(held, position, orientation,
                                                   physicsClientId=c)
                pb.resetBaseVelocity(held, [0, 0, 0], [0, 0, 0], physicsClientId=c)
            for _ in range(ticks):
                self._step()
        self._collide(links, others, True)

    def _collide(self, links: Sequence[int], bodies: Sequence[int], enable: bool) -> None:
        for body in bodies:
            for link in links:
                pb.setCollisionFilterPair(self.id, body, link, -1, int(enable),
                                          physicsClientId=self.client)
