"""Where the hand comes from to grasp an object (paper 004, ch. 2.3.5 and 4.2): a von
Mises–Fisher density of approach directions.

An approach is the unit direction the hand moves in over its last 10 cm to the grasp
(``(0, 0, -1)``: straight down), in the object's frame (akg's objects stand axis-aligned,
so that is the world's). The directions of successful grasps of one object shape are
fitted with a von Mises–Fisher distribution on the sphere, p(x) = C₃(κ) exp(κ μᵀx)
(the thesis's eq. 2.11; scipy's ``vonmises_fisher``, maximum likelihood): ``mean`` μ is
the normalised resultant and κ the concentration, from R̄ = |Σx| / n. All directions
equal (R̄ = 1) is a point mass, held as κ = :data:`KAPPA_MAX`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from learning.errors import InvalidParameter

__all__ = ["ApproachDensity", "fit", "uniform_hemisphere", "KAPPA_MAX"]

#: The concentration of a point mass (95 % of the directions within 1.4°).
KAPPA_MAX = 1e4


@dataclass(frozen=True)
class ApproachDensity:
    mean: tuple[float, float, float]
    kappa: float
    count: int

    def _dist(self):
        from scipy.stats import vonmises_fisher

        return vonmises_fisher(np.asarray(self.mean), self.kappa)

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` directions drawn from the density, as an (n, 3) array."""
        return np.atleast_2d(self._dist().rvs(n, random_state=rng))

    def log_pdf(self, directions: np.ndarray) -> np.ndarray:
        return np.asarray(self._dist().logpdf(np.atleast_2d(directions)))

    def spread_degrees(self) -> float:
        """The angle from the mean within which 95 % of the directions lie (closed form on
        the sphere: 1 − cos θ = −log(1 − 0.95 (1 − e^{−2κ})) / κ)."""
        k = self.kappa
        cos = 1 + math.log(1 - 0.95 * (1 - math.exp(-2 * k))) / k
        return math.degrees(math.acos(max(-1.0, min(1.0, cos))))

    def as_dict(self) -> dict:
        return {"mean_direction": [round(v, 6) for v in self.mean],
                "concentration": round(self.kappa, 4), "grasps": self.count,
                "spread_deg_95": round(self.spread_degrees(), 2)}


def fit(directions: Sequence[Sequence[float]]) -> ApproachDensity | None:
    """The maximum-likelihood von Mises–Fisher density of ``directions`` (normalised
    first), or None for none."""
    from scipy.stats import vonmises_fisher

    data = np.asarray(directions, dtype=float).reshape(-1, 3)
    if len(data) == 0:
        return None
    norms = np.linalg.norm(data, axis=1)
    if not (np.isfinite(data).all() and (norms > 1e-9).all()):
        raise InvalidParameter("approach directions must be finite and non-zero",
                               field="directions")
    data = data / norms[:, None]
    resultant = data.sum(axis=0)
    r_bar = float(np.linalg.norm(resultant)) / len(data)
    if r_bar < 1e-9:
        raise InvalidParameter("approach directions that cancel out have no mean",
                               field="directions")
    mean = resultant / np.linalg.norm(resultant)
    if r_bar > 1 - 1e-6:
        kappa = KAPPA_MAX
    else:
        mu, kappa = vonmises_fisher.fit(data)
        mean, kappa = np.asarray(mu), min(float(kappa), KAPPA_MAX)
    return ApproachDensity(tuple(float(v) for v in mean), float(kappa), len(data))


def uniform_hemisphere(n: int, rng: np.random.Generator, *, max_tilt: float = 90.0
                       ) -> np.ndarray:
    """``n`` directions uniform on the cap of approaches at most ``max_tilt`` degrees from
    straight down (90: every approach from above the horizontal)."""
    low = math.cos(math.radians(max_tilt))
    z = rng.uniform(low, 1.0, n)            # uniform in cos(tilt): uniform on the cap
    phi = rng.uniform(0, 2 * math.pi, n)
    s = np.sqrt(np.maximum(0.0, 1 - z * z))
    return np.stack([s * np.cos(phi), s * np.sin(phi), -z], axis=1)
