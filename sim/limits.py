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
a grasp is held by friction alone (:mod:`sim.robot`). The payload is enforced by the
load the arm reads: after a 3 cm test lift the vertical force of the pads on the object
(:meth:`sim.robot.PR2.load`) is averaged over 0.25 s, and above ``PAYLOAD_KG`` the
object is put down again (failure ``too_heavy``, :mod:`sim.primitives`).
"""

from __future__ import annotations

GRAVITY = 9.81
GRIPPER_OPENING = 0.09
PAYLOAD_KG = 1.8
SQUEEZE_N = 40.0
PAD_FRICTION = 1.0

