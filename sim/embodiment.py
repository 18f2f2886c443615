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
not give them (:data:`EMBODIED`, :func:`derivations`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, NamedTuple

from sim import limits
from sim.bodies import DEPTH, axis_of, round_section
from sim.grasps import FITS, MIN_PINCH, rim_holds

__all__ = ["size_of", "weight_of", "height_of", "base_of", "top_of", "EMBODIED", "SMALL", "LIGHT", "Derivation", "derivations", "RULES"]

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


class Derivation(NamedTuple):
    """The value the attributes give a category, and why, in words a person can check."""

    value: str
    rule: str
    #: False when the value is only a default: ``base`` and ``top`` from a shape without
    #: ``dimensions_m`` (a cylinder given no dimensions is taken to stand), which a given
    #: value may correct.
    decided: bool = True


def _m(v: float) -> str:
    return f"{v:.3g} m"


def _size(properties: Mapping[str, str], attributes: Mapping[str, Any]) -> Derivation | None:
    dims = attributes.get("dimensions_m")
    if not dims:
        return None
    concavity = properties.get("concavity", "none")
    value = size_of(dims, concavity)
    x, y, z = (float(v) for v in dims)
    largest, narrow = max(x, y, z), min(x, y)
    if value == "small":
        why = f"largest extent {_m(largest)} <= {_m(SMALL)}: it fits inside the open hand"
    elif narrow <= FITS:
        why = (f"largest extent {_m(largest)} > {_m(SMALL)}, and its narrower horizontal side "
               f"{_m(narrow)} <= {_m(FITS)}: the gripper closes across it")
    elif value == "medium":
        why = (f"narrower horizontal side {_m(narrow)} > {_m(FITS)}, but concavity "
               f"{concavity!r} has walls at least half its height: held by the rim")
    else:
        why = (f"narrower horizontal side {_m(narrow)} > {_m(FITS)} (the gripper's opening less "
               f"5 mm) and no rim to hold (concavity {concavity!r}): no grasp fits")
    return Derivation(value, f"dimensions_m {list(dims)}: {why}")


def _weight(properties: Mapping[str, str], attributes: Mapping[str, Any]) -> Derivation | None:
    mass = attributes.get("mass_kg")
    if mass is None:
        return None
    value = weight_of(mass)
    why = {"light": f"< {LIGHT} kg",
           "medium": f"from {LIGHT} kg to the arm's payload of {limits.PAYLOAD_KG} kg",
           "heavy": f"over the arm's payload of {limits.PAYLOAD_KG} kg"}[value]
    return Derivation(value, f"mass_kg {mass}: {why}")


def _height(properties: Mapping[str, str], attributes: Mapping[str, Any]) -> Derivation | None:
    dims = attributes.get("dimensions_m")
    if not dims:
        return None
    value = height_of(dims)
    sign = "<" if value == "flat" else ">="
    return Derivation(value, f"dimensions_m z {_m(float(dims[2]))} {sign} {_m(MIN_PINCH)}, "
                             "the least height the fingertips pinch")


def _geometric(rule: Callable[..., str], words: Mapping[str, str]):
    """A derivation from ``shape`` (and ``concavity``, and ``dimensions_m`` where given):
    none without a shape, only a default without dimensions."""
    def explain(properties: Mapping[str, str], attributes: Mapping[str, Any]) -> Derivation | None:
        shape = properties.get("shape")
        if shape is None:
            return None
        concavity = properties.get("concavity", "none")
        dims = attributes.get("dimensions_m") if attributes else None
        value = rule(shape, concavity, dims)
        given = f"shape {shape!r}, concavity {concavity!r}"
        if dims:
            given += f", dimensions_m {list(dims)}"
        return Derivation(value, f"{given}: {words[value]}", decided=bool(dims))
    return explain


#: The rule of each embodiment-relative category in words (its thresholds), for the schema's
#: descriptions and the answers that refuse a contradicting value.
RULES: dict[str, str] = {
    "size": (f"what the PR2's hand makes of the object: small when its largest extent is at most "
             f"{SMALL} m (it fits inside the open hand); medium when larger but a grasp fits (its "
             f"narrower horizontal side at most {FITS:.3f} m, or an open container with concavity "
             f"medium or high, held by the rim); large when no grasp fits. Derived from "
             f"dimensions_m and concavity."),
    "weight": (f"mass against the arm's {limits.PAYLOAD_KG} kg payload: light below {LIGHT} kg, "
               f"medium up to {limits.PAYLOAD_KG} kg, heavy above. Derived from mass_kg."),
    "height": (f"as it stands on the table: flat when lower than {MIN_PINCH} m (too low for the "
               f"fingertips to pinch), raised otherwise. Derived from dimensions_m."),
    "base": ("rolls when it rests on a round surface (a sphere; a cylinder, pole or disc lying "
             "along the table with a round cross-section), steady otherwise. Derived from shape, "
             "concavity and dimensions_m."),
    "top": ("level when it offers a flat face on top (boxes, a torus, standing cylinders and "
            "discs, open containers, an irregular lump no higher than half its narrower side), "
            "uneven otherwise. Derived from shape, concavity and dimensions_m."),
}

#: Every category whose value is relative to the PR2's embodiment, with the function that
#: derives it (and says why) from an object's attributes and its other values, or None
#: when what it needs is not given.
EMBODIED: dict[str, Callable[[Mapping[str, str], Mapping[str, Any]], Derivation | None]] = {
    "size": _size,
    "weight": _weight,
    "height": _height,
    "base": _geometric(base_of, {
        "rolls": "it rests on a round surface and rolls when pushed",
        "steady": "it rests on a flat face, its floor or its flattest side"}),
    "top": _geometric(top_of, {
        "level": "it offers a flat face on top", "uneven": "it offers no flat face on top"}),
}


def derivations(properties: Mapping[str, str], attributes: Mapping[str, Any] | None,
                categories: Iterable[str]) -> dict[str, Derivation]:
    """What the attributes (and ``shape`` and ``concavity`` among ``properties``) decide of the
    embodiment-relative categories among ``categories``: only those whose inputs are given.

    >>> derivations({"shape": "cube"}, {"mass_kg": 2.5}, ["weight", "size", "top"])["weight"].value
    'heavy'
    >>> sorted(derivations({"shape": "cube"}, {"mass_kg": 2.5}, ["weight", "size", "top"]))
    ['top', 'weight']
    """
    out = {}
    for name in categories:
        explain = EMBODIED.get(name)
        if explain is not None:
            found = explain(properties, attributes or {})
            if found is not None:
                out[name] = found
    return out
