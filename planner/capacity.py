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
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp

from planner.task import TrayTask

__all__ = ["fitting"]


def fitting(task: TrayTask, candidates: Sequence[str], bases: Sequence[str],
            free_slots: int) -> set[str]:
    """The largest subset of ``candidates`` that fits on the tray, given ``bases``: objects
    already on the tray that can take one more (clear), and ``free_slots`` slots."""
    candidates = list(candidates)
    if not candidates:
        return set()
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
    r = row()                                     # slots
    for k, (kind, *_rest) in enumerate(columns):
        if kind == "place":
            r[k] = 1
    rows.append(r), lower.append(0), upper.append(free_slots)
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
        return set()
    weight = 1.0 / (n + 2)
    objective = np.concatenate([-(1 + weight * np.array([c[3] for c in columns])), np.zeros(n)])
    integrality = np.concatenate([np.ones(m), np.zeros(n)])
    highest = big if top is None else top
    bounds = Bounds(np.zeros(m + n), np.concatenate([np.ones(m), np.full(n, highest)]))
    result = milp(objective, constraints=LinearConstraint(np.array(rows), lower, upper),
                  integrality=integrality, bounds=bounds)
    if result.x is None:   # pragma: no cover - the empty choice is always feasible
        return set()
    chosen = np.round(result.x[:m]).astype(bool)
    return {columns[k][1] for k in np.flatnonzero(chosen)}
