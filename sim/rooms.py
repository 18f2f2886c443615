"""Rooms drawn from physical priors, for judging what was learned where nothing was tuned.

:func:`generate_room` draws a room of everyday-like objects from a seed: a shape of the
schema's 12, the dimensions that shape takes, an opening (none, a tray's, a bowl's, a
cup's or a box's) where the simulator builds one, a material, and from the material the
mass (its density over the body's volume, or over the walls of a container), the
rigidity and the surface. The values relative to the PR2 (``size``, ``weight``,
``height``, ``base``, ``top``) are then **derived** from those attributes by
:mod:`sim.embodiment`, never chosen, and no draw reads an affordance label: which object
affords what is left to the simulator's calibration (:mod:`sim.calibration`).

The priors (ranges in metres and kilograms):

| shape | weight of the draw | dimensions (``e``: the footprint's extent, log-uniform 0.03–0.35) |
|---|---|---|
| cuboid | 18 | ``e`` × 0.3–1 ``e`` × 0.1–1.5 ``e`` (books, blocks, boxes, bars) |
| cylinder | 18 | diameter ``e``, height 0.3–3 ``e`` (cans, bottles, jars, cups) |
| cube | 7 | ``e`` each side, at most 0.3 |
| sphere | 7 | diameter ``e``, at most 0.3 |
| ellipsoid | 6 | ``e`` × 0.6–1 ``e`` × 0.5–1 ``e`` (eggs, fruit, soap) |
| pole | 10 | 0.12–0.45 long, 0.008–0.05 thick, lying (pens, brushes, rods, handles) |
| disc | 8 | diameter ``e`` of at least 0.04, 0.003–0.04 high (plates, coasters, lids) |
| cone, pyramid | 4, 3 | footprint ``e``, 0.6–2 ``e`` high |
| wedge | 4 | ``e`` × 0.4–1 ``e`` × 0.3–0.8 ``e`` (doorstops) |
| torus | 3 | diameter ``e``, 0.15–0.4 ``e`` high, solid (the simulator builds no hole) |
| irregular | 12 | ``e`` × 0.5–1 ``e`` × 0.2–1 ``e`` (plush toys, sponges, towels) |

A cuboid, cube, cylinder or sphere is a container with probability 0.4 (a disc with 0.3,
always ``low``: a plate): ``low`` (a tray, 0.08–0.25 ``e`` high), ``medium`` (a bowl,
0.3–0.6 ``e``) or ``high`` (a cup, box or basket, 0.6–1.6 ``e``), in equal parts. A
container's mass is its walls' (the floor and the sides, 2 mm thick, ceramic 5 mm, stone
8 mm, as :mod:`sim.bodies` builds them) and a solid's its volume's at the material's
density, times a fill (log-uniform 0.1–1) for materials everyday solids are often hollow
in (plastic, metal, glass, rubber, silicone, cardboard: a bottle, a ball, a tin) and for
anything over 12 cm (a loaf, a plush toy). Masses are kept within 5 g–5 kg. Only glass
and plastic are drawn transparent.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from sim.bodies import COLOURS, DEPTH, WALLS
from sim.embodiment import EMBODIED, derivations

__all__ = ["generate_room", "object_with", "SHAPES", "MATERIALS"]

SHAPES = {"cuboid": 18, "cylinder": 18, "cube": 7, "sphere": 7, "ellipsoid": 6, "pole": 10,
          "disc": 8, "cone": 4, "pyramid": 3, "wedge": 4, "torus": 3, "irregular": 12}
#: material: (weight of the draw, density range kg/m³, often hollow)
MATERIALS = {
    "plastic": (25, (900, 1400), True), "organic": (15, (300, 1100), False),
    "metal": (10, (2700, 7800), True), "glass": (8, (2400, 2600), True),
    "ceramic": (8, (2000, 2400), False), "paper": (4, (600, 900), False),
    "cardboard": (6, (150, 700), True), "fabric": (6, (80, 400), False),
    "rubber": (5, (900, 1300), True), "foam": (5, (25, 120), False),
    "stone": (3, (2400, 2800), False), "silicone": (5, (1000, 1300), True),
}
_CONTAINERS = ("cuboid", "cube", "cylinder", "sphere")
#: Share of the bounding box a solid of the shape fills.
_FILL = {"cube": 1.0, "cuboid": 1.0, "cylinder": math.pi / 4, "pole": math.pi / 4,
         "disc": math.pi / 4, "sphere": math.pi / 6, "ellipsoid": math.pi / 6,
         "cone": math.pi / 12, "pyramid": 1 / 3, "wedge": 0.5, "torus": 0.45,
         "irregular": 0.5}
_NOUNS = {"cuboid": "block", "cylinder": "canister", "cube": "cube", "sphere": "ball",
          "ellipsoid": "egg", "pole": "rod", "disc": "disc", "cone": "cone",
          "pyramid": "pyramid", "wedge": "wedge", "torus": "ring", "irregular": "lump"}
_VESSELS = {"low": "tray", "medium": "bowl", "high": "cup"}
_MASS = (0.005, 5.0)
#: A solid larger than this (m) any way is seldom solid through (a loaf, a plush toy).
_BIG = 0.12


def _log_uniform(rng: np.random.Generator, low: float, high: float) -> float:
    return float(math.exp(rng.uniform(math.log(low), math.log(high))))


def _pick(rng: np.random.Generator, weights: Mapping[str, float]) -> str:
    names = list(weights)
    p = np.array([weights[n] for n in names], dtype=float)
    return names[int(rng.choice(len(names), p=p / p.sum()))]


def _geometry(rng: np.random.Generator, shape: str) -> tuple[list[float], str]:
    """(dimensions x, y, z, concavity) of one object of ``shape``."""
    e = _log_uniform(rng, 0.03, 0.35)
    concavity = "none"
    if shape in _CONTAINERS and rng.random() < 0.4:
        concavity = str(rng.choice(["low", "medium", "high"]))
    elif shape == "disc" and rng.random() < 0.3:
        concavity = "low"
    if concavity != "none" and shape != "disc":
        depth = {"low": (0.08, 0.25), "medium": (0.3, 0.6), "high": (0.6, 1.6)}[concavity]
        wide = e if shape != "cuboid" else e * rng.uniform(0.5, 1.0)
        z = e * rng.uniform(*depth)
        return [e, wide if shape == "cuboid" else e, max(z, 0.01)], concavity
    if shape == "cuboid":
        dims = [e, e * rng.uniform(0.3, 1.0), e * _log_uniform(rng, 0.1, 1.5)]
    elif shape == "cylinder":
        dims = [e, e, e * _log_uniform(rng, 0.3, 3.0)]
    elif shape in ("cube", "sphere"):
        side = min(e, 0.3)
        dims = [side, side, side]
    elif shape == "ellipsoid":
        dims = [e, e * rng.uniform(0.6, 1.0), e * rng.uniform(0.5, 1.0)]
    elif shape == "pole":
        thick = _log_uniform(rng, 0.008, 0.05)
        dims = [rng.uniform(0.12, 0.45), thick, thick]
    elif shape == "disc":
        side = max(e, 0.04)
        dims = [side, side, _log_uniform(rng, 0.003, 0.04)]
    elif shape in ("cone", "pyramid"):
        dims = [e, e, e * rng.uniform(0.6, 2.0)]
    elif shape == "wedge":
        dims = [e, e * rng.uniform(0.4, 1.0), e * rng.uniform(0.3, 0.8)]
    elif shape == "torus":
        dims = [e, e, e * rng.uniform(0.15, 0.4)]
    else:  # irregular
        dims = [e, e * rng.uniform(0.5, 1.0), e * rng.uniform(0.2, 1.0)]
    return [min(max(float(d), 0.003), 0.45) for d in dims], concavity


def _mass(rng: np.random.Generator, shape: str, dims: list[float], concavity: str,
          material: str) -> float:
    _, (low, high), hollow = MATERIALS[material]
    density = rng.uniform(low, high)
    x, y, z = dims
    if concavity != "none":
        wall = WALLS.get(material, 0.002)
        round_ = shape in ("cylinder", "sphere", "disc")
        perimeter = math.pi * x if round_ else 2 * (x + y)
        floor = (math.pi * x * y / 4) if round_ else x * y
        volume = wall * (floor + perimeter * z * DEPTH[concavity])
    else:
        big = max(dims) > _BIG
        fill = _log_uniform(rng, 0.1, 1.0) if hollow or big else 1.0
        volume = x * y * z * _FILL[shape] * fill
    return float(min(max(density * volume, _MASS[0]), _MASS[1]))


def _material_values(rng: np.random.Generator, material: str) -> dict[str, str]:
    if material in ("fabric", "foam"):
        rigidity = "soft"
    elif material in ("rubber", "silicone"):
        rigidity = str(rng.choice(["soft", "medium"]))
    elif material in ("paper", "cardboard"):
        rigidity = "medium"
    elif material == "organic":
        rigidity = str(rng.choice(["soft", "medium", "hard"]))
    else:
        rigidity = "hard"
    if material in ("rubber", "silicone", "fabric", "foam"):
        surface = "rough"
    elif material in ("glass", "metal", "ceramic", "plastic"):
        surface = str(rng.choice(["smooth", "medium"], p=[0.6, 0.4]))
    else:
        surface = str(rng.choice(["medium", "rough"]))
    return {"rigidity": rigidity, "surface": surface}


def generate_room(seed: int, objects: int = 14, name: str | None = None) -> dict[str, Any]:
    """An environment document (as ``data/environments/*.json``) of ``objects`` objects
    drawn from the priors above with this seed; the same seed gives the same room."""
    rng = np.random.default_rng(seed)
    items, names = [], set()
    while len(items) < objects:
        shape = _pick(rng, SHAPES)
        dims, concavity = _geometry(rng, shape)
        material = _pick(rng, {m: w for m, (w, _, _) in MATERIALS.items()})
        mass = _mass(rng, shape, dims, concavity, material)
        colours = [c for c in COLOURS if c != "transparent" or material in ("glass", "plastic")]
        colour = str(rng.choice(colours))
        properties = {"color": colour, "material": material,
                      **_material_values(rng, material), "concavity": concavity,
                      "shape": shape}
        attributes = {"dimensions_m": [round(d, 4) for d in dims], "mass_kg": round(mass, 4)}
        derived = derivations(properties, attributes, EMBODIED)
        properties.update({c: d.value for c, d in derived.items()})
        noun = _VESSELS[concavity] if concavity != "none" else _NOUNS[shape]
        label = f"{colour.title()} {material.title()} {noun.title()}"
        k = 2
        unique = label
        while unique in names:
            unique, k = f"{label} {k}", k + 1
        names.add(unique)
        items.append({"name": unique, "properties": properties, "attributes": attributes})
    return {"name": name or f"generated-{seed}",
            "description": f"Drawn by sim.rooms.generate_room from seed {seed}: {objects} "
                           "objects from physical priors, their embodiment-relative values "
                           "derived from their attributes.",
            "objects": items}


def object_with(values: Mapping[str, str | Sequence[str]], seed: int = 0,
                tries: int = 20_000) -> dict[str, Any] | None:
    """An object with these qualitative values and attributes consistent with them: drawn
    from the priors above restricted to the allowed shapes, materials, colours and
    concavities, and kept only when its rigidity, surface and the values derived from its
    attributes (``size``, ``weight``, ... by :mod:`sim.embodiment`) are allowed too:
    rejection sampling from the priors conditioned on the values. A category maps to one
    value or to the values any of which will do (``IdealRequest.alternatives``); one it
    does not name is left as drawn. ``{"properties", "attributes"}``, or None when
    ``tries`` draws found none (the values are then unlikely or impossible together under
    the priors: a heavy foam ball, a cube that rolls)."""
    allowed = {c: {v} if isinstance(v, str) else set(v) for c, v in values.items()}
    rng = np.random.default_rng(seed)
    shapes = {k: w for k, w in SHAPES.items() if k in allowed.get("shape", SHAPES)}
    materials = {m: w for m, (w, _, _) in MATERIALS.items()
                 if m in allowed.get("material", MATERIALS)}
    colours = sorted(set(allowed.get("color", COLOURS)) & set(COLOURS))
    if not shapes or not materials or not colours:
        return None

    def fits(category: str, value: str) -> bool:
        return category not in allowed or value in allowed[category]

    for _ in range(tries):
        shape, material = _pick(rng, shapes), _pick(rng, materials)
        colour = str(rng.choice(colours))
        if colour == "transparent" and material not in ("glass", "plastic"):
            continue
        dims, concavity = _geometry(rng, shape)
        given = _material_values(rng, material)
        if not fits("concavity", concavity) or not all(fits(c, v) for c, v in given.items()):
            continue
        mass = _mass(rng, shape, dims, concavity, material)
        properties = {"color": colour, "material": material, **given,
                      "concavity": concavity, "shape": shape}
        attributes = {"dimensions_m": [round(d, 4) for d in dims], "mass_kg": round(mass, 4)}
        derived = {c: d.value for c, d in derivations(properties, attributes, EMBODIED).items()}
        if all(fits(c, v) for c, v in derived.items()):
            chosen = {c: next(iter(sorted(v))) for c, v in allowed.items()}
            return {"properties": {**chosen, **properties, **derived}, "attributes": attributes}
    return None
