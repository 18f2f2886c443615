"""The PR2's physical limits that the simulation enforces, and where the figures come from.

- ``GRIPPER_OPENING`` 0.09 m: the parallel gripper's largest gap; the URDF's finger joint
  limit (0.548 rad) gives 0.090 m between the pads in PyBullet (measured).
- ``PAYLOAD_KG`` 1.8 kg per arm: Willow Garage's PR2 hardware specification ("The arms
  have a payload of 1.8 Kg").
- ``SQUEEZE_N`` 40 N: the grip force the gripper controller is asked for. Our choice, well
  inside the URDF's effort limit for the finger joint (1000); the PR2's gripper
  controller takes a maximum effort in newtons.
- ``PAD_FRICTION`` 1.0: rubber pads. An object's own friction comes from its surface
  (:mod:`sim.bodies`); Bullet multiplies the two.

A grasp constraint holds while the force it must transmit stays below the smaller of the
payload's weight and the friction the squeeze can give (2 pads x mu x squeeze); above that
it breaks. See :mod:`sim.robot` for why, today, objects end up held by friction.
"""

from __future__ import annotations

GRAVITY = 9.81
GRIPPER_OPENING = 0.09
PAYLOAD_KG = 1.8
SQUEEZE_N = 40.0
PAD_FRICTION = 1.0


def hold_limit(object_friction: float) -> float:
    """Largest force (N) a grasp transmits before it breaks."""
    friction = 2 * PAD_FRICTION * object_friction * SQUEEZE_N
    return min(PAYLOAD_KG * GRAVITY, friction)
