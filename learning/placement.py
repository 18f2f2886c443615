"""Where to put an object down on a surface (paper 004, ch. 4.3): occupancy grids, signed
distance fields, the nearest-to-the-hand heuristic and a learned place density.

A surface is a rectangle ``size`` = (width along its x, depth along its y) in metres, in
its own frame: the origin at its centre, axes along its sides. What stands on it is a list
of :class:`Footprint` (axis-aligned rectangles, or discs for round objects).

- **Occupancy** (:func:`surface_map`): a grid of square cells of side ``resolution``
  laid centred on the surface. A cell is *valid* when its centre lies on the surface
  (condition C1) and outside every footprint (C2). The thesis lays 24 × 24 cells over
  1 m² (4.2 cm cells); akg scales the grid to the surface at :data:`RESOLUTION` (1 cm):
  a place lands 0.3-4.3 cm from its target in the simulator and the tray's packing keeps
  1 cm margins, so 4 cm cells would waste most of a 45 × 32 cm tray (a table is
  150 × 100 cells, a tray 45 × 32).
- **Signed distance field**: negative in valid cells, positive in invalid ones; its
  magnitude is the Euclidean distance from the cell's centre to the centre of the nearest
  cell of the other kind, less half a cell (exact where that cell is along an axis, the
  boundary then lying midway; along a diagonal it overstates the distance by up to
  0.3 cells). Off the grid counts as invalid. A map without any valid cell has no
  boundary: its field is +inf.
- **Heuristic** (:func:`heuristic`, the thesis's baseline): of the points where the
  object fits, the one nearest the robot's hand. The thesis's test "−SDF at least the
  object's half-footprint" is the test for a disc; akg's objects, and the open hand that
  releases them, are axis-aligned rectangles (off centre for a rim grasp: the robot never
  turns what it carries), so the same condition is tested on the rectangle itself: it
  lies on the surface and meets no footprint (:func:`fits`, exact geometry at each cell's
  centre). For a disc of radius r the two agree up to a cell.
- **Learned density** (:class:`PlaceDensity`): a Gaussian mixture over past successful
  placements of one object kind on that surface (scikit-learn ``GaussianMixture``,
  1 to :data:`MAX_COMPONENTS` components chosen by BIC, at most one per
  :data:`MIN_PER_COMPONENT` placements), multiplied by the mask of points where the
  object fits and normalised over them: no mass lies in an invalid cell. The executor
  takes the most likely such point (:func:`choose`); with fewer than
  :data:`MIN_PLACEMENTS` past placements it takes the heuristic's point (and says
  ``heuristic``).
- **Valid-placement rate** (:func:`valid_rate`, the thesis's Algorithm 1): the share of
  predicted points that fall on the surface and outside every footprint, read on a grid
  :data:`FINE` times finer (the thesis: 240 × 240 beside its 24 × 24);
  ``reach`` given, the object's whole footprint must be clear there (tested at the point
  itself, not at its pixel's centre).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from learning.errors import InvalidParameter

__all__ = ["Footprint", "SurfaceMap", "PlaceDensity", "Placement", "surface_map", "fits",
           "heuristic", "choose", "valid_rate", "RESOLUTION", "FINE", "MIN_PLACEMENTS"]

#: Side of a cell (m).
RESOLUTION = 0.01
#: Algorithm 1 reads validity on a grid this many times finer.
FINE = 10
MAX_COMPONENTS = 6
MIN_PER_COMPONENT = 3
#: Fewer past placements than this give no learned density (the heuristic decides).
MIN_PLACEMENTS = 3
#: Added to each component's variances (m²): a placement's own precision, 1 cm; it keeps
#: a mixture of a few coincident placements from collapsing to a point.
REG_COVAR = 1e-4
#: Resolutions accepted (m).
RESOLUTION_RANGE = (0.001, 0.1)

Reach = tuple[float, float, float, float]   # from the centre: −x, +x, −y, +y (m)


@dataclass(frozen=True)
class Footprint:
    """What an object covers of the surface: a rectangle of half sides ``half`` around
    ``centre`` (surface frame, m), or the ellipse inscribed in it when ``round``."""

    centre: tuple[float, float]
    half: tuple[float, float]
    round: bool = False
    name: str | None = None

    def covers(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        dx = (x - self.centre[0]) / max(self.half[0], 1e-12)
        dy = (y - self.centre[1]) / max(self.half[1], 1e-12)
        if self.round:
            return dx * dx + dy * dy <= 1.0
        return (np.abs(dx) <= 1.0) & (np.abs(dy) <= 1.0)


@dataclass(frozen=True)
class SurfaceMap:
    """The grid of one surface: ``valid[j, i]`` is the cell at column i (x) and row j (y)."""

    size: tuple[float, float]
    resolution: float
    valid: np.ndarray
    sdf: np.ndarray
    #: What stands on the surface (None: a grid given cell by cell, without geometry).
    footprints: tuple[Footprint, ...] | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.valid.shape   # (rows along y, columns along x)

    def xs(self) -> np.ndarray:
        nx = self.valid.shape[1]
        return (np.arange(nx) - (nx - 1) / 2) * self.resolution

    def ys(self) -> np.ndarray:
        ny = self.valid.shape[0]
        return (np.arange(ny) - (ny - 1) / 2) * self.resolution

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """The cells' centres as two (rows, columns) arrays of x and y."""
        return np.meshgrid(self.xs(), self.ys())

    def cell(self, point: Sequence[float]) -> tuple[int, int] | None:
        """(row, column) of the cell holding ``point``, or None off the grid."""
        ny, nx = self.valid.shape
        i = math.floor(float(point[0]) / self.resolution + nx / 2)
        j = math.floor(float(point[1]) / self.resolution + ny / 2)
        return (j, i) if 0 <= i < nx and 0 <= j < ny else None

    def point(self, cell: tuple[int, int]) -> tuple[float, float]:
        j, i = cell
        return (float(self.xs()[i]), float(self.ys()[j]))


def _check_resolution(resolution: float) -> None:
    low, high = RESOLUTION_RANGE
    if not (isinstance(resolution, (int, float)) and low <= resolution <= high):
        raise InvalidParameter(f"resolution must be in [{low}, {high}] m, not {resolution!r}",
                               field="resolution")


def signed_distance(valid: np.ndarray, resolution: float) -> np.ndarray:
    """The signed distance field of a validity grid (module docstring): negative inside
    valid cells, positive outside, off the grid invalid.

    >>> sdf = signed_distance(np.ones((3, 3), bool), 1.0)
    >>> float(sdf[1, 1]), float(sdf[0, 0])
    (-1.5, -0.5)
    """
    from scipy.ndimage import distance_transform_edt

    valid = np.asarray(valid, dtype=bool)
    padded = np.pad(valid, 1, constant_values=False)
    out = np.empty(valid.shape, dtype=float)
    if not valid.any():
        out.fill(math.inf)
        return out
    # Distance from each valid cell to the nearest invalid one (the pad included), and
    # from each invalid cell to the nearest valid one.
    inside = distance_transform_edt(padded)[1:-1, 1:-1]
    outside = distance_transform_edt(~padded)[1:-1, 1:-1]
    out[valid] = -(inside[valid] - 0.5) * resolution
    out[~valid] = (outside[~valid] - 0.5) * resolution
    return out


def surface_map(size: Sequence[float], footprints: Sequence[Footprint] = (),
                resolution: float = RESOLUTION) -> SurfaceMap:
    """The occupancy grid and signed distance field of a ``size`` surface holding
    ``footprints`` (module docstring)."""
    _check_resolution(resolution)
    width, depth = (float(v) for v in size)
    if not (width > 0 and depth > 0):
        raise InvalidParameter(f"a surface's size must be positive, not {tuple(size)}",
                               field="size")
    nx, ny = math.ceil(width / resolution - 1e-9), math.ceil(depth / resolution - 1e-9)
    xs = (np.arange(nx) - (nx - 1) / 2) * resolution
    ys = (np.arange(ny) - (ny - 1) / 2) * resolution
    x, y = np.meshgrid(xs, ys)
    valid = (np.abs(x) <= width / 2 + 1e-12) & (np.abs(y) <= depth / 2 + 1e-12)
    for footprint in footprints:
        valid &= ~footprint.covers(x, y)
    return SurfaceMap((width, depth), float(resolution), valid, signed_distance(valid, resolution),
                      tuple(footprints))


def _offsets(low: float, high: float, resolution: float) -> tuple[int, int]:
    """The cell offsets k whose cells (centre k·res, side res) overlap [−low, high]."""
    first = math.ceil(-low / resolution - 0.5 + 1e-9)
    last = math.floor(high / resolution + 0.5 - 1e-9)
    return first, last


def fits(grid: SurfaceMap, reach: Reach) -> np.ndarray:
    """Where (at which cells' centres) an object whose footprint reaches ``reach`` (−x, +x,
    −y, +y from its centre) can stand.

    For a map built by :func:`surface_map` the test is exact geometry: the rectangle lies
    on the surface and meets no footprint (rectangles, or ellipses: scaling the axes
    makes an ellipse a unit circle and keeps the rectangle a rectangle). A validity grid
    given without its footprints is tested cell by cell: every cell the rectangle
    overlaps is valid (off the grid is not)."""
    if any(r < 0 for r in reach):
        raise InvalidParameter(f"a reach is a distance, not {tuple(reach)}", field="reach")
    if grid.footprints is not None:
        return _fits_exact(grid, reach)
    res = grid.resolution
    x0, x1 = _offsets(reach[0], reach[1], res)
    y0, y1 = _offsets(reach[2], reach[3], res)
    ny, nx = grid.valid.shape
    # A summed-area table of invalid cells, the outside padded as invalid.
    pad_x, pad_y = max(-x0, x1, 0) + 1, max(-y0, y1, 0) + 1
    bad = np.pad(~grid.valid, ((pad_y, pad_y), (pad_x, pad_x)), constant_values=True)
    table = np.zeros((bad.shape[0] + 1, bad.shape[1] + 1), dtype=np.int64)
    table[1:, 1:] = bad.cumsum(0).cumsum(1)
    rows = np.arange(ny)[:, None] + pad_y
    cols = np.arange(nx)[None, :] + pad_x
    r0, r1, c0, c1 = rows + y0, rows + y1 + 1, cols + x0, cols + x1 + 1
    count = table[r1, c1] - table[r0, c1] - table[r1, c0] + table[r0, c0]
    return count == 0


def _fits_exact(grid: SurfaceMap, reach: Reach, at: tuple[np.ndarray, np.ndarray] | None = None
                ) -> np.ndarray:
    x, y = grid.centres() if at is None else at
    width, depth = grid.size
    tol = 1e-9
    ok = (x - reach[0] >= -width / 2 - tol) & (x + reach[1] <= width / 2 + tol) & \
        (y - reach[2] >= -depth / 2 - tol) & (y + reach[3] <= depth / 2 + tol)
    for f in grid.footprints:
        (fx, fy), (hx, hy) = f.centre, f.half
        x0, x1, y0, y1 = x - reach[0], x + reach[1], y - reach[2], y + reach[3]
        if f.round:
            # The rectangle's nearest point to the ellipse's centre, in axes scaled so the
            # ellipse is the unit circle.
            nx = (np.clip(fx, x0, x1) - fx) / max(hx, 1e-12)
            ny = (np.clip(fy, y0, y1) - fy) / max(hy, 1e-12)
            meets = nx * nx + ny * ny < 1.0 - tol
        else:
            meets = (x0 < fx + hx - tol) & (x1 > fx - hx + tol) & \
                (y0 < fy + hy - tol) & (y1 > fy - hy + tol)
        ok &= ~meets
    return ok


def heuristic(grid: SurfaceMap, reach: Reach, hand: Sequence[float],
              allowed: np.ndarray | None = None) -> tuple[float, float] | None:
    """The point (surface frame) nearest ``hand`` where the object fits (and, with
    ``allowed``, that mask allows), or None."""
    mask = fits(grid, reach)
    if allowed is not None:
        mask &= allowed
    if not mask.any():
        return None
    x, y = grid.centres()
    distance = np.hypot(x - float(hand[0]), y - float(hand[1]))
    distance[~mask] = np.inf
    cell = np.unravel_index(int(np.argmin(distance)), distance.shape)
    return grid.point((int(cell[0]), int(cell[1])))


@dataclass(frozen=True)
class PlaceDensity:
    """A Gaussian mixture over past successful placements (surface frame, m)."""

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    count: int

    @classmethod
    def fit(cls, points: Sequence[Sequence[float]], *, seed: int = 0) -> PlaceDensity | None:
        """The mixture with the best BIC, or None for fewer than :data:`MIN_PLACEMENTS`."""
        from sklearn.mixture import GaussianMixture

        data = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(data) < MIN_PLACEMENTS:
            return None
        if not np.isfinite(data).all():
            raise InvalidParameter("placements must be finite points", field="placements")
        best, best_bic = None, math.inf
        top = max(1, min(MAX_COMPONENTS, len(data) // MIN_PER_COMPONENT,
                         len(np.unique(data.round(4), axis=0))))
        for k in range(1, top + 1):
            model = GaussianMixture(k, covariance_type="full", reg_covar=REG_COVAR,
                                    random_state=seed, n_init=2).fit(data)
            bic = model.bic(data)
            if bic < best_bic - 1e-9:
                best, best_bic = model, bic
        return cls(best.weights_.copy(), best.means_.copy(), best.covariances_.copy(), len(data))

    @property
    def components(self) -> int:
        return len(self.weights)

    def log_density(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """log p at the points (x, y) (arrays of one shape)."""
        from scipy.special import logsumexp
        from scipy.stats import multivariate_normal

        points = np.stack([np.ravel(x), np.ravel(y)], axis=1)
        logs = np.stack([math.log(w) + multivariate_normal(m, c).logpdf(points)
                         for w, m, c in zip(self.weights, self.means, self.covariances)])
        return logsumexp(logs, axis=0).reshape(np.shape(x))

    def grid(self, grid: SurfaceMap, mask: np.ndarray) -> np.ndarray:
        """The density over the cells, zero outside ``mask`` and summing to 1 over it
        (all zero when the mask is empty)."""
        x, y = grid.centres()
        logs = self.log_density(x, y)
        out = np.zeros(grid.shape)
        if mask.any():
            shifted = np.exp(logs[mask] - logs[mask].max())
            out[mask] = shifted / shifted.sum()
        return out

    def as_dict(self) -> dict:
        return {"components": self.components, "placements": self.count,
                "weights": [round(float(w), 6) for w in self.weights],
                "means": [[round(float(v), 5) for v in m] for m in self.means],
                "covariances": [[[float(v) for v in row] for row in c] for c in self.covariances]}


@dataclass(frozen=True)
class Placement:
    """Where to put the object: ``point`` (None: it fits nowhere), by which ``method``
    (``learned`` or ``heuristic``), and the grids behind the choice."""

    point: tuple[float, float] | None
    method: str
    mask: np.ndarray
    density: np.ndarray | None
    model: PlaceDensity | None


def choose(grid: SurfaceMap, reach: Reach, hand: Sequence[float],
           placements: Sequence[Sequence[float]] = (), *, allowed: np.ndarray | None = None,
           seed: int = 0) -> Placement:
    """The most likely point of the learned density where the object fits (and
    ``allowed`` allows: the executor's reach); the heuristic's point with too few past
    ``placements``."""
    mask = fits(grid, reach)
    if allowed is not None:
        mask &= allowed
    model = PlaceDensity.fit(placements, seed=seed) if len(placements) else None
    if model is None or not mask.any():
        return Placement(heuristic(grid, reach, hand, mask), "heuristic", mask, None, model)
    density = model.grid(grid, mask)
    cell = np.unravel_index(int(np.argmax(density)), density.shape)
    return Placement(grid.point((int(cell[0]), int(cell[1]))), "learned", mask, density, model)


def valid_rate(points: Sequence[Sequence[float]], size: Sequence[float],
               footprints: Sequence[Footprint], *, reach: Reach | None = None,
               resolution: float = RESOLUTION / FINE) -> float:
    """Algorithm 1: the share of ``points`` on the surface and outside every footprint,
    read on a grid of ``resolution`` (with ``reach``: the object's footprint whole)."""
    points = [p for p in points]
    if not points:
        return math.nan
    if reach is not None:
        # The footprint at the point itself (a pixel's centre is up to half a pixel off,
        # which decides for a point chosen at the edge of where the object fits): exact
        # geometry needs the surface and the footprints, not the grid.
        _check_resolution(resolution)
        bare = SurfaceMap((float(size[0]), float(size[1])), float(resolution),
                          np.zeros((0, 0), bool), np.zeros((0, 0)), tuple(footprints))
        at = np.asarray(points, dtype=float).reshape(-1, 2)
        return float(np.mean(_fits_exact(bare, reach, (at[:, 0], at[:, 1]))))
    fine = surface_map(size, footprints, resolution)
    good = 0
    for p in points:
        cell = fine.cell(p)
        good += bool(cell is not None and fine.valid[cell])
    return good / len(points)
