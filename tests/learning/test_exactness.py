"""The posterior is exact over long noisy evidence: nothing is pruned for good, nothing
underflows, and a model ruled out by many outcomes comes back when the evidence turns.

The references are brute force in exact rational arithmetic (``tests/learning/reference``).
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from learning.belief import PairBelief, RoleBelief, relative_weights
from learning.pools import Demonstration, generate_beliefs
from learning.space import OptionSpace
from learning.universe import Universe
from tests.conftest import DATA_DIR
from tests.learning import reference as ref

TOL = 1e-9


def _toy_carry():
    schema = json.loads((DATA_DIR / "property_schema.json").read_text())
    universe = Universe.of({c["name"]: c["values"] for c in schema["categories"]},
                           ordinal=[c["name"] for c in schema["categories"] if c["ordinal"]])
    toy = {o["name"]: universe.encode(o["properties"]) for o in
           json.loads((DATA_DIR / "environments" / "toy.json").read_text())["objects"]}
    demos = json.loads((DATA_DIR / "demonstrations" / "toy.json").read_text())["demonstrations"]
    carried = [Demonstration("carry", toy[d["tool"]]) for d in demos if d["affordance"] == "carry"]
    return universe, generate_beliefs(universe, {"carry": ("tool",)}, carried, epsilon=0.05)


def test_a_model_outvoted_ten_times_comes_back_when_the_evidence_turns():
    """Carry a large object 10 times with success, then 11 times with failure: exact Bayes
    gives vote(large) = ε, since the models that reject large mispredicted 10 outcomes and
    those that accept it 11. A pruned posterior would answer 1.0 for good."""
    universe, beliefs = _toy_carry()
    carry = beliefs["carry"]
    large = universe.encode({"size": "large", "weight": "light", "color": "red",
                             "material": "plastic", "rigidity": "hard", "concavity": "none",
                             "surface": "smooth", "shape": "cube", "height": "raised",
                             "base": "steady", "top": "level"})
    # The pool both accepts and rejects large objects before any outcome.
    assert 0 < carry.vote(large[None])[0] < 1
    for _ in range(10):
        carry.update(large, None, True)
    assert carry.vote(large[None])[0] > 1 - 1e-9
    for _ in range(11):
        carry.update(large, None, False)
    assert carry.vote(large[None])[0] == pytest.approx(0.05, abs=TOL)
    assert carry.single.mistakes.min() == 10 and carry.single.mistakes.max() == 11


def test_weights_never_underflow_to_zero_where_the_posterior_is_positive():
    space = OptionSpace(Universe.of({"c": ["a", "b"]}), ((0b11, 0b01),))
    belief = RoleBelief(space, 0.3)
    b = np.array([1])
    for _ in range(3000):  # (0.3/0.7)^3000 ≈ 1e-1104: below every float64
        belief.update(b, False)
    assert belief.mistakes.tolist() == [3000, 0]
    for _ in range(3001):
        belief.update(b, True)
    # Now the model that accepts b mispredicted 3000 outcomes, the other 3001.
    assert belief.mistakes.tolist() == [3000, 3001]
    r = 0.3 / 0.7
    np.testing.assert_allclose(belief.posterior(), [1 / (1 + r), r / (1 + r)], atol=TOL)


def test_relative_weights_past_the_float_range_are_zero_not_wrapped():
    weights = relative_weights(np.array([0, 5, 10_000, 2_000_000]), 0.05)
    assert weights[0] == 1.0 and weights[1] == pytest.approx((0.05 / 0.95) ** 5)
    assert weights[2] == 0.0 and weights[3] == 0.0


@pytest.mark.parametrize("epsilon", [0.05, 0.1, 0.3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_long_random_single_role_sequences_equal_exact_bayes(seed, epsilon):
    universe = Universe.of({f"c{i}": ["a", "b", "c"] for i in range(4)})
    space = OptionSpace(universe, tuple((0b111, 0b001, 0b011) for _ in range(4)))
    models = ref.predicates(space)
    rng = np.random.default_rng(seed)
    belief = RoleBelief(space, epsilon)
    weights = [1] * len(models)
    for step in range(300):
        codes = rng.integers(0, 3, 4)
        success = bool(rng.random() < 0.5)
        weights = ref.bayes(weights, [ref.accepts(m, codes) for m in models], success, epsilon)
        belief.update(codes, success)
        if step % 50 == 49:
            total = sum(weights)
            expected = np.array([float(w / total) for w in weights])
            np.testing.assert_allclose(belief.posterior().reshape(-1), expected, atol=TOL, rtol=0)
            probe = rng.integers(0, 3, (20, 4))
            for codes, mine in zip(probe, belief.vote(probe)):
                assert abs(mine - ref.vote(weights, [ref.accepts(m, codes) for m in models])) < TOL


def _random_pair(seed: int, epsilon: float):
    """(universe, rng, a stack belief from 3 random demonstrations, each role's models as
    predicates, every model triple) on a 3 x 3 x 2 universe."""
    universe = Universe.of({"w": ["l", "m", "h"], "s": ["s", "m", "l"], "k": ["x", "y"]},
                           ordinal=["w", "s"])
    rng = np.random.default_rng(seed)
    demos = [Demonstration("stack", rng.integers(0, [3, 3, 2]), rng.integers(0, [3, 3, 2]))
             for _ in range(3)]
    belief = generate_beliefs(universe, {"stack": ("tool", "affected")}, demos,
                              epsilon=epsilon, threshold=0.1)["stack"]
    spaces = [belief.space(r) for r in ("tool", "affected", "relation")]
    models = [ref.predicates(s) for s in spaces]
    triples = list(itertools.product(*[range(len(m)) for m in models]))
    return universe, rng, belief, models, triples


@pytest.mark.parametrize("epsilon", [0.05, 0.2])
@pytest.mark.parametrize("seed", [0, 1])
def test_long_random_pair_sequences_equal_exact_bayes(seed, epsilon):
    universe, rng, belief, models, triples = _random_pair(seed, epsilon)
    weights = [1] * len(triples)
    for step in range(120):
        tool, affected = rng.integers(0, [3, 3, 2]), rng.integers(0, [3, 3, 2])
        rel = ref.relate(universe, tool, affected)
        ok = [[ref.accepts(m, x) for m in ms] for ms, x in zip(models, (tool, affected, rel))]
        predictions = [ok[0][t] and ok[1][a] and ok[2][r] for t, a, r in triples]
        success = bool(rng.random() < 0.3)
        weights = ref.bayes(weights, predictions, success, epsilon)
        belief.update(tool, affected, success)
    for role, axis in (("tool", 0), ("affected", 1), ("relation", 2)):
        marginal = ref.marginal(weights, triples, axis, len(models[axis]))
        np.testing.assert_allclose(belief.model_weights(role).reshape(-1), marginal,
                                   atol=TOL, rtol=0)
    # Nothing was dropped: every model keeps its group.
    pair: PairBelief = belief.pair
    assert all((g.labels >= 0).all() for g in (pair.tool, pair.affected, pair.relation))


@pytest.mark.parametrize("epsilon", [0.05, 0.0])
def test_a_pair_beliefs_role_votes_equal_the_marginal_over_every_triple(epsilon):
    """Each role's vote (an object's certainty in that role: what predictions and the Cypher
    projection's certainty columns give) is the posterior mass of the model triples whose
    model of that role accepts it, computed here over every triple. With ε = 0 the
    outcomes follow one hidden triple, so some groups are ruled out for good (label -1)."""
    universe, rng, belief, models, triples = _random_pair(7, epsilon)
    hidden = triples[int(rng.integers(len(triples)))]
    weights = [1] * len(triples)
    for _ in range(40):
        tool, affected = rng.integers(0, [3, 3, 2]), rng.integers(0, [3, 3, 2])
        rel = ref.relate(universe, tool, affected)
        ok = [[ref.accepts(m, x) for m in ms] for ms, x in zip(models, (tool, affected, rel))]
        predictions = [ok[0][t] and ok[1][a] and ok[2][r] for t, a, r in triples]
        if epsilon == 0:
            success = predictions[triples.index(hidden)]
            weights = [w if p == success else 0 for w, p in zip(weights, predictions)]
        else:
            success = bool(rng.random() < 0.3)
            weights = ref.bayes(weights, predictions, success, epsilon)
        belief.update(tool, affected, success)
    if epsilon == 0:
        assert any((g.labels < 0).any() for g in belief.pair.roles().values())
    total = sum(weights)
    objects = np.array(list(itertools.product(range(3), range(3), range(2))))
    relations = np.array(list(itertools.product(range(3), repeat=2)))
    for role, axis, points in (("tool", 0, objects), ("affected", 1, objects),
                               ("relation", 2, relations)):
        expected = [sum(w for w, triple in zip(weights, triples)
                        if ref.accepts(models[axis][triple[axis]], x)) / total
                    for x in points]
        np.testing.assert_allclose(belief.role_vote(role, points), np.array(expected, float),
                                   atol=TOL, rtol=0)
