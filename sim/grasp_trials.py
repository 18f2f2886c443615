"""Grasp trials for the approach densities (paper 004, ch. 4.2): grasps of an object from
sampled approach directions on the simulated PR2, the directions of the successful ones
fitted per shape (:mod:`learning.grasp_density`), and the success rate of grasps drawn
from that density against grasps drawn without it, on the same objects and seeds.

A trial is the calibrated carry (:func:`sim.primitives.attempt`): grasp, lift, carry
30 cm, hold 1 s, judged by perception. Exploration draws each approach uniformly from
the cap of directions within ``max_tilt`` of straight down
(:func:`learning.grasp_density.uniform_hemisphere`); a trial whose approach the arm
cannot reach falls back to the geometric grasp (:func:`sim.primitives.take`), and is then
not a trial of that approach: it is counted as a failure of the approach and its
direction is not fitted.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from learning.grasp_density import ApproachDensity, fit, uniform_hemisphere
from sim.bodies import BodySpec
from sim.primitives import attempt

__all__ = ["Trial", "try_approach", "explore", "densities", "success_rate", "MAX_TILT"]

#: Exploration's cap (degrees from straight down).
MAX_TILT = 60.0


@dataclass(frozen=True)
class Trial:
    shape: str
    tool: str
    seed: int
    requested: tuple[float, float, float] | None
    used: tuple[float, float, float] | None
    success: bool
    failure: str | None

    @property
    def steered(self) -> bool:
        """The grasp came along the requested approach (the arm reached it)."""
        return self.requested is not None and self.used is not None and \
            float(np.dot(self.requested, self.used)) > 1 - 1e-4


def try_approach(spec: BodySpec, seed: int, approaches=None) -> Trial:
    """One carry of ``spec`` with its grasp steered by ``approaches`` (tried in order)."""
    outcome = attempt("carry", spec, seed=seed, approaches=approaches)
    used = outcome.effects.get("approach")
    requested = None if approaches is None or not len(approaches) else \
        tuple(float(v) for v in np.asarray(approaches[0]) / np.linalg.norm(approaches[0]))
    if approaches is not None and used is not None:
        # Of several drawn, the one the arm reached is the one tried.
        for a in approaches:
            a = np.asarray(a, dtype=float) / np.linalg.norm(a)
            if float(np.dot(a, used)) > 1 - 1e-4:
                requested = tuple(float(v) for v in a)
                break
    return Trial(spec.shape, spec.name, seed, requested,
                 tuple(float(v) for v in used) if used is not None else None,
                 outcome.success, outcome.effects.get("failure"))


def explore(specs: Iterable[BodySpec], trials: int, seed: int = 0,
            max_tilt: float = MAX_TILT) -> list[Trial]:
    """``trials`` carries of each of ``specs``, each from one uniformly drawn approach."""
    rng = np.random.default_rng(seed)
    out = []
    for spec in specs:
        for k in range(trials):
            direction = uniform_hemisphere(1, rng, max_tilt=max_tilt)
            out.append(try_approach(spec, seed * 1000 + k, direction))
    return out


def densities(trials: Iterable[Trial]) -> dict[str, ApproachDensity]:
    """The approach density per shape from the successful, steered trials."""
    by_shape: dict[str, list] = {}
    for t in trials:
        if t.success and t.steered:
            by_shape.setdefault(t.shape, []).append(t.used)
    return {shape: fit(directions) for shape, directions in by_shape.items()}


def success_rate(specs: Iterable[BodySpec], seeds: Iterable[int],
                 draw: Mapping[str, ApproachDensity] | str | None, *, draws: int = 8,
                 max_tilt: float = MAX_TILT) -> tuple[float, list[Trial]]:
    """The carry success rate over ``specs`` × ``seeds`` with approaches from ``draw``:
    a shape's learned density (``draws`` directions per grasp, in order), ``"uniform"``
    (the exploration's cap, no density) or None (the geometric grasp alone)."""
    out = []
    for spec in specs:
        for seed in seeds:
            rng = np.random.default_rng(10_000 + seed)
            if draw is None:
                approaches = None
            elif draw == "uniform":
                approaches = uniform_hemisphere(draws, rng, max_tilt=max_tilt)
            else:
                density = draw.get(spec.shape)
                approaches = None if density is None else density.sample(draws, rng)
            out.append(try_approach(spec, seed, approaches))
    return (sum(t.success for t in out) / len(out) if out else float("nan")), out
