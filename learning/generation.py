"""Hypothesis generation from demonstrations (paper 001, III-b).

P(X_c = x | a, role) = N_a^x / N_a over the demonstrated examples (Eq. 1); values above
the salience threshold (paper: 20 %) may be constrained. The candidate pool is every
model built from salient values that accepts every demonstration. Because demonstrations
are positive examples, a constrained category must allow every demonstrated value, and
only salient values may be allowed: so per category the options are "unconstrained" and,
when every demonstrated value is salient (and not all values are), "exactly the
demonstrated values". The pool is enumerated as that product, never the power set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from learning.errors import EmptyDemonstrations, InvalidParameter
from learning.space import OptionSpace
from learning.universe import Universe

__all__ = [
    "PoolCounts",
    "correlations",
    "salient_masks",
    "generate_space",
    "superset_space",
    "check_threshold",
]


@dataclass(frozen=True)
class PoolCounts:
    """Sizes along the way: the power set of all values, the salient super-set (the power
    set of the salient values), and the consistent pool."""

    power_set: int
    salient_super_set: int
    consistent: int


def check_threshold(threshold: float, *, field: str = "threshold") -> float:
    """A probability threshold in (0, 1]."""
    if not (isinstance(threshold, (int, float)) and 0 < threshold <= 1):
        raise InvalidParameter(f"{field} must be in (0, 1], not {threshold!r}", field=field)
    return float(threshold)


def correlations(universe: Universe, examples: np.ndarray) -> list[np.ndarray]:
    """Per category, the occurrence probability of each value among the examples (Eq. 1)."""
    examples = np.asarray(examples, dtype=np.int64).reshape(-1, len(universe.categories))
    if len(examples) == 0:
        raise EmptyDemonstrations("no demonstrated examples", field="demonstrations")
    return [np.bincount(examples[:, c], minlength=n) / len(examples)
            for c, n in enumerate(universe.sizes)]


def salient_masks(probabilities: list[np.ndarray], threshold: float) -> list[int]:
    """Bitmask of the values whose probability is above ``threshold``, per category."""
    return [int(sum(1 << v for v in np.flatnonzero(p > threshold))) for p in probabilities]


def generate_space(
    universe: Universe, examples: np.ndarray, threshold: float = 0.2
) -> tuple[OptionSpace, PoolCounts]:
    """The consistent candidate pool for one (affordance, role) and its three counts.

    Parameters
    ----------
    universe
        The categories; for relations, ``universe.relational()``.
    examples
        ``(n, categories)`` codes of the demonstrated objects (or pair relations).
    threshold
        Salience threshold on P(X_c = x | a, role); the paper uses 0.2.

    Examples
    --------
    >>> u = Universe.of({"weight": ["light", "medium", "heavy"], "size": ["small", "large"]})
    >>> space, counts = generate_space(u, np.array([[0, 0], [1, 0], [0, 0]]))
    >>> counts
    PoolCounts(power_set=32, salient_super_set=8, consistent=4)
    >>> space.model(3).logic("carry")
    '(weight=light ∨ weight=medium) ∧ size=small ⇒ carry'
    """
    check_threshold(threshold)
    probabilities = correlations(universe, examples)
    salient = salient_masks(probabilities, threshold)
    options = []
    for n, p, mask in zip(universe.sizes, probabilities, salient):
        full = (1 << n) - 1
        seen = int(sum(1 << v for v in np.flatnonzero(p > 0)))
        choices = [full]
        if seen == mask and mask != full:
            choices.append(mask)
        options.append(tuple(choices))
    space = OptionSpace(universe, tuple(options))
    n_salient = sum(bin(m).count("1") for m in salient)
    return space, PoolCounts(2 ** universe.n_values, 2 ** n_salient, space.size)


def superset_space(universe: Universe, salient: list[int]) -> OptionSpace:
    """The salient super-set as a pool: every subset of each category's salient values
    (the empty subset and the full set both meaning "unconstrained", counted once).

    Larger than any consistent pool; used where no demonstrations filter the candidates.
    """
    options = []
    for n, mask in zip(universe.sizes, salient):
        full = (1 << n) - 1
        bits = [1 << v for v in range(n) if (mask >> v) & 1]
        subsets = {sum(b for i, b in enumerate(bits) if (k >> i) & 1) for k in range(1, 1 << len(bits))}
        subsets.discard(full)
        options.append((full, *sorted(subsets)))
    return OptionSpace(universe, tuple(options))
