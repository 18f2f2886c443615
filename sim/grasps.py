"""Grasp candidates for the PR2's parallel gripper, from an object's geometry alone.

A grasp is where the tool frame (between the pads) goes, how the hand is turned, the
direction it moves in along the last 10 cm, and the width the pads close across. The
candidates, in the order they are tried (the first one the arm can reach is used):

| kind | when | how |
|---|---|---|
| ``pinch`` | lying flat (under 3 cm high) and at most ``FITS`` across | from above, low enough that the closed fingertips pass 2 mm over the table, across the narrower horizontal side |
| ``top`` | at most ``FITS`` across | from above, the pads 2.5 cm below the top (a ball, an ellipsoid or an irregular outline: at its middle, where its sides stop sloping away), across the narrower horizontal side |
| ``side`` | tall (at least 12 cm and twice as high as wide) and at most ``FITS`` across | horizontally from the robot at 55 % of the height, across the object's width: first for tall things at most 3 cm across (tubes, standing rods), else where the top is out of reach |
| ``rim`` | an open container wider than ``FITS`` whose walls rise at least half its height (concavity medium or high) | from above, across the wall nearest the robot, the pads 2 cm below the rim |

``FITS`` is the gripper's 9 cm opening less 5 mm to come down around the object. An
object lower than ``MIN_PINCH`` is ``too_thin``; one none of them fits is ``too_wide``; one whose candidates the arm cannot reach is
``unreachable``. Established generators do the same: pybullet-planning's PR2 top and side
grasps (across the narrower side, from above or at mid-height) and pyrobosim's grasp
generator (top, front and side approaches filtered by the gripper's maximum width).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from sim import limits
from sim.bodies import BodySpec

__all__ = ["Grasp", "aimed", "candidates", "hand_footprint", "no_grasp", "rim_holds", "FITS", "MIN_PINCH",
           "WALL_GRASP_DEPTH"]

FITS = limits.GRIPPER_OPENING - 0.005
#: An opening at least this share of the height deep has walls a rim grasp can pinch.
WALL_GRASP_DEPTH = 0.5
#: The pads' centre below the top (top grasps), below the rim (rim grasps).
TOP_DEPTH, RIM_DEPTH = 0.025, 0.02
#: How far the fingertips reach below the tool frame (m) at a gap between the pads (m):
#: the PR2's fingers turn on their joints, so their tips sink as they close (measured on
#: the URDF in PyBullet: the tips' lowest point at finger angles 0.548 ... 0 rad).
TIP_DROP = ((0.0, 0.0223), (0.008, 0.0219), (0.016, 0.0213), (0.033, 0.0195),
            (0.049, 0.0167), (0.066, 0.0131), (0.09, 0.0063))
#: Clearance kept between the closed fingertips and the table (m).
TABLE_CLEARANCE = 0.002
FLAT, TALL, TALL_RATIO, THIN_TALL = 0.03, 0.12, 2.0, 0.03
#: Lower than this, a flat object cannot be pinched: the fingertips' rounded pads meet it
#: above its middle and squeeze it down out of the grasp (measured: a 2 cm high bar slips
#: in every trial, a 2.5 cm one is carried in every trial).
MIN_PINCH = 0.022
#: Shapes whose sides slope away above their middle: held across the middle.
ROUNDED = ("sphere", "ellipsoid", "irregular")
_DOWN = pb.getQuaternionFromEuler([0, math.pi / 2, 0])            # closes along world y
_DOWN_X = pb.multiplyTransforms([0, 0, 0], pb.getQuaternionFromEuler([0, 0, math.pi / 2]),
                                [0, 0, 0], _DOWN)[1]               # closes along world x
_FORWARD = (0.0, 0.0, 0.0, 1.0)                                   # points +x, closes along y


@dataclass(frozen=True)
class Grasp:
    kind: str
    position: tuple[float, float, float]
    orientation: tuple[float, ...]
    approach: tuple[float, float, float]   # unit direction of the last 10 cm
    width: float                           # across the pads (m)

    def pre(self, distance: float = 0.10) -> tuple[float, float, float]:
        return tuple(p - distance * a for p, a in zip(self.position, self.approach))


def tip_drop(gap: float) -> float:
    """:data:`TIP_DROP` at ``gap``, linearly interpolated."""
    gap = min(max(gap, 0.0), TIP_DROP[-1][0])
    for (g0, d0), (g1, d1) in zip(TIP_DROP, TIP_DROP[1:]):
        if gap <= g1:
            return d0 + (d1 - d0) * (gap - g0) / (g1 - g0)
    return TIP_DROP[-1][1]


def _lowest(table_top: float, width: float) -> float:
    """The lowest tool frame height at which fingertips closed on ``width`` miss the table."""
    return table_top + tip_drop(width) + TABLE_CLEARANCE


def _width_at(spec: BodySpec, height: float, across: float) -> float:
    """Width of the body ``height`` above its bottom, for a footprint ``across`` wide:
    cones and pyramids narrow to their apex, spheres and ellipsoids are round."""
    z = spec.dimensions[2]
    h = min(max(height, 0.0), z)
    if spec.shape in ("cone", "pyramid") and spec.depth <= 0:
        return across * (1 - h / z)
    if spec.shape in ("sphere", "ellipsoid") and spec.depth <= 0:
        t = 2 * h / z - 1
        return across * math.sqrt(max(0.0, 1 - t * t))
    return across


def rim_holds(depth_share: float) -> bool:
    """An opening this share of the height deep has walls a rim grasp can pinch."""
    return depth_share > 0 and depth_share >= WALL_GRASP_DEPTH - 1e-9


def no_grasp(spec: BodySpec) -> str:
    """Why :func:`candidates` gives ``spec`` no grasp: ``too_thin`` (it fits across but
    lies lower than ``MIN_PINCH``) or ``too_wide``."""
    x, y, z = spec.dimensions
    return "too_thin" if min(x, y) <= FITS and z < MIN_PINCH else "too_wide"


def candidates(spec: BodySpec, position, table_top: float) -> list[Grasp]:
    """The grasps to try on ``spec`` standing with its bounding box centred at
    ``position`` (axis-aligned, as :mod:`sim.scene` places bodies)."""
    x, y, z = spec.dimensions
    cx, cy, cz = (float(v) for v in position)
    bottom, top = cz - z / 2, cz + z / 2
    narrow = min(x, y)
    turn = _DOWN if y <= x else _DOWN_X
    out: list[Grasp] = []
    if narrow <= FITS and z < MIN_PINCH:
        pass                                    # too thin: no candidate
    elif narrow <= FITS:
        if z < FLAT:
            height = _lowest(table_top, narrow)
            out.append(Grasp("pinch", (cx, cy, height), turn, (0.0, 0.0, -1.0), narrow))
        else:
            height = max(top - TOP_DEPTH, _lowest(table_top, narrow))
            if spec.shape in ROUNDED and spec.depth <= 0:
                height = max(cz, _lowest(table_top, narrow))   # across the widest section
            top_grasp = Grasp("top", (cx, cy, height), turn, (0.0, 0.0, -1.0),
                              _width_at(spec, height - bottom, narrow))
            side = None
            if z >= TALL and z >= TALL_RATIO * narrow and y <= FITS:
                into = max(0.0, x / 2 - TOP_DEPTH)   # the pads 2.5 cm past the near face
                side = Grasp("side", (cx - into, cy, bottom + 0.55 * z), _FORWARD,
                             (1.0, 0.0, 0.0), _width_at(spec, 0.55 * z, y))
            # A tall thin tube or rod is held at its middle: pinched at the top, its narrow
            # end is all the pads touch. Anything else tall is held from the top when the
            # arm reaches it (a side grasp's pads touch a curved side along one line).
            if side is not None and narrow <= THIN_TALL:
                out += [side, top_grasp]
            else:
                out += [top_grasp] + ([side] if side is not None else [])
    elif rim_holds(spec.depth / z):
        # The wall nearest the robot (which stands at the origin, facing +x).
        wall = cx - x / 2 + spec.wall / 2
        inside = top - spec.depth               # the opening's floor
        height = max(top - RIM_DEPTH, inside + tip_drop(spec.wall) + TABLE_CLEARANCE)
        if height < top - 0.005:                # else the pads would barely hold the rim
            out.append(Grasp("rim", (wall, cy, height), _DOWN_X, (0.0, 0.0, -1.0), spec.wall))
    return out


def aimed(spec: BodySpec, position, table_top: float, approach) -> Grasp | None:
    """The first candidate grasp of ``spec`` turned so that the hand comes along
    ``approach`` (a direction, normalised here) to the same point between the pads, its
    pads closing across the same side (the closing axis made square to the approach), or
    None when no candidate exists or the approach runs along the closing axis. This is how
    a learned approach density (:mod:`learning.grasp_density`) steers a grasp."""
    found = candidates(spec, position, table_top)
    a = np.asarray(approach, dtype=float)
    if not found or not np.isfinite(a).all() or np.linalg.norm(a) < 1e-9:
        return None
    a = a / np.linalg.norm(a)
    base = found[0]
    matrix = np.array(pb.getMatrixFromQuaternion(base.orientation)).reshape(3, 3)
    closing = matrix[:, 1] - np.dot(matrix[:, 1], a) * a
    if np.linalg.norm(closing) < 0.2:
        return None
    closing /= np.linalg.norm(closing)
    turn = Rotation.from_matrix(np.column_stack([a, closing, np.cross(a, closing)]))
    return Grasp(base.kind, base.position, tuple(float(v) for v in turn.as_quat()),
                 tuple(float(v) for v in a), base.width)


#: How far a fingertip reaches beyond the pad it closes with (m): the PR2's fingertip
#: link behind its pad.
FINGER_TIP = 0.015
#: How far a side grasp's fingers and palm reach back from the object's near face (m).
SIDE_REACH = 0.05


def hand_footprint(spec: BodySpec) -> tuple[float, float, float, float]:
    """How far the object and the open hand reach from the object's centre when it is
    released (m): (−x, +x, −y, +y) in the world, the robot standing at −x. The release
    opens the fingers to the full ``GRIPPER_OPENING`` along the first candidate grasp's
    closing axis; a side grasp's hand also reaches back towards the robot, a rim grasp's
    outer finger past the near wall. An object no grasp holds reaches its own half sides."""
    x, y, z = spec.dimensions
    half_x, half_y = x / 2, y / 2
    found = candidates(spec, (0.0, 0.0, z / 2), 0.0)
    if not found:
        return half_x, half_x, half_y, half_y
    grasp = found[0]
    open_half = limits.GRIPPER_OPENING / 2 + FINGER_TIP
    if grasp.kind == "rim":   # closes along x across the near wall
        wall = grasp.position[0]
        return max(half_x, open_half - wall), half_x, half_y, half_y
    along_x = grasp.orientation == _DOWN_X
    if along_x:
        reach = max(half_x, open_half)
        return reach, reach, half_y, half_y
    reach = max(half_y, open_half)
    back = half_x + SIDE_REACH if grasp.kind == "side" else half_x
    return back, half_x, reach, reach
