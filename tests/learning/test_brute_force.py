"""The learning core against brute force on small random universes (property-based).

Pools, posteriors (single-role and the exact joint two-role posterior after failures),
votes, gains, the experiment ranking and the ideal request are compared with explicit
enumeration to 1e-9.
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from learning.belief import PRUNE_FLOOR, RoleBelief
from learning.generation import generate_space
from learning.information import entropy_bits, gain_from_vote
from learning.pools import Demonstration, generate_beliefs
from learning.selection import ideal_experiment, select_experiments
from tests.learning import reference as ref
from tests.learning.strategies import epsilons, objects, universes

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
TOL = 1e-9


@st.composite
def demonstrated(draw, max_categories=5, max_values=4):
    universe = draw(universes(max_categories=max_categories, max_values=max_values))
    examples = draw(st.lists(objects(universe), min_size=1, max_size=8))
    threshold = draw(st.sampled_from([0.1, 0.2, 0.34, 0.5, 1.0]))
    return universe, np.stack(examples), threshold


@SETTINGS
@given(demonstrated())
def test_generated_pool_equals_brute_force(case):
    universe, examples, threshold = case
    space, counts = generate_space(universe, examples, threshold)
    expected, n_salient = ref.brute_pool(universe, examples, threshold)
    generated = ref.predicates(space)
    assert len(generated) == len(set(generated)), "two models share one predicate"
    assert set(generated) == expected
    assert counts.consistent == len(expected)
    assert counts.salient_super_set == 2 ** n_salient
    assert counts.power_set == 2 ** sum(universe.sizes)


def _true_outcome(model, codes) -> bool:
    return ref.accepts(model, codes)


@SETTINGS
@given(demonstrated(), st.data(), epsilons)
def test_single_role_belief_equals_brute_force(case, data, epsilon):
    universe, examples, threshold = case
    space, _ = generate_space(universe, examples, threshold)
    models = ref.predicates(space)
    belief = RoleBelief(space, epsilon)
    weights = [1.0] * len(models)
    truth = models[data.draw(st.integers(0, len(models) - 1))]
    for _ in range(data.draw(st.integers(0, 6))):
        codes = data.draw(objects(universe))
        success = _true_outcome(truth, codes) if epsilon == 0 else data.draw(st.booleans())
        predictions = [ref.accepts(m, codes) for m in models]
        weights = ref.bayes(weights, predictions, success, epsilon)
        belief.update(codes, success)

    total = sum(weights)
    np.testing.assert_allclose(belief.posterior().reshape(-1),
                               np.array([float(w / total) for w in weights]), atol=TOL, rtol=0)
    assert belief.size == sum(ref.visible(weights, PRUNE_FLOOR))
    assert abs(belief.entropy() - ref.entropy(weights)) < TOL

    everything = ref.grid(universe)
    votes = belief.grid().reshape(-1)
    gains = gain_from_vote(votes, epsilon)
    for i, codes in enumerate(everything):
        predictions = [ref.accepts(m, codes) for m in models]
        assert abs(votes[i] - ref.vote(weights, predictions)) < TOL
        assert abs(gains[i] - ref.gain(weights, predictions, epsilon)) < TOL
    some = np.array(everything[: min(len(everything), 25)])
    np.testing.assert_allclose(belief.vote(some), votes[: len(some)], atol=TOL, rtol=0)


@st.composite
def pair_case(draw):
    universe = draw(universes(max_categories=4, max_values=3))
    n = draw(st.integers(1, 5))
    tools = [draw(objects(universe)) for _ in range(n)]
    affected = [draw(objects(universe)) for _ in range(n)]
    return universe, tools, affected


def _pair_reference(universe, tools, affected, epsilon):
    demos = [Demonstration("stack", t, a) for t, a in zip(tools, affected)]
    belief = generate_beliefs(universe, {"stack": ("tool", "affected")}, demos,
                              epsilon=epsilon)["stack"]
    spaces = [belief.space(r) for r in ("tool", "affected", "relation")]
    models = [ref.predicates(s) for s in spaces]
    triples = list(itertools.product(*[range(len(m)) for m in models]))
    return belief, models, triples


def _pair_predictions(universe, models, triples, tool, affected):
    rel = ref.relate(universe, tool, affected)
    ok_t = [ref.accepts(m, tool) for m in models[0]]
    ok_a = [ref.accepts(m, affected) for m in models[1]]
    ok_r = [ref.accepts(m, rel) for m in models[2]]
    return [ok_t[t] and ok_a[a] and ok_r[r] for t, a, r in triples]


@settings(max_examples=80, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(pair_case(), st.data(), epsilons)
def test_joint_pair_posterior_equals_brute_force(case, data, epsilon):
    universe, tools, affected = case
    belief, models, triples = _pair_reference(universe, tools, affected, epsilon)
    weights = [1.0] * len(triples)
    truth = triples[data.draw(st.integers(0, len(triples) - 1))]
    for _ in range(data.draw(st.integers(0, 5))):
        tool, aff = data.draw(objects(universe)), data.draw(objects(universe))
        predictions = _pair_predictions(universe, models, triples, tool, aff)
        if epsilon == 0:
            success = predictions[triples.index(truth)]
        else:
            # Failures couple the roles; draw them more often than successes.
            success = data.draw(st.sampled_from([False, False, True]))
        weights = ref.bayes(weights, predictions, success, epsilon)
        belief.update(tool, aff, success)

    pair = belief.pair
    total = sum(weights)
    labels = [pair.tool.labels, pair.affected.labels, pair.relation.labels]
    for (t, a, r), w in zip(triples, weights):
        groups = (labels[0][t], labels[1][a], labels[2][r])
        mine = 0.0 if min(groups) < 0 else pair.joint[groups] / pair.total
        assert abs(mine - float(w / total)) < TOL
    # Marginals and entropies per role.
    for role, axis in (("tool", 0), ("affected", 1), ("relation", 2)):
        marginal = ref.marginal(weights, triples, axis, len(models[axis]))
        np.testing.assert_allclose(belief.model_weights(role).reshape(-1), marginal,
                                   atol=TOL, rtol=0)
        assert abs(pair.entropy(role) - entropy_bits(marginal)) < TOL
        assert pair.size(role) == sum(ref.visible(list(marginal), PRUNE_FLOOR))
    assert abs(pair.joint_entropy() - ref.entropy(weights)) < TOL
    # Votes of pairs: the joint posterior probability of success.
    candidates = [data.draw(objects(universe)) for _ in range(3)]
    votes = belief.vote_pairs(np.stack(candidates), np.stack(candidates))
    for i, j in itertools.product(range(3), repeat=2):
        predictions = _pair_predictions(universe, models, triples, candidates[i], candidates[j])
        assert abs(votes[i, j] - ref.vote(weights, predictions)) < TOL
        assert abs(gain_from_vote(votes[i, j], epsilon)
                   - ref.gain(weights, predictions, epsilon)) < TOL


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(pair_case(), st.data(), st.sampled_from([0.01, 0.05, 0.1, 0.3]))
def test_ranking_and_ideal_request_equal_brute_force(case, data, epsilon):
    universe, tools, affected = case
    demos = [Demonstration("stack", t, a) for t, a in zip(tools, affected)]
    demos += [Demonstration("carry", t) for t in tools]
    beliefs = generate_beliefs(universe, {"carry": ("tool",), "stack": ("tool", "affected")},
                               demos, epsilon=epsilon)
    for _ in range(data.draw(st.integers(0, 3))):
        beliefs["stack"].update(data.draw(objects(universe)), data.draw(objects(universe)), False)
        beliefs["carry"].update(data.draw(objects(universe)), None, data.draw(st.booleans()))
    candidates = np.stack([data.draw(objects(universe)) for _ in range(data.draw(st.integers(2, 5)))])

    # Brute force: explicit hypotheses and Eq. 2 for every candidate experiment.
    carry = beliefs["carry"]
    carry_models = ref.predicates(carry.space("tool"))
    carry_weights = list(carry.single.posterior().reshape(-1))
    stack = beliefs["stack"]
    stack_models = [ref.predicates(stack.space(r)) for r in ("tool", "affected", "relation")]
    triples = list(itertools.product(*[range(len(m)) for m in stack_models]))
    labels = [stack.pair.tool.labels, stack.pair.affected.labels, stack.pair.relation.labels]
    stack_weights = []
    for t, a, r in triples:
        g = (labels[0][t], labels[1][a], labels[2][r])
        stack_weights.append(0.0 if min(g) < 0 else float(stack.pair.joint[g]))
    rows = []
    for i, codes in enumerate(candidates):
        predictions = [ref.accepts(m, codes) for m in carry_models]
        rows.append((ref.gain(carry_weights, predictions, epsilon), "carry", i, -1))
    for i, j in itertools.permutations(range(len(candidates)), 2):
        predictions = _pair_predictions(universe, stack_models, triples, candidates[i],
                                        candidates[j])
        rows.append((ref.gain(stack_weights, predictions, epsilon), "stack", i, j))
    rows.sort(key=lambda r: (-round(r[0], 12), r[1], r[2], r[3]))

    ranked = select_experiments(beliefs, candidates, k=len(rows))
    assert len(ranked) == len(rows)
    for mine, (gain, name, i, j) in zip(ranked, rows):
        assert abs(mine.gain - gain) < TOL
        assert (mine.affordance, mine.tool, -1 if mine.affected is None else mine.affected) == (
            name, i, j)

    # Ideal requests: the largest gain over every combination (pairs of combinations).
    everything = ref.grid(universe)
    best_single = max(ref.gain(carry_weights, [ref.accepts(m, u) for m in carry_models], epsilon)
                      for u in everything)
    assert abs(ideal_experiment(carry).gain - best_single) < TOL
    acc = [np.array([[ref.accepts(m, u) for u in everything] for m in models], dtype=float)
           for models in stack_models[:2]]
    rel_codes = {rel: k for k, rel in enumerate(itertools.product(range(3), repeat=len(
        [c for c in universe.categories if c.ordinal])))}
    acc_r = np.array([[ref.accepts(m, rel) for rel in rel_codes] for m in stack_models[2]],
                     dtype=float)
    w = np.zeros([len(m) for m in stack_models])
    for triple, weight in zip(triples, stack_weights):
        w[triple] = weight
    rel_index = np.array([[rel_codes[ref.relate(universe, u, v)] for v in everything]
                          for u in everything])
    votes = np.einsum("tar,tu,av,ruv->uv", w, acc[0], acc[1], acc_r[:, rel_index]) / w.sum()
    ideal = ideal_experiment(stack)
    assert abs(ideal.gain - gain_from_vote(votes, epsilon).max()) < TOL
