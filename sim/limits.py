"""The PR2's physical limits in the simulation, and where the figures come from.

- ``GRIPPER_OPENING`` 0.09 m: the parallel gripper's largest gap; the URDF's finger joint
  limit (0.548 rad) gives 0.090 m between the pads in PyBullet (measured).
- ``PAYLOAD_KG`` 1.8 kg per arm: Willow Garage's PR2 hardware specification ("The arms
  have a payload of 1.8 Kg").
- ``SQUEEZE_N`` 40 N: the grip force the gripper controller is asked for. Our choice, well
  inside the URDF's effort limit for the finger joint (1000); the PR2's gripper
  controller takes a maximum effort in newtons.
- ``PAD_FRICTION`` 1.0: rubber pads. An object's own friction comes from its surface
  (:mod:`sim.bodies`); Bullet multiplies the two.

The opening and the squeeze are enforced by the gripper's joint limit and motor torque;
a grasp is held by friction alone (:mod:`sim.robot`). The payload is not enforced apart
from that friction: Bullet's contact friction holds less than the Coulomb bound
2 x mu x squeeze, and the 1.95 kg Metal Block (smooth) slips.
"""

from __future__ import annotations

GRAVITY = 9.81
GRIPPER_OPENING = 0.09
PAYLOAD_KG = 1.8
SQUEEZE_N = 40.0
PAD_FRICTION = 1.0

