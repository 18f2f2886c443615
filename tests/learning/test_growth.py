"""Pools that grow (learning.growth): the misfit test, the grown options, and exactness
against brute force (every model of the final pool, its mistakes counted outcome by
outcome, the posterior from Bayes' rule by hand)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.stats import binom

from learning.growth import ALPHA, grown_space, misfit, poorly_explained
from learning.pools import Demonstration, Outcome, generate_beliefs
from learning.replay import replay
from learning.universe import Universe
from tests.learning.reference import accepts, predicates

U = Universe.of({"size": ["small", "medium", "large"], "weight": ["light", "heavy"],
                 "color": ["red", "blue", "green"]}, ordinal=["size", "weight"])
SMALL, MEDIUM, LARGE = 0, 1, 2


def _o(size, weight, color):
    return np.array([size, weight, color])


def _truth_carry(codes):
    """The room's truth: small or medium carries, whatever the weight and colour."""
    return codes[0] in (SMALL, MEDIUM)


DEMOS = [Demonstration("carry", _o(SMALL, w, c)) for w in (0, 1) for c in (0, 1, 2)]
ROOM = [_o(s, w, c) for s in range(3) for w in range(2) for c in range(3)]


def _outcomes(rounds=3):
    return [Outcome("carry", x, None, _truth_carry(x)) for _ in range(rounds) for x in ROOM]


def test_misfit_is_the_binomial_tail_and_the_test_has_its_level():
    assert misfit(20, 0, 0.05) == 1.0
    assert misfit(10, 1, 0.05) == pytest.approx(1 - 0.95 ** 10)
    assert misfit(5, 1, 0.0) == 0.0
    # At its level: a true model (Binomial(n, ε) mistakes) fails the test with probability
    # at most ALPHA, summed exactly over its mistake counts.
    for n, eps in ((20, 0.05), (60, 0.05), (200, 0.1)):
        rate = sum(binom.pmf(d, n, eps) for d in range(n + 1) if misfit(n, d, eps) < ALPHA)
        assert 0 < rate <= ALPHA


def test_a_pool_the_demonstrations_built_holds_no_model_of_the_room():
    [belief] = generate_beliefs(U, {"carry": ("tool",)}, DEMOS).values()
    # Demonstrations only showed small objects: size is {small} or unconstrained.
    assert belief.space("tool").options[0] == (0b111, 0b001)
    for outcome in _outcomes():
        belief.update(outcome.tool, None, outcome.success)
    assert poorly_explained(belief, len(_outcomes()))


def test_outcomes_grow_the_pool_until_it_holds_the_rooms_model():
    outcomes = _outcomes()
    [belief] = replay(U, {"carry": ("tool",)}, DEMOS, outcomes).values()
    options = belief.space("tool").options
    assert 0b011 in options[0], options  # small or medium, from the successes
    assert 0b001 in options[0]  # the demonstrations' options stay
    best = belief.space("tool").model(int(np.argmax(belief.single.posterior())))
    assert best.constraints == {"size": ("small", "medium")}
    assert all(_truth_carry(x) == bool(p > 0.5) for x, p in zip(ROOM, belief.vote(np.stack(ROOM))))
    assert not poorly_explained(belief, len(outcomes))


def test_the_grown_posterior_is_bayes_over_the_final_pool_by_brute_force():
    rng = np.random.default_rng(3)
    outcomes = [Outcome("carry", o.tool, None, o.success ^ (rng.random() < 0.05))
                for o in _outcomes(4)]
    [belief] = replay(U, {"carry": ("tool",)}, DEMOS, outcomes, epsilon=0.05).values()
    space = belief.space("tool")
    assert 0b011 in space.options[0]  # it grew
    mistakes = [sum(accepts(model, o.tool) != o.success for o in outcomes)
                for model in predicates(space)]
    np.testing.assert_array_equal(belief.single.mistakes.reshape(-1), mistakes)
    weights = np.array([0.05 ** d * 0.95 ** (len(outcomes) - d) for d in mistakes])
    np.testing.assert_allclose(belief.single.posterior().reshape(-1), weights / weights.sum(),
                               rtol=1e-9)


def test_outcomes_the_pool_explains_never_grow_it():
    # The room's truth is the demonstrations' own model: size small.
    outcomes = [Outcome("carry", x, None, bool(x[0] == SMALL)) for _ in range(3) for x in ROOM]
    [belief] = replay(U, {"carry": ("tool",)}, DEMOS, outcomes).values()
    [fresh] = generate_beliefs(U, {"carry": ("tool",)}, DEMOS).values()
    assert belief.space("tool").options == fresh.space("tool").options


def test_without_noise_the_pool_never_grows():
    [belief] = generate_beliefs(U, {"carry": ("tool",)}, DEMOS, epsilon=0.0).values()
    assert not poorly_explained(belief, 10)


def test_failures_let_a_model_drop_a_value_the_positives_show_rarely():
    # Positives mostly red, one noisy blue success; failures mostly blue.
    positives = np.array([[0, 0, 0]] * 9 + [[0, 0, 1]])
    negatives = np.array([[0, 0, 1]] * 6)
    [base] = generate_beliefs(U, {"carry": ("tool",)},
                              [Demonstration("carry", _o(0, 0, 0))]).values()
    space, _ = grown_space(U, base.space("tool"), positives, negatives, 0.05)
    assert 0b001 in space.options[2]  # red only: blue's failures outweigh its one success
    assert space.options[2][0] == 0b111 and set(base.space("tool").options[2]) <= set(
        space.options[2])  # the demonstrations' options stay


PAIR_U = Universe.of({"size": ["small", "medium", "large"], "open": ["no", "yes"]},
                     ordinal=["size"])


def _stack_truth(tool, affected):
    """The room: a tool stacks on any lower object of at least its size, open or not (the
    demonstrations only showed small tools on larger, closed objects)."""
    return tool[0] <= affected[0]


def test_a_pair_pool_grows_and_its_joint_posterior_is_bayes_by_brute_force():
    objects = [np.array([s, o]) for s in range(3) for o in range(2)]
    demos = [Demonstration("stack", np.array([SMALL, 0]), np.array([s, 0]))
             for s in (MEDIUM, LARGE)]
    outcomes = [Outcome("stack", t, a, _stack_truth(t, a))
                for _ in range(2) for t, a in itertools.product(objects, objects)]
    [belief] = replay(PAIR_U, {"stack": ("tool", "affected")}, demos, outcomes).values()
    [fresh] = generate_beliefs(PAIR_U, {"stack": ("tool", "affected")}, demos).values()
    assert fresh.space("relation").options == ((0b111, 0b001),)  # smaller, or anything
    assert 0b011 in belief.space("relation").options[0]  # grew: smaller or equal
    spaces = [belief.space(r) for r in ("tool", "affected", "relation")]
    groups = [belief.pair.roles()[r].labels for r in ("tool", "affected", "relation")]
    models = [predicates(s) for s in spaces]
    relational = PAIR_U.relational()
    for (i, mt), (j, ma), (k, mr) in itertools.product(*(enumerate(m) for m in models)):
        count = sum((accepts(mt, o.tool) and accepts(ma, o.affected)
                     and accepts(mr, PAIR_U.relate(o.tool, o.affected))) != o.success
                    for o in outcomes)
        assert belief.pair.mistakes[groups[0][i], groups[1][j], groups[2][k]] == count
    assert relational.categories  # the relation pool took part
    votes = belief.vote_pairs(np.stack(objects), np.stack(objects))
    for (a, t), (b, x) in itertools.product(enumerate(objects), enumerate(objects)):
        assert (votes[a, b] > 0.5) == _stack_truth(t, x)


def test_a_pool_no_model_fits_is_looked_at_again_only_when_the_outcomes_doubled():
    """Random outcomes fit no model: the test keeps failing, and growth is attempted at
    outcome counts that at least double (O(log n) looks at the evidence, not one per
    outcome); a replay marks the last attempt on the belief, as the stored one keeps it."""
    rng = np.random.default_rng(7)
    outcomes = [Outcome("carry", x, None, bool(rng.random() < 0.5))
                for _ in range(12) for x in ROOM]
    attempts = []
    for n in range(1, len(outcomes) + 1):
        [belief] = replay(U, {"carry": ("tool",)}, DEMOS, outcomes[:n]).values()
        if not attempts or belief.grown_at != attempts[-1]:
            attempts.append(belief.grown_at)
    attempts = [a for a in attempts if a]
    assert attempts and poorly_explained(belief, len(outcomes))
    assert all(b >= 2 * a for a, b in zip(attempts, attempts[1:])), attempts
    assert len(attempts) <= int(np.log2(len(outcomes))) + 1
