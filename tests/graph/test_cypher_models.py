"""Which models of a pool the projection holds: within the weight floor and the cap,
heaviest first, ties by index."""

from __future__ import annotations


def test_the_heaviest_models_are_those_a_stable_sort_gives():
    import numpy as np

    from graph.cypher.extract import ModelBound, heaviest

    rng = np.random.default_rng(3)
    weights = rng.choice([0.0, 1e-9, 0.25, 0.5, 1.0], size=5000)
    for bound in (ModelBound(1e-6, 10), ModelBound(0.0, 4999), ModelBound(0.3, 100_000),
                  ModelBound(2.0, 5)):
        order = np.lexsort((np.arange(len(weights)), -weights))
        expected = [i for i in order if weights[i] >= bound.floor][:bound.cap]
        assert heaviest(weights, bound).tolist() == expected
