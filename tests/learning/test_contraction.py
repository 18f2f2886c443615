"""Both ways of computing votes (dense acceptance matrix, contraction by value prefix)
agree with the definition ``A(o) = Σ_m w_m Π_c accept_c[m_c, o_c]``."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from learning import contraction


def _reference(weights, accept, objects):
    shape = weights.shape[: len(accept)]
    out = np.zeros((len(objects), *weights.shape[len(accept):]))
    for i, o in enumerate(objects):
        for m in itertools.product(*(range(n) for n in shape)):
            if all(accept[c][m[c], o[c]] for c in range(len(accept))):
                out[i] += weights[m]
    return out


@st.composite
def problems(draw):
    n_categories = draw(st.integers(1, 4))
    values = [draw(st.integers(1, 4)) for _ in range(n_categories)]
    options = [draw(st.integers(1, 5)) for _ in range(n_categories)]
    channels = draw(st.sampled_from([(), (2,), (2, 3)]))
    seed = draw(st.integers(0, 2**32 - 1))
    n_objects = draw(st.integers(1, 60))
    rng = np.random.default_rng(seed)
    accept = [rng.integers(0, 2, (o, v)).astype(np.float64) for o, v in zip(options, values)]
    weights = rng.random((*options, *channels))
    objects = np.stack([rng.integers(0, v, n_objects) for v in values], axis=1)
    return weights, accept, objects


@pytest.mark.parametrize("dense_cells, counting", [(0, 1 << 24), (0, 0), (1 << 62, 1 << 24)],
                         ids=["by-prefix-counted", "by-prefix-sorted", "dense"])
@settings(max_examples=60, deadline=None)
@given(problem=problems())
def test_votes_equal_the_definition(problem, dense_cells, counting):
    weights, accept, objects = problem
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(contraction, "_DENSE_CELLS", dense_cells)
        patch.setattr(contraction, "_COUNTING_BOUND", counting)
        got = contraction.votes(weights, accept, objects)
    np.testing.assert_allclose(got, _reference(weights, accept, objects), atol=1e-9, rtol=0)


@pytest.mark.parametrize("n_keys, bound", [(1, 1), (50, 7), (1000, 5000), (10, 1 << 30)])
def test_distinct_is_numpys_unique(n_keys, bound):
    keys = np.random.default_rng(n_keys).integers(0, bound, n_keys)
    distinct, inverse = contraction._distinct(keys, bound)
    expected, expected_inverse = np.unique(keys, return_inverse=True)
    np.testing.assert_array_equal(distinct, expected)
    np.testing.assert_array_equal(inverse, expected_inverse)
