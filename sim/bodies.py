"""Objects as PyBullet bodies, built from their stored physical attributes and values.

The mapping (each rule is tested in ``tests/sim/test_bodies.py``):

| input | becomes |
|---|---|
| ``dimensions_m`` (x, y, z) | the body's bounding box, z up |
| ``mass_kg`` | the body's mass |
| shape | collision geometry: cube/cuboid/wedge/disc-like boxes and cylinders, spheres, poles (a cylinder along the longest side), cones and pyramids (convex hulls), ellipsoids (a convex hull of an ellipsoid), torus and irregular (convex hulls of their outline) |
| concavity | ``none``: solid. Otherwise a hollow container built from compound shapes (a floor and walls, round or rectangular after the footprint) whose opening is ``low`` 20 %, ``medium`` 50 %, ``high`` 85 % of the height deep: a tray or plate, a bowl, a cup or box (other outlines, a flask, a funnel, a scoop, get the same walls on their bounding box's footprint; a torus with an opening is refused: :func:`unbuildable`) |
| ``filled`` (attribute) | a container filled to the rim (a jar of rice, a full box) is built solid to its outline: nothing fits in it, and what is put on it rests on the contents; its ``concavity`` still says the vessel's shape |
| surface | lateral friction: smooth 0.4, medium 0.7, rough 1.0 |
| rigidity | contact stiffness and damping: ``soft`` 4,000 N/m (it gives about 1 cm under the gripper's 40 N squeeze), ``medium`` 20,000 N/m (about 2 mm), ``hard`` Bullet's rigid contact |
| color | the visual colour only (``transparent`` is drawn at 30 % opacity) |

Material sets only the wall thickness of hollow bodies (ceramic 5 mm, stone 8 mm, else
2 mm); mass and friction already carry the rest of what it would change. Missing
dimensions or mass fall back to the middle of the object's size and weight ranges (the
ranges of ``data/README.md``). No rule reads an affordance label, and colour reaches only
the renderer.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as pb

__all__ = ["ROUND_SHAPES", "BodySpec", "spec_of", "bodies_of", "build", "axis_of", "round_section", "FRICTION", "DEPTH", "COLOURS", "THROUGH", "unbuildable"]

FRICTION = {"smooth": 0.4, "medium": 0.7, "rough": 1.0}
#: Depth of the opening as a share of the height, by concavity.
DEPTH = {"none": 0.0, "low": 0.2, "medium": 0.5, "high": 0.85}
#: (contact stiffness N/m, damping) by rigidity; None keeps Bullet's rigid contact.
CONTACT = {"soft": (4000.0, 60.0), "medium": (20000.0, 150.0), "hard": None}
COLOURS = {"red": (0.85, 0.1, 0.1), "orange": (1.0, 0.55, 0.0), "yellow": (0.95, 0.85, 0.1),
           "green": (0.1, 0.65, 0.2), "blue": (0.1, 0.3, 0.9), "purple": (0.5, 0.2, 0.7),
           "pink": (1.0, 0.5, 0.7), "brown": (0.5, 0.3, 0.1), "black": (0.05, 0.05, 0.05),
           "white": (0.95, 0.95, 0.95), "grey": (0.5, 0.5, 0.5), "transparent": (0.8, 0.9, 1.0)}
_DEFAULT_EXTENT = {"small": 0.06, "medium": 0.15, "large": 0.3}
_DEFAULT_MASS = {"light": 0.08, "medium": 0.4, "heavy": 2.5}
_ROUND = {"cylinder", "sphere", "cone", "disc", "ellipsoid", "torus", "pole"}
#: Shapes with a round footprint when they stand upright.
ROUND_SHAPES = frozenset(_ROUND)
#: Wall thickness of hollow bodies by material: ceramic and stone vessels are thick-walled
#: (a mug's rim is about 5 mm), everything else thin (plastic, glass, metal, cardboard).
WALLS = {"ceramic": 0.005, "stone": 0.008}
_THIN_WALL = 0.002
#: An opening is built as a floor and upright walls on the bounding box's round or
#: rectangular footprint: what a box, a cup, a bowl, a tray or a plate is, and an
#: approximation of a flask or a funnel (a cone), a scoop (a pole) or a lidless jar of any
#: other outline. A ring's opening (a torus) goes through it: a floor would make it a cup
#: that holds what falls into it, so the simulator refuses it (:func:`unbuildable`).
THROUGH = frozenset({"torus"})


def unbuildable(shape: str, concavity: str) -> str | None:
    """Why the simulator cannot build an object of this shape and concavity, or None.

    >>> unbuildable("cylinder", "high") is None, unbuildable("torus", "medium")
    (True, "a torus's opening goes through it, and the simulator builds an opening with a floor (a cup): concavity 'medium' on a torus cannot be simulated")
    """
    if concavity == "none" or concavity not in DEPTH or shape not in THROUGH:
        return None
    return (f"a {shape}'s opening goes through it, and the simulator builds an opening with "
            f"a floor (a cup): concavity {concavity!r} on a {shape} cannot be simulated")


@dataclass(frozen=True)
class BodySpec:
    """What the simulator knows of an object: its geometry and physics, nothing else."""

    name: str
    dimensions: tuple[float, float, float]
    mass: float
    shape: str
    depth: float              # depth of the opening (m); 0 for a solid
    wall: float               # wall thickness of a hollow body (m)
    friction: float
    contact: tuple[float, float] | None
    rgba: tuple[float, float, float, float]
    #: Why the simulator cannot build it as described (:func:`unbuildable`), or None.
    unbuildable: str | None = None


def spec_of(name: str, properties: Mapping[str, str], attributes: Mapping[str, object]) -> BodySpec:
    """The body of an object with these values and attributes."""
    size, weight = properties.get("size", "small"), properties.get("weight", "light")
    dims = attributes.get("dimensions_m")
    if not isinstance(dims, Sequence) or len(dims) != 3:
        dims = (_DEFAULT_EXTENT.get(size, 0.06),) * 3
    mass = attributes.get("mass_kg")
    if not isinstance(mass, (int, float)) or mass <= 0:
        mass = _DEFAULT_MASS.get(weight, 0.1)
    colour = properties.get("color", "grey")
    alpha = 0.3 if colour == "transparent" else 1.0
    height = float(dims[2])
    return BodySpec(
        name=name,
        dimensions=(float(dims[0]), float(dims[1]), height),
        mass=float(mass),
        shape=properties.get("shape", "cuboid"),
        depth=0.0 if attributes.get("filled") is True
        else DEPTH.get(properties.get("concavity", "none"), 0.0) * height,
        wall=WALLS.get(properties.get("material", ""), _THIN_WALL),
        friction=FRICTION.get(properties.get("surface", "medium"), 0.7),
        contact=CONTACT.get(properties.get("rigidity", "hard")),
        rgba=(*COLOURS.get(colour, (0.5, 0.5, 0.5)), alpha),
        unbuildable=unbuildable(properties.get("shape", "cuboid"),
                                properties.get("concavity", "none")),
    )


def bodies_of(objects: Iterable[Mapping[str, Any]]) -> dict[str, BodySpec]:
    """Bodies by name of objects given as in the bundled environment files
    (``name``, ``properties``, ``attributes``)."""
    return {o["name"]: spec_of(o["name"], o["properties"], o.get("attributes") or {})
            for o in objects}


def _hull(points: np.ndarray, client: int) -> int:
    return pb.createCollisionShape(pb.GEOM_MESH, vertices=points.tolist(), physicsClientId=client)


def _ring(n: int = 16) -> np.ndarray:
    a = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def _solid(spec: BodySpec, client: int) -> tuple[int, int]:
    """(collision, visual) shapes of a solid body centred on its bounding box."""
    x, y, z = spec.dimensions
    shape = spec.shape
    half = [x / 2, y / 2, z / 2]
    if shape in ("cylinder", "disc", "pole"):
        return _cylinder(spec, client)
    if shape == "sphere" and abs(x - y) < 1e-6 and abs(x - z) < 1e-6:
        collision = pb.createCollisionShape(pb.GEOM_SPHERE, radius=x / 2, physicsClientId=client)
        visual = pb.createVisualShape(pb.GEOM_SPHERE, radius=x / 2, rgbaColor=spec.rgba,
                                      physicsClientId=client)
        return collision, visual
    points = _outline(shape, np.array(half))
    if points is None:  # cube, cuboid and anything box-like
        collision = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=client)
        visual = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=spec.rgba,
                                      physicsClientId=client)
        return collision, visual
    # Convex hulls have no visual shape of their own: the renderer draws the collision shape.
    return _hull(points, client), -1


def axis_of(dimensions: Sequence[float], shape: str) -> int:
    """The axis a cylinder runs along: a pole's longest side; otherwise upright unless one
    side is clearly the longest (a tube lying on the table)."""
    order = sorted(range(3), key=lambda a: -dimensions[a])
    longest, second = dimensions[order[0]], dimensions[order[1]]
    if shape == "pole" or longest > 1.5 * second:
        return order[0]
    return 2


def round_section(dimensions: Sequence[float], axis: int) -> bool:
    """Whether a cylinder along ``axis`` is round across (its two other sides within 5 %):
    Bullet's cylinder; otherwise an elliptic prism."""
    a, b = (float(dimensions[k]) for k in range(3) if k != axis)
    return abs(a - b) <= 0.05 * max(a, b)


def _cylinder(spec: BodySpec, client: int) -> tuple[int, int]:
    """A cylinder along :func:`axis_of`; a round cross-section is Bullet's cylinder, an oval
    one the convex hull of an elliptic prism (so it fills its bounding box)."""
    half = np.array(spec.dimensions) / 2
    axis = axis_of(spec.dimensions, spec.shape)
    across = [a for a in range(3) if a != axis]
    if not round_section(spec.dimensions, axis):
        ring = _ring()
        points = np.zeros((2 * len(ring), 3))
        for k, end in enumerate((-1, 1)):
            rows = slice(k * len(ring), (k + 1) * len(ring))
            points[rows, across[0]] = ring[:, 0] * half[across[0]]
            points[rows, across[1]] = ring[:, 1] * half[across[1]]
            points[rows, axis] = end * half[axis]
        return _hull(points, client), -1
    radius, length = float(min(half[across])), float(2 * half[axis])
    turn = {0: [0, math.pi / 2, 0], 1: [math.pi / 2, 0, 0], 2: [0, 0, 0]}[axis]
    orientation = pb.getQuaternionFromEuler(turn)
    collision = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=radius, height=length,
                                        collisionFrameOrientation=orientation,
                                        physicsClientId=client)
    visual = pb.createVisualShape(pb.GEOM_CYLINDER, radius=radius, length=length,
                                  visualFrameOrientation=orientation, rgbaColor=spec.rgba,
                                  physicsClientId=client)
    return collision, visual


def _outline(shape: str, half: np.ndarray) -> np.ndarray | None:
    """Vertices of the convex hull of shapes Bullet has no primitive for."""
    ring = _ring()
    if shape == "cone":  # point up
        base = np.column_stack([ring * half[:2], np.full(len(ring), -half[2])])
        return np.vstack([base, [[0, 0, half[2]]]])
    if shape == "pyramid":
        base = np.array([[sx, sy, -1] for sx in (-1, 1) for sy in (-1, 1)]) * half
        return np.vstack([base, [[0, 0, half[2]]]])
    if shape == "wedge":
        return np.array([[sx, sy, -1] for sx in (-1, 1) for sy in (-1, 1)]
                        + [[-1, sy, 1] for sy in (-1, 1)], dtype=np.float64) * half
    if shape in ("ellipsoid", "sphere"):
        rows = []
        for lat in np.linspace(-math.pi / 2, math.pi / 2, 7):
            for c, s in _ring(12):
                rows.append([math.cos(lat) * c, math.cos(lat) * s, math.sin(lat)])
        return np.array(rows) * half
    if shape == "torus":  # its outline: a flat round disc
        return np.vstack([np.column_stack([ring * half[:2], np.full(len(ring), z)])
                          for z in (-half[2], half[2])])
    if shape == "irregular":  # a lumpy convex outline that touches its bounding box
        rng = np.random.default_rng(int(1e4 * float(half.sum())))  # same dimensions, same lump
        axes = np.vstack([np.eye(3), -np.eye(3)])
        # ... resting on a base, as everyday irregular things do (a duck, a banana, a
        # towel): without one the hull stands on the single lowest lump and rolls away.
        base = np.array([[sx * 0.7, sy * 0.7, -1.0] for sx in (-1, 1) for sy in (-1, 1)])
        return np.vstack([axes, base, rng.uniform(-0.8, 0.8, (18, 3))]) * half
    return None


def _container(spec: BodySpec, client: int) -> tuple[int, int, list[tuple[float, float, float]]]:
    """A hollow body: a floor and walls (a ring of wall boxes for round footprints)."""
    x, y, z = spec.dimensions
    floor = max(z - spec.depth, 0.004)
    shapes, frames, halves = [pb.GEOM_BOX], [(0.0, 0.0, -z / 2 + floor / 2)], [
        (x / 2, y / 2, floor / 2)]
    orientations = [(0.0, 0.0, 0.0, 1.0)]
    wall_half_z = z / 2
    if spec.shape in _ROUND:
        n = 12  # PyBullet takes at most 16 shapes in one visual shape array
        wall = spec.wall
        radius = min(x, y) / 2 - wall / 2
        chord = 2 * radius * math.tan(math.pi / n) + wall
        for k in range(n):
            a = 2 * math.pi * k / n
            shapes.append(pb.GEOM_BOX)
            frames.append((radius * math.cos(a), radius * math.sin(a), 0.0))
            halves.append((wall / 2, chord / 2, wall_half_z))
            orientations.append(pb.getQuaternionFromEuler([0, 0, a]))
    else:
        wall = spec.wall
        for sx, sy, hx, hy in ((1, 0, wall / 2, y / 2), (-1, 0, wall / 2, y / 2),
                               (0, 1, x / 2, wall / 2), (0, -1, x / 2, wall / 2)):
            shapes.append(pb.GEOM_BOX)
            frames.append((sx * (x / 2 - wall / 2), sy * (y / 2 - wall / 2), 0.0))
            halves.append((hx, hy, wall_half_z))
            orientations.append((0.0, 0.0, 0.0, 1.0))
    collision = pb.createCollisionShapeArray(
        shapeTypes=shapes, halfExtents=[list(h) for h in halves],
        collisionFramePositions=[list(f) for f in frames],
        collisionFrameOrientations=[list(o) for o in orientations], physicsClientId=client)
    visual = pb.createVisualShapeArray(
        shapeTypes=shapes, halfExtents=[list(h) for h in halves],
        visualFramePositions=[list(f) for f in frames],
        visualFrameOrientations=[list(o) for o in orientations],
        rgbaColors=[list(spec.rgba)] * len(shapes), physicsClientId=client)
    return collision, visual, frames


def build(spec: BodySpec, position: Sequence[float], client: int, yaw: float = 0.0) -> int:
    """Create the body with its bounding box centred at ``position``; returns its id."""
    if spec.depth > 0:
        collision, visual, _ = _container(spec, client)
    else:
        collision, visual = _solid(spec, client)
    body = pb.createMultiBody(baseMass=spec.mass, baseCollisionShapeIndex=collision,
                              baseVisualShapeIndex=visual, basePosition=list(position),
                              baseOrientation=pb.getQuaternionFromEuler([0, 0, yaw]),
                              physicsClientId=client)
    dynamics: dict[str, float] = {"lateralFriction": spec.friction, "spinningFriction": 0.001,
                                  "rollingFriction": 0.0001}
    if spec.contact is not None:
        dynamics["contactStiffness"], dynamics["contactDamping"] = spec.contact
    pb.changeDynamics(body, -1, physicsClientId=client, **dynamics)
    if visual < 0:
        pb.changeVisualShape(body, -1, rgbaColor=list(spec.rgba), physicsClientId=client)
    return body
