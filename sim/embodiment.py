"""The qualitative values that depend on the robot's embodiment, from an object's
physical attributes (paper 001, Fig. 6: values are "relative to the robot embodiment").

| category | value | rule (PR2: 9 cm gripper opening, 1.8 kg payload per arm) |
|---|---|---|
| size | small | fits inside the open hand: largest extent <= 0.08 m |
| size | medium | larger, but a grasp of :mod:`sim.grasps` fits: narrower horizontal side <= 0.085 m (the opening less 5 mm), or an open container whose walls rise at least half its height (held by the rim) |
| size | large | no grasp fits: wider than the hand every way and no rim to hold |
| weight | light | mass < 0.15 kg |
| weight | medium | 0.15 kg <= mass <= 1.8 kg: within the arm's payload |
| weight | heavy | mass > 1.8 kg: over the payload |
| height | flat | lower than ``sim.grasps.MIN_PINCH`` (0.022 m) as it stands: too low for the fingertips to pinch |
| height | raised | anything higher |
| concavity | none / low / medium / high | the opening's depth, none or 20 / 50 / 85 % of the height (how :mod:`sim.bodies` builds it) |
| base | rolls | it rests on a round surface, so the push of an opening gripper rolls it away: a sphere, or a cylinder, pole or disc lying along the table (:func:`sim.bodies.axis_of`) with a round cross-section (:func:`sim.bodies.round_section`) |
| base | steady | anything else: boxes, standing cylinders and discs, cones, pyramids, wedges, irregular outlines (built on a base), ellipsoids and oval sections (resting on their flattest side), every open container (built on a floor) |
| top | level | a flat face on top to put something on: boxes, a torus, standing cylinders and discs, open containers (their rim and floor), an irregular lump no higher than half its narrower side (a folded towel) |
| top | uneven | no such face: spheres, ellipsoids, anything lying round, the point of a cone or pyramid, a wedge's slope, a higher irregular lump |

``size`` is thus what the hand makes of the object, not its extent in metres: a 30 cm
cereal box 7 cm thick is ``medium`` (held across its thickness), a 12 cm honey-wheat
drum is ``large``. The four objects of the paper's Fig. 6(e) keep the paper's values
under these rules.

``height`` is the one category akg adds to the paper's 8 (52 values become 54): with the
first recalibration, objects lying flat and lower than ``sim.grasps.MIN_PINCH`` (a
toothbrush, a spatula, a stirring rod) were the largest group of failures no category
could say (``too_thin``), capping the expressibility ceiling of carry and place in three
of four rooms. Two values keep it binary, as the cause is. Whether a rim grasp holds a
wide round container (the torque of its weight about the rim) has no category; every
bundled container held by its rim is carried.

``base`` and ``top`` are akg's second extension (58 values in 11 categories): whether an
object rolls away when let go (``rolled_off``, the largest group of failures in every
bundled room) and whether anything stays on top of it were said only by ``shape``, a
nominal category of 12 values that the salience rule leaves unconstrained whenever the
demonstrations show several shapes (6 place demonstrations show 4). Both follow from the
shape and the pose :mod:`sim.bodies` builds, so they are derived where an object does
not give them (:data:`DERIVED`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from sim import limits
from sim.bodies import DEPTH, axis_of, round_section
from sim.grasps import FITS, MIN_PINCH, rim_holds

__all__ = ["size_of", "weight_of", "height_of", "base_of", "top_of", "derived_values",
           "DERIVED", "SMALL", "LIGHT"]

SMALL = 0.08
LIGHT = 0.15


def size_of(dimensions: Sequence[float], concavity: str = "none") -> str:
    x, y, z = (float(v) for v in dimensions)
    if max(x, y, z) <= SMALL:
        return "small"
    if min(x, y) <= FITS or rim_holds(DEPTH.get(concavity, 0.0)):
        return "medium"
    return "large"


def weight_of(mass_kg: float) -> str:
    if mass_kg < LIGHT:
        return "light"
    return "medium" if mass_kg <= limits.PAYLOAD_KG else "heavy"


def height_of(dimensions: Sequence[float]) -> str:
    return "flat" if float(dimensions[2]) < MIN_PINCH else "raised"


def _lying(shape: str, dimensions: Sequence[float] | None) -> int | None:
    """The axis a round-sectioned solid (cylinder, pole, disc) lying along the table runs
    along, or None when it stands: a pole always lies, the others when one side is clearly
    the longest (:func:`sim.bodies.axis_of`)."""
    if dimensions is None:
        return 0 if shape == "pole" else None
    axis = axis_of([float(v) for v in dimensions], shape)
    return None if axis == 2 else axis


def base_of(shape: str, concavity: str = "none",
            dimensions: Sequence[float] | None = None) -> str:
    """``rolls`` when the object rests on a round surface, so the push of an opening
    gripper rolls it away: a sphere, or a cylinder, pole or disc lying along the table with
    a round cross-section; else ``steady`` (an ellipsoid or an oval section rests on its
    flattest side, an open container on its floor).

    >>> base_of("sphere"), base_of("cylinder", dimensions=[0.06, 0.06, 0.15])
    ('rolls', 'steady')
    >>> base_of("pole", dimensions=[0.2, 0.03, 0.03]), base_of("pole", dimensions=[0.2, 0.06, 0.04])
    ('rolls', 'steady')
    """
    if concavity != "none":
        return "steady"
    if shape == "sphere":
        return "rolls"
    if shape in ("cylinder", "pole", "disc"):
        axis = _lying(shape, dimensions)
        if axis is not None and (dimensions is None or round_section(dimensions, axis)):
            return "rolls"
    return "steady"


def top_of(shape: str, concavity: str = "none",
           dimensions: Sequence[float] | None = None) -> str:
    """``level`` when the object offers a flat face on top to put something on, else
    ``uneven``: boxes, a torus, standing cylinders and discs and open containers (rim and
    floor) are level; spheres, ellipsoids, cones, pyramids, wedges and anything lying round
    are not; an irregular lump is level when it is flat, no higher than half its narrower
    side (a folded towel), and uneven otherwise (a duck, a banana).

    >>> top_of("cube"), top_of("cone"), top_of("irregular"), top_of("cone", "high")
    ('level', 'uneven', 'uneven', 'level')
    """
    if concavity != "none" or shape in ("cube", "cuboid", "torus"):
        return "level"
    if shape in ("cylinder", "pole", "disc"):
        return "uneven" if _lying(shape, dimensions) is not None else "level"
    if shape == "irregular" and dimensions is not None:
        x, y, z = (float(v) for v in dimensions)
        return "level" if z <= 0.5 * min(x, y) else "uneven"
    return "uneven"


def _from_geometry(rule: Callable[..., str]) -> Callable[[Mapping[str, str], Mapping[str, Any]],
                                                       str | None]:
    def derive(properties: Mapping[str, str], attributes: Mapping[str, Any]) -> str | None:
        shape = properties.get("shape")
        if shape is None:
            return None
        dimensions = attributes.get("dimensions_m") if attributes else None
        return rule(shape, properties.get("concavity", "none"), dimensions)
    return derive


#: The categories whose value follows from an object's other values and attributes, so an
#: object that does not give one gets it derived (from ``shape``, ``concavity`` and, where
#: given, ``dimensions_m``): clients and environment files written for the 9-category
#: schema keep working.
DERIVED: dict[str, Callable[[Mapping[str, str], Mapping[str, Any]], str | None]] = {
    "base": _from_geometry(base_of),
    "top": _from_geometry(top_of),
}


def derived_values(properties: Mapping[str, str], attributes: Mapping[str, Any] | None,
                   categories: Iterable[str]) -> dict[str, str]:
    """The values of the :data:`DERIVED` categories among ``categories`` that
    ``properties`` leaves out and its shape can say.

    >>> derived_values({"shape": "sphere"}, {}, ["shape", "base", "top"])
    {'base': 'rolls', 'top': 'uneven'}
    """
    out = {}
    for name in categories:
        if name in DERIVED and name not in properties:
            value = DERIVED[name](properties, attributes or {})
            if value is not None:
                out[name] = value
    return out
