"""How many objects the tray can take: the largest set of candidates that fits, exactly.

On the tray every object rests in one of three ways: in a free slot (it can be placed),
stacked on an object that is on the tray and has nothing on it, or inside an empty
container on the tray (and then nothing goes onto it). So what the tray holds is a set of
towers, one per used slot, each a chain of stacks that may end in an insert; an object
already on the tray with nothing on it can take one more. Which objects fit is a small
integer programme (scipy's HiGHS): one binary per way of resting (a slot, or an edge to
a base), at most one per object, at most one child per base and only on a base that is
itself on the tray, at most the free slots used, and levels that make every tower stand
on a slot (no cycles) and keep it within the task's ``max_tower`` objects (an object on
a base already on the tray starts one level above it). It maximises the number of
objects on the tray and, among the sets as large, the summed certainty of the
predictions they rest on.

The room is either a number of equal slots or, by default, the tray itself: then the
towers' rectangles must pack beside what already stands there (:mod:`planner.packing`).
Packing is not linear, so it is checked after each solution: the programme holds only
the towers' area, and a choice whose towers do not pack is cut off (its place and stack
ways may not all be chosen again; any choice that holds them has towers at least as
wide) and the programme solved again, until the towers pack.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp

from planner.packing import MARGIN, Reach, pack, widest
from planner.task import TrayTask

__all__ = ["Fit", "Tower", "fitting", "fixed_on_tray", "MAX_CUTS"]

#: Packing checks (and cuts) before the last choice is thinned out by hand: its smallest
#: towers dropped until the rest pack. Each check is an integer programme and a packing
#: (about 0.3 s with many stack and insert predicates: breakfast at trust 0.2 after 60 toy
#: experiments ran out of 200 and took 63 s).
MAX_CUTS = 25


@dataclass(frozen=True)
class Tower:
    """Where a tower the plan builds stands: its base's centre (tray frame), the reach of
    the whole tower, and its objects from the base up."""

    centre: tuple[float, float]
    reach: Reach
    members: tuple[str, ...]


@dataclass
class Fit:
    """The objects that fit and, when the tray's room is packed, the towers by base."""

    objects: set[str]
    towers: dict[str, Tower] = field(default_factory=dict)


def fixed_on_tray(task: TrayTask) -> dict[str, tuple[tuple[float, float], Reach]]:
    """What stands directly on the tray where it was observed: each base's centre and the
    reach of the bodies of its tower (what rests on or in it may overhang it)."""
    layout = task.layout
    body = {i.name: i.body_reach() for i in task.items}
    below = {**layout.stacked, **layout.inside}

    def base_of(name: str) -> str:
        seen = {name}
        while name in below and below[name] not in seen:
            name = below[name]
            seen.add(name)
        return name

    towers: dict[str, list[Reach]] = {}
    for name in body:
        towers.setdefault(base_of(name), []).append(body[name])
    return {name: (tuple(layout.positions[name]), widest(towers[name]))
            for name in layout.on_tray if name in layout.positions and name in body}


def _area(reach: Reach) -> float:
    return (reach[0] + reach[1] + 2 * MARGIN) * (reach[2] + reach[3] + 2 * MARGIN)


def fitting(task: TrayTask, candidates: Sequence[str], bases: Sequence[str],
            free_slots: int | None) -> Fit:
    """The largest subset of ``candidates`` that fits on the tray, given ``bases``: objects
    already on the tray that can take one more (clear), and ``free_slots`` slots, or
    (None) the tray's room packed."""
    candidates = list(candidates)
    if not candidates:
        return Fit(set())
    index = {name: i for i, name in enumerate(candidates)}
    empty_bases = [b for b in bases if b not in task.layout.inside.values()]
    top = None if task.max_tower is None else task.max_tower - 1   # the highest level
    levels = task.layout.levels()
    columns: list[tuple[str, str, str | None, float]] = []   # (kind, tool, base, certainty)
    for name in candidates:
        if task.holds("place", name):
            columns.append(("place", name, None, task.prediction("place", name).certainty))
        for base in [*candidates, *bases]:
            if base == name:
                continue
            for kind in ("stack", "insert"):
                if kind == "insert" and base in bases and base not in empty_bases:
                    continue
                if top is not None and levels.get(base, 0) >= top:
                    continue   # the tower would be taller than max_tower
                if task.holds(kind, name, base):
                    columns.append((kind, name, base, task.prediction(kind, name, base).certainty))
    n, m = len(candidates), len(columns)
    big = n + 1
    # Variables: the m ways of resting (binary), then a level per candidate (continuous).
    rows, lower, upper = [], [], []

    def row():
        return np.zeros(m + n)

    for name in candidates:                       # each object rests at most one way
        r = row()
        for k, (_, tool, _, _) in enumerate(columns):
            if tool == name:
                r[k] = 1
        rows.append(r), lower.append(0), upper.append(1)
    reach = {i.name: i.tray_reach() for i in task.items}
    fixed = fixed_on_tray(task)
    unplaced = [n for n in task.layout.on_tray if n not in fixed]   # observed, no position
    r = row()                                     # slots, or the tray's area
    for k, (kind, tool, *_rest) in enumerate(columns):
        if kind == "place":
            r[k] = 1 if free_slots is not None else _area(reach[tool])
    room = free_slots if free_slots is not None else (
        task.tray[0] * task.tray[1] - sum(_area(reach[n]) for n in unplaced)
        - sum(_area(b) for _, b in fixed.values()))
    rows.append(r), lower.append(0), upper.append(room)
    for base in [*candidates, *bases]:            # one child, on a base that is on the tray
        r = row()
        children = [k for k, c in enumerate(columns) if c[2] == base]
        if not children:
            continue
        for k in children:
            r[k] = 1
        if base in index:
            # children ≤ (placed or stacked): an inserted object takes nothing on it.
            for k, (kind, tool, _, _) in enumerate(columns):
                if tool == base and kind in ("place", "stack"):
                    r[k] -= 1
            rows.append(r), lower.append(-np.inf), upper.append(0)
        else:
            rows.append(r), lower.append(-np.inf), upper.append(1)
    for k, (kind, tool, base, _) in enumerate(columns):   # towers stand on slots
        if kind == "place":
            continue
        r = row()
        if base not in index:   # on an object already on the tray: above its level
            r[m + index[tool]], r[k] = 1, -(levels.get(base, 0) + 1)
            rows.append(r), lower.append(0), upper.append(np.inf)
            continue
        r[m + index[tool]], r[m + index[base]], r[k] = 1, -1, -big
        rows.append(r), lower.append(1 - big), upper.append(np.inf)
    if not columns:
        return Fit(set())
    weight = 1.0 / (n + 2)
    objective = np.concatenate([-(1 + weight * np.array([c[3] for c in columns])), np.zeros(n)])
    integrality = np.concatenate([np.ones(m), np.zeros(n)])
    highest = big if top is None else top
    bounds = Bounds(np.zeros(m + n), np.concatenate([np.ones(m), np.full(n, highest)]))
    towers: dict[str, Reach] = {}
    chosen: list[tuple] = []
    for _ in range(MAX_CUTS):
        result = milp(objective, constraints=LinearConstraint(np.array(rows), lower, upper),
                      integrality=integrality, bounds=bounds)
        if result.x is None:   # pragma: no cover - the empty choice is always feasible
            break
        chosen = [columns[k] for k in np.flatnonzero(np.round(result.x[:m]).astype(bool))]
        objects = {c[1] for c in chosen}
        if free_slots is not None:
            return Fit(objects)
        towers = _towers(chosen, reach)
        needs = {**towers, **{u: reach[u] for u in unplaced}}
        centres = pack(task.tray, needs, fixed)
        if centres is not None:
            return Fit(objects, _placed(towers, centres, chosen))
        cut = row()                               # not all these ways together again
        members = {m for b in towers for m in _chain(b, chosen)}
        ways = [k for k, c in enumerate(columns) if c in chosen and c[1] in members]
        cut[ways] = 1
        rows.append(cut), lower.append(-np.inf), upper.append(len(ways) - 1)
    while towers:   # the cuts ran out: thin the last choice
        smallest = min(towers, key=lambda b: (len(_chain(b, chosen)), -_area(towers[b]), b))
        dropped = set(_chain(smallest, chosen))
        chosen = [c for c in chosen if c[1] not in dropped]
        towers = _towers(chosen, reach)
        centres = pack(task.tray, {**towers, **{u: reach[u] for u in unplaced}}, fixed)
        if centres is not None:
            return Fit({c[1] for c in chosen}, _placed(towers, centres, chosen))
    return Fit({c[1] for c in chosen})


def _placed(towers: dict[str, Reach], centres: dict, chosen: list[tuple]) -> dict[str, Tower]:
    return {b: Tower(centres[b], towers[b], tuple(_chain(b, chosen))) for b in towers}


def _chain(base: str, chosen: list[tuple]) -> list[str]:
    """``base`` and what the chosen ways rest on it, one above the other."""
    above = {c[2]: c[1] for c in chosen if c[0] != "place"}
    out = [base]
    while out[-1] in above and len(out) <= len(chosen):
        out.append(above[out[-1]])
    return out


def _towers(chosen: list[tuple], reach: dict[str, Reach]) -> dict[str, Reach]:
    """Each placed base and the reach of its tower (the widest of its members each way:
    every object is released over the centre of the one below)."""
    return {c[1]: widest(reach[m] for m in _chain(c[1], chosen))
            for c in chosen if c[0] == "place"}
