"""Seeded trials of learning under outcome noise, shared by the test and the benchmark."""

from __future__ import annotations

import numpy as np

from learning.belief import RoleBelief
from learning.errors import EmptyPool
from learning.generation import PoolCounts
from learning.pools import AffordanceBelief
from learning.selection import select_experiments
from learning.space import OptionSpace
from learning.universe import Universe

UNIVERSE = Universe.of({f"c{i}": ["a", "b", "c"] for i in range(5)}, ordinal=["c0", "c1"])
# Per category: unconstrained, {a}, {a, b}: 3^5 = 243 models.
SPACE = OptionSpace(UNIVERSE, tuple((0b111, 0b001, 0b011) for _ in range(5)))


def trial(seed: int, epsilon: float, flip: float = 0.1, experiments: int = 50,
          candidates: int = 40) -> str:
    """One run: ``kept`` (true model has the largest posterior), ``lost`` or ``pruned``."""
    rng = np.random.default_rng(seed)
    truth = int(rng.integers(SPACE.size))
    truth_index = np.unravel_index(truth, SPACE.shape)
    objects = np.stack([rng.integers(0, 3, candidates) for _ in range(5)], axis=1)
    belief = AffordanceBelief("carry", ("tool",), UNIVERSE, {"tool": PoolCounts(0, 0, 243)},
                              single=RoleBelief(SPACE, epsilon))
    for _ in range(experiments):
        best = select_experiments({"carry": belief}, objects, 1)[0]
        codes = objects[best.tool]
        accepted = bool(np.prod([SPACE.accept[c][truth_index[c], codes[c]] for c in range(5)]))
        success = accepted != (rng.random() < flip)
        try:
            belief.update(codes, None, success)
        except EmptyPool:
            return "pruned"
    weights = belief.single.weights.reshape(-1)
    if weights[truth] == 0:
        return "pruned"
    return "kept" if weights[truth] >= weights.max() * (1 - 1e-9) else "lost"


def rate(epsilon: float, trials: int = 100) -> dict[str, int]:
    counts = {"kept": 0, "lost": 0, "pruned": 0}
    for seed in range(trials):
        counts[trial(seed, epsilon)] += 1
    return counts
