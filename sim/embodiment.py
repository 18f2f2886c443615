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

``size`` is thus what the hand makes of the object, not its extent in metres: a 30 cm
cereal box 7 cm thick is ``medium`` (held across its thickness), a 12 cm honey-wheat
drum is ``large``. The four objects of the paper's Fig. 6(e) keep the paper's values
under these rules.

``height`` is the one category akg adds to the paper's 8 (52 values become 54): with the
first recalibration, objects lying flat and lower than ``sim.grasps.MIN_PINCH`` (a
toothbrush, a spatula, a stirring rod) were the largest group of failures no category
could say (``too_thin``), capping the expressibility ceiling of carry and place in three
of four rooms. Two values keep it binary, as the cause is. Whether a rim grasp holds a
wide round container (the torque of its weight about the rim) still has no category.
"""

from __future__ import annotations

from collections.abc import Sequence

from sim import limits
from sim.bodies import DEPTH
from sim.grasps import FITS, MIN_PINCH, rim_holds

__all__ = ["size_of", "weight_of", "height_of", "SMALL", "LIGHT"]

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
