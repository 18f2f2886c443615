"""The PR2's model: ``example-robot-data``'s ``pr2_description`` URDF, and the same model
with the joints an experiment does not move held rigidly in their posture.

The full model has 30 movable joints (casters, wheels, torso, head, laser tilt, both arms
and grippers). An experiment moves only the right arm and its fingers; the others stand
still in a posture (torso raised, left arm tucked). Holding them with motors costs Bullet
a constraint row each at every step: a step of the robot alone takes about four times as
long as with those joints fixed. :func:`locked_urdf` therefore writes the URDF again with
every other joint turned into a fixed joint whose origin includes its posture (the links,
meshes, masses and inertias are the model's own), and loads meshes by absolute path.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from functools import lru_cache
from importlib.metadata import distribution

import pybullet as pb

__all__ = ["pr2_urdf", "locked_urdf"]

_MOVING = ("revolute", "continuous", "prismatic")


def _share() -> str:
    return str(distribution("example-robot-data").locate_file("cmeel.prefix/share"))


@lru_cache(maxsize=1)
def pr2_urdf() -> str:
    """The installed package's PR2 URDF (its ``package://`` meshes resolve from there)."""
    path = os.path.join(_share(), "example-robot-data", "robots", "pr2_description", "urdf",
                        "pr2.urdf")
    if not os.path.exists(path):
        raise FileNotFoundError(f"the PR2 model is not where example-robot-data puts it: {path}")
    return path


def _numbers(text: str | None, default: str = "0 0 0") -> list[float]:
    return [float(v) for v in (text or default).split()]


def _fix(joint: ET.Element, value: float) -> None:
    """Turn ``joint`` into a fixed joint at ``value`` (rad or m along its axis)."""
    origin = joint.find("origin")
    if origin is None:
        origin = ET.SubElement(joint, "origin")
    xyz, rpy = _numbers(origin.get("xyz")), _numbers(origin.get("rpy"))
    axis_element = joint.find("axis")
    axis = _numbers(axis_element.get("xyz") if axis_element is not None else None, "1 0 0")
    rotation = pb.getQuaternionFromEuler(rpy)
    if joint.get("type") == "prismatic":
        shift, _ = pb.multiplyTransforms([0, 0, 0], rotation, [a * value for a in axis],
                                         [0, 0, 0, 1])
        xyz = [p + s for p, s in zip(xyz, shift)]
    else:
        turn = pb.getQuaternionFromAxisAngle(axis, value)
        rpy = list(pb.getEulerFromQuaternion(pb.multiplyTransforms([0, 0, 0], rotation,
                                                                   [0, 0, 0], turn)[1]))
    origin.set("xyz", " ".join(repr(v) for v in xyz))
    origin.set("rpy", " ".join(repr(v) for v in rpy))
    joint.set("type", "fixed")
    for child in list(joint):
        if child.tag in ("limit", "mimic", "dynamics", "safety_controller", "calibration"):
            joint.remove(child)


def locked_urdf(moving: Iterable[str], posture: Mapping[str, float]) -> str:
    """Path of the PR2's URDF with every movable joint not in ``moving`` fixed at its value
    in ``posture`` (0 if absent). Written once per content to the temporary folder."""
    return _locked(tuple(sorted(moving)), tuple(sorted(posture.items())))


@lru_cache(maxsize=8)
def _locked(moving: tuple[str, ...], posture: tuple[tuple[str, float], ...]) -> str:
    values = dict(posture)
    tree = ET.parse(pr2_urdf())
    for joint in tree.getroot().iter("joint"):
        name = joint.get("name")
        if joint.get("type") in _MOVING and name is not None and name not in moving:
            _fix(joint, values.get(name, 0.0))
    for mesh in tree.getroot().iter("mesh"):
        filename = mesh.get("filename", "")
        if filename.startswith("package://"):
            mesh.set("filename", os.path.join(_share(), filename[len("package://"):]))
    text = ET.tostring(tree.getroot(), encoding="unicode")
    digest = hashlib.blake2b(text.encode(), digest_size=8).hexdigest()
    path = os.path.join(tempfile.gettempdir(), f"akg-pr2-{digest}.urdf")
    if not os.path.exists(path):
        partial = f"{path}.{os.getpid()}"
        with open(partial, "w") as out:
            out.write(text)
        os.replace(partial, path)   # whole or not at all, whatever runs alongside
    return path
