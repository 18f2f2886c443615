"""Hypothesis strategies for small random universes and evidence."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from learning.universe import Category, Universe


@st.composite
def universes(draw, min_categories=3, max_categories=5, max_values=4):
    n = draw(st.integers(min_categories, max_categories))
    categories = []
    for c in range(n):
        k = draw(st.integers(2, max_values))
        categories.append(Category(f"c{c}", tuple(f"v{j}" for j in range(k)),
                                   ordinal=draw(st.booleans())))
    return Universe(tuple(categories))


def objects(universe: Universe):
    return st.tuples(*[st.integers(0, n - 1) for n in universe.sizes]).map(
        lambda t: np.array(t, dtype=np.int64))


epsilons = st.sampled_from([0.0, 0.01, 0.05, 0.1, 0.3])
