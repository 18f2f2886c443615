"""The surfaces of a :class:`sim.tabletop.Tabletop` scene (the table, the tray) as placement
maps (:mod:`learning.placement`), read from the bodies' poses.

Each surface has its own frame, origin at its centre:

| surface | size (m) | frame |
|---|---|---|
| ``table`` | 1.0 × 1.5 (its top: world x 0.45 to 1.45, y −0.75 to 0.75) | x, y along the world's |
| ``tray`` | its inside: the tray's sides less its walls | x along its longer side (the world's y), y along the world's x (:meth:`Tabletop.tray_point`) |

What stands on a surface is every body on the table (not fallen, the surface itself
excepted) whose box overlaps it: its axis-aligned bounding box seen from above, or the
ellipse inside it for a ball, and for a round shape standing on its round end (an upright cylinder, a bowl; a tube or pole lying down covers its box). A
body in a tower covers the cells its base already covers, so stacked objects add
nothing wrong. The reach a placement needs is what the object and the open hand releasing
it extend (:func:`sim.grasps.hand_footprint`), plus :data:`MARGIN`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from learning.placement import RESOLUTION, Footprint, SurfaceMap, surface_map
from sim.bodies import ROUND_SHAPES, axis_of
from sim.grasps import hand_footprint

__all__ = ["Surface", "TABLE_SURFACE", "MARGIN", "frames", "footprints", "map_of", "reach_of",
           "UPRIGHT"]

#: Clearance kept around a placed object's reach (m), as the tray's packing keeps.
MARGIN = 0.01
#: A round body tilted less than this (cosine of its z axis to the world's) stands upright.
UPRIGHT = 0.985


@dataclass(frozen=True)
class Surface:
    name: str
    centre: tuple[float, float]        # world xy of the frame's origin
    size: tuple[float, float]          # along the frame's x and y
    swap: bool                         # the frame's x is the world's y
    top: float                         # height of the surface (m)

    def to_frame(self, world_xy: Sequence[float]) -> tuple[float, float]:
        dx, dy = float(world_xy[0]) - self.centre[0], float(world_xy[1]) - self.centre[1]
        return (dy, dx) if self.swap else (dx, dy)

    def to_world(self, xy: Sequence[float]) -> tuple[float, float]:
        a, b = float(xy[0]), float(xy[1])
        return (self.centre[0] + b, self.centre[1] + a) if self.swap else \
            (self.centre[0] + a, self.centre[1] + b)

    def reach(self, world_reach: Sequence[float]) -> tuple[float, float, float, float]:
        """A reach (−x, +x, −y, +y, world) in this frame."""
        r = tuple(float(v) for v in world_reach)
        return (r[2], r[3], r[0], r[1]) if self.swap else r   # type: ignore[return-value]


TABLE_SURFACE = Surface("table", (0.95, 0.0), (1.0, 1.5), False, 0.625)


def frames(table) -> dict[str, Surface]:
    """The surfaces of ``table`` (a :class:`sim.tabletop.Tabletop`) by name."""
    out = {"table": TABLE_SURFACE}
    if table.tray is not None:
        from sim.tabletop import TRAY_XY

        tray = table.tray
        wall = max(tray.wall, 0.0)
        out["tray"] = Surface("tray", TRAY_XY, (tray.dimensions[0] - 2 * wall,
                                                tray.dimensions[1] - 2 * wall), True,
                              table.scene.top(tray.name) - tray.depth)
    return out


def footprints(table, surface: Surface, exclude: Sequence[str] = ()) -> list[Footprint]:
    """The footprints, in ``surface``'s frame, of the bodies standing on the table."""
    from sim.tabletop import FALLEN

    scene = table.scene
    out = []
    for name, body in scene.bodies.items():
        if name in exclude or name == surface.name or (
                table.tray is not None and surface.name == "tray" and name == table.tray.name):
            continue
        low, high = pb.getAABB(body, physicsClientId=scene.client)
        if low[2] < FALLEN:
            continue
        centre = ((low[0] + high[0]) / 2, (low[1] + high[1]) / 2)
        half = ((high[0] - low[0]) / 2, (high[1] - low[1]) / 2)
        up = pb.getMatrixFromQuaternion(scene.pose(name)[1], physicsClientId=scene.client)[8]
        spec = scene.specs[name]
        # Round from above: a ball, or a round body standing on its round end (a tube or
        # a pole lying down is built with its base frame upright and its shape turned, so
        # the axis it runs along decides).
        round_ = spec.shape == "sphere" or (
            spec.shape in ROUND_SHAPES and up > UPRIGHT and
            (spec.shape not in ("cylinder", "pole", "cone") or
             axis_of(spec.dimensions, spec.shape) == 2))
        a, b = surface.to_frame(centre)
        if surface.swap:
            half = (half[1], half[0])
        if abs(a) >= surface.size[0] / 2 + half[0] or abs(b) >= surface.size[1] / 2 + half[1]:
            continue   # beside the surface, not on it
        out.append(Footprint((a, b), half, round_, name))
    return out


def map_of(table, name: str, exclude: Sequence[str] = (),
           resolution: float = RESOLUTION) -> tuple[Surface, SurfaceMap]:
    """The surface ``name`` of ``table`` and its map now, without the ``exclude`` bodies."""
    surface = frames(table)[name]
    return surface, surface_map(surface.size, footprints(table, surface, exclude), resolution)


def reach_of(spec, surface: Surface, margin: float = MARGIN) -> tuple[float, float, float, float]:
    """What placing ``spec`` needs around its centre, in ``surface``'s frame."""
    return tuple(r + margin for r in surface.reach(hand_footprint(spec)))  # type: ignore


def world_points(surface: Surface, grid: SurfaceMap, mask: np.ndarray) -> np.ndarray:
    """The world xy of the cells of ``mask``."""
    x, y = grid.centres()
    return np.array([surface.to_world(p) for p in zip(x[mask], y[mask])])
