"""Free slots of the tray, from its footprint and the objects' footprints.

A slot is a cell of a grid over the tray; every cell is as large as the largest footprint
of the objects that may be placed directly on the tray (its longer side by its shorter,
plus ``MARGIN`` all round), so whatever the plan puts into a slot fits there without
touching its neighbours. The grid is laid either way round on the tray and the one with
more cells is kept. A tray that holds few such cells is what makes stacking and inserting
necessary (paper 001's breakfast task). Given a number of slots instead, the tray is
divided into that many equal cells (as square as the tray allows).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from planner.task import Item

__all__ = ["cell_of", "slot_centres", "MARGIN"]

#: Clearance kept around each object in its cell (m).
MARGIN = 0.01


def cell_of(items: Iterable[Item]) -> tuple[float, float] | None:
    """(long, short) size of a cell that fits every item's footprint, or None for none."""
    sides = [sorted(i.footprint, reverse=True) for i in items]
    if not sides:
        return None
    return (max(s[0] for s in sides) + 2 * MARGIN, max(s[1] for s in sides) + 2 * MARGIN)


def _grid(tray: tuple[float, float], cell: tuple[float, float]) -> tuple[int, int, float, float]:
    """(columns along x, rows along y, cell x, cell y) of the better orientation."""
    width, depth = tray
    options = []
    for cx, cy in (cell, cell[::-1]):
        options.append((int(width // cx) * int(depth // cy), int(width // cx), int(depth // cy),
                        cx, cy))
    _, nx, ny, cx, cy = max(options, key=lambda o: (o[0], -o[3]))
    return nx, ny, cx, cy


def slot_centres(tray: tuple[float, float], items: Iterable[Item],
                 count: int | None = None) -> list[tuple[float, float]]:
    """Slot centres in the tray's frame (m from its centre, x along its longer side as
    given): derived from ``items``' footprints, or ``count`` equal cells."""
    width, depth = tray
    if count is not None:
        if count == 0:
            return []
        nx = max(1, round(math.sqrt(count * width / depth)))
        nx = min(nx, count)
        ny = math.ceil(count / nx)
        cx, cy = width / nx, depth / ny
        centres = [(-width / 2 + cx * (i + 0.5), -depth / 2 + cy * (j + 0.5))
                   for j in range(ny) for i in range(nx)]
        return centres[:count]
    cell = cell_of(items)
    if cell is None:
        return []
    nx, ny, cx, cy = _grid(tray, cell)
    # The cells are centred on the tray; any spare room is shared around the edges.
    x0 = -nx * cx / 2
    y0 = -ny * cy / 2
    return [(x0 + cx * (i + 0.5), y0 + cy * (j + 0.5)) for j in range(ny) for i in range(nx)]
