"""The fast text-only explanations of many objects say exactly what the full ones say."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from learning.belief import RoleBelief
from learning.explanations import explain_many, explain_texts
from learning.generation import PoolCounts, superset_space
from learning.pools import AffordanceBelief
from tests.learning.strategies import objects, universes


@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.data(), st.sampled_from([0.05, 0.3, 0.33, 0.5, 0.9]), st.integers(1, 4))
def test_explain_texts_equal_explain_many(data, threshold, top):
    universe = data.draw(universes(max_categories=5, max_values=4))
    salient = [data.draw(st.integers(0, (1 << n) - 1)) for n in universe.sizes]
    space = superset_space(universe, salient)
    role = RoleBelief(space, 0.05)
    for _ in range(data.draw(st.integers(0, 5))):
        role.update(data.draw(objects(universe)), data.draw(st.booleans()))
    belief = AffordanceBelief("carry", ("tool",), universe,
                              {"tool": PoolCounts(2 ** sum(universe.sizes), space.size,
                                                  space.size)}, single=role)
    candidates = np.stack(data.draw(st.lists(objects(universe), min_size=1, max_size=30)))
    full = explain_many(belief, candidates, threshold=threshold, top=top)
    certainty = np.array([e.certainty for e in full])
    # The caller's certainty is the vote: the same number by another route.
    np.testing.assert_allclose(belief.role_vote("tool", candidates), certainty, atol=1e-12)
    texts = explain_texts(belief, candidates, certainty, threshold=threshold, top=top)
    assert texts == [e.text for e in full]
