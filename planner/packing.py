"""Where objects go on the tray: rectangles packed without overlap.

An object on the tray needs the rectangle its *reach* spans around its centre: how far
the object and the open hand releasing it extend (−x, +x, −y, +y; see
:func:`sim.grasps.hand_footprint`), plus ``MARGIN`` all round. A tower needs what its
widest member needs, as each object is released over the centre of the one below.
Rectangles are axis-aligned and never turned (the robot carries an object without
turning it). Objects already on the tray are fixed rectangles where they stand (their
bodies only: nothing releases them again).

:func:`pack` places the others by the bottom-left rule over candidate corners (the
tray's corner, and the corners right of and above every rectangle placed or fixed),
trying a few orders (largest area, depth, width or side first) and keeping the first
that places all. Packing is NP-hard and this is the usual constructive heuristic, so
"does not pack" means the rule found no arrangement; the plan reports it as no room.
(``rectpack`` packs the same way but cannot keep fixed rectangles, which replanning
needs.)

Coordinates are the tray frame: metres from its centre, x along its longer side.
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["Reach", "pack", "widest", "MARGIN", "EPS"]

#: Clearance kept around each rectangle (m): 2 cm between neighbours, 1 cm to the edge.
#: The hand's reach (the fingers open to 9 cm) is already inside each rectangle, so
#: neighbours' bodies stand 2 cm or more past the open fingers. Measured on the simulated
#: PR2 (breakfast, ground truth as beliefs): a place lands 0.3-4.3 cm from its slot's
#: centre (the opening fingers' push), and every object ended on the tray; 2 cm margins
#: leave room for half as many objects.
MARGIN = 0.01
#: Tolerance of the geometry (m).
EPS = 1e-9

Reach = tuple[float, float, float, float]   # from the centre: −x, +x, −y, +y (m)
_Rect = tuple[float, float, float, float]   # x0, y0, x1, y1 (from the tray's corner)


def widest(reaches) -> Reach:
    """What a tower reaches: the widest of its members each way (all around one centre)."""
    return tuple(max(v) for v in zip(*reaches))  # type: ignore[return-value]


def _overlaps(a: _Rect, b: _Rect) -> bool:
    return a[0] < b[2] - EPS and b[0] < a[2] - EPS and a[1] < b[3] - EPS and b[1] < a[3] - EPS


def _place(width: float, depth: float, size: tuple[float, float], taken: list[_Rect]
           ) -> _Rect | None:
    """The bottom-left free spot of a ``width`` x ``depth`` rectangle, or None."""
    tray_w, tray_d = size
    xs = sorted({0.0, *(r[2] for r in taken)})
    ys = sorted({0.0, *(r[3] for r in taken)})
    for y in ys:
        if y + depth > tray_d + EPS:
            break
        for x in xs:
            if x + width > tray_w + EPS:
                break
            rect = (x, y, x + width, y + depth)
            if not any(_overlaps(rect, t) for t in taken):
                return rect
    return None


def _grown(reach: Reach) -> Reach:
    return tuple(r + MARGIN for r in reach)  # type: ignore[return-value]


def pack(size: tuple[float, float], reaches: Mapping[str, Reach],
         fixed: Mapping[str, tuple[tuple[float, float], Reach]] | None = None
         ) -> dict[str, tuple[float, float]] | None:
    """Centres (tray frame) for every object of ``reaches`` on a tray of ``size`` beside
    the ``fixed`` ones (name -> (centre, reach)), or None when the rule finds no
    arrangement of them all."""
    if not reaches:
        return {}
    tray_w, tray_d = size
    fixed_rects = []
    for (cx, cy), reach in (fixed or {}).values():
        r = _grown(reach)
        fixed_rects.append((cx - r[0] + tray_w / 2, cy - r[2] + tray_d / 2,
                            cx + r[1] + tray_w / 2, cy + r[3] + tray_d / 2))
    grown = {n: _grown(r) for n, r in reaches.items()}
    sides = {n: (r[0] + r[1], r[2] + r[3]) for n, r in grown.items()}
    orders = [
        sorted(sides, key=lambda n: (-sides[n][0] * sides[n][1], n)),
        sorted(sides, key=lambda n: (-sides[n][1], -sides[n][0], n)),
        sorted(sides, key=lambda n: (-sides[n][0], -sides[n][1], n)),
        sorted(sides, key=lambda n: (-max(sides[n]), n)),
    ]
    for order in orders:
        taken = list(fixed_rects)
        centres: dict[str, tuple[float, float]] = {}
        for name in order:
            rect = _place(*sides[name], size, taken)
            if rect is None:
                break
            taken.append(rect)
            r = grown[name]
            centres[name] = (rect[0] + r[0] - tray_w / 2, rect[1] + r[2] - tray_d / 2)
        else:
            return {n: centres[n] for n in reaches}
    return None
