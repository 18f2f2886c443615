"""Brute-force references for the learning maths: explicit model lists, Bayes by hand,
information gain as H(M) - Σ_y P(y) H(M | y). Slow on purpose; small universes only."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from learning.space import OptionSpace
from learning.universe import Universe

Predicate = tuple[frozenset[int], ...]


def grid(universe: Universe) -> list[tuple[int, ...]]:
    return list(itertools.product(*[range(n) for n in universe.sizes]))


def accepts(model: Predicate, codes: Sequence[int]) -> bool:
    return all(int(v) in allowed for allowed, v in zip(model, codes))


def canonical(universe: Universe, values: set[tuple[int, int]]) -> Predicate:
    """A set of (category, value) pairs as a predicate: unconstrained = every value."""
    out = []
    for c, n in enumerate(universe.sizes):
        chosen = frozenset(v for cc, v in values if cc == c)
        out.append(chosen or frozenset(range(n)))
    return tuple(out)


def brute_pool(universe: Universe, examples: np.ndarray, threshold: float):
    """Every subset of the salient values, as predicates, that accepts every example."""
    salient = []
    for c, n in enumerate(universe.sizes):
        counts = np.bincount(examples[:, c], minlength=n) / len(examples)
        salient += [(c, v) for v in range(n) if counts[v] > threshold]
    pool = set()
    for r in range(len(salient) + 1):
        for subset in itertools.combinations(salient, r):
            model = canonical(universe, set(subset))
            if all(accepts(model, e) for e in examples):
                pool.add(model)
    return pool, len(salient)


def predicates(space: OptionSpace) -> list[Predicate]:
    """The predicate of every model of a space, in flat order."""
    out = []
    for index in itertools.product(*[range(k) for k in space.shape]):
        out.append(tuple(frozenset(v for v in range(n) if (space.options[c][i] >> v) & 1)
                         for c, (i, n) in enumerate(zip(index, space.universe.sizes))))
    return out


def entropy(weights: Sequence[float]) -> float:
    total = sum(weights)
    ps = [float(w / total) for w in weights]
    return -sum(p * math.log2(p) for p in ps if p > 0)


def bayes(weights: list[float], predictions: list[bool], success: bool,
          epsilon: float) -> list[float]:
    """Bayes' rule literally, in exact rational arithmetic (nothing underflows or is
    dropped); weights are kept relative to the heaviest."""
    from fractions import Fraction

    eps = Fraction(epsilon).limit_denominator(10**12)
    out = [Fraction(w) * ((1 - eps) if p == success else eps)
           for w, p in zip(weights, predictions)]
    top = max(out)
    assert top > 0
    return [w / top for w in out]


def visible(weights: list[float], floor: float) -> list[bool]:
    """Which hypotheses a listing shows: weight at least ``floor`` of the heaviest."""
    top = max(weights)
    return [w > 0 if floor == 0 else w >= floor * top for w in weights]


def gain(weights: list[float], predictions: list[bool], epsilon: float) -> float:
    """Eq. 2 literally: prior entropy minus expected posterior entropy."""
    total = sum(weights)
    result = entropy(weights)
    for y in (True, False):
        likelihood = [(1 - epsilon) if p == y else epsilon for p in predictions]
        joint = [w * l for w, l in zip(weights, likelihood)]
        p_y = sum(joint) / total
        if p_y > 0:
            result -= p_y * entropy(joint)
    return result


def vote(weights: list[float], predictions: list[bool]) -> float:
    return float(sum(w for w, p in zip(weights, predictions) if p) / sum(weights))


def relate(universe: Universe, tool, affected) -> tuple[int, ...]:
    return tuple(int(np.sign(int(t) - int(a)) + 1)
                 for c, t, a in zip(universe.categories, tool, affected) if c.ordinal)


def marginal(weights: Sequence, triples: Sequence[tuple[int, ...]], axis: int,
             size: int) -> np.ndarray:
    """The normalised posterior of one role's models, summed over the other roles."""
    total = sum(weights)
    out = np.zeros(size)
    for triple, w in zip(triples, weights):
        out[triple[axis]] += float(w / total)
    return out
