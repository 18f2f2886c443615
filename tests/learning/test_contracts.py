"""Bad input raises precise LearningError subclasses; replay, strategies and stopping behave."""

from __future__ import annotations

import numpy as np
import pytest

from learning.belief import RoleBelief
from learning.errors import (
    EmptyDemonstrations,
    EmptyPool,
    InvalidParameter,
    LearningError,
    MissingCategory,
    UnknownAffordance,
    UnknownValue,
)
from learning.generation import generate_space
from learning.pools import Demonstration, Outcome, generate_beliefs
from learning.replay import replay
from learning.selection import select_experiments
from learning.space import OptionSpace
from learning.stopping import should_stop
from learning.strategies import make_strategy
from learning.universe import Universe
from learning.voting import label

U = Universe.of({"weight": ["light", "medium", "heavy"], "size": ["small", "medium", "large"],
                 "color": ["red", "blue"]}, ordinal=["weight", "size"])
AFFORDANCES = {"carry": ("tool",), "stack": ("tool", "affected")}


def enc(weight, size, color="red"):
    return U.encode({"weight": weight, "size": size, "color": color})


DEMOS = [Demonstration("carry", enc("light", "small")), Demonstration("carry", enc("medium", "small")),
         Demonstration("carry", enc("light", "medium", "blue")),
         Demonstration("stack", enc("light", "small"), enc("medium", "medium")),
         Demonstration("stack", enc("light", "small", "blue"), enc("heavy", "large"))]
OBJECTS = np.stack([enc(w, s, c) for w in ("light", "medium", "heavy")
                    for s in ("small", "medium", "large") for c in ("red", "blue")])


def test_unknown_value_and_missing_category_name_the_field():
    with pytest.raises(UnknownValue, match="huge") as error:
        U.encode({"weight": "light", "size": "huge", "color": "red"})
    assert error.value.field == "object.size"
    with pytest.raises(UnknownValue) as error:
        U.encode({"weight": "light", "size": "small", "color": "red", "smell": "none"})
    assert error.value.field == "object.smell"
    with pytest.raises(MissingCategory) as error:
        U.encode({"weight": "light", "size": "small"})
    assert error.value.field == "object.color"


def test_encode_many_equals_encode_and_names_the_bad_object():
    good = [{"weight": w, "size": "small", "color": "red"} for w in ("light", "medium", "heavy")]
    np.testing.assert_array_equal(U.encode_many(good), np.stack([U.encode(o) for o in good]))
    assert U.encode_many([]).shape == (0, len(U.categories))
    for bad, field, kind in (
            ({"weight": "light", "size": "huge", "color": "red"}, "objects.1.size", UnknownValue),
            ({**good[0], "smell": "none"}, "objects.1.smell", UnknownValue),
            ({"weight": "light", "size": "small"}, "objects.1.color", MissingCategory)):
        with pytest.raises(kind) as error:
            U.encode_many([good[0], bad, good[1]])
        assert error.value.field == field


def test_empty_demonstrations_for_an_affordance():
    with pytest.raises(EmptyDemonstrations) as error:
        generate_beliefs(U, {"carry": ("tool",), "insert": ("tool", "affected")}, DEMOS[:3])
    assert error.value.field == "insert"
    with pytest.raises(EmptyDemonstrations):
        generate_space(U, np.empty((0, 3), dtype=np.int64))


@pytest.mark.parametrize("epsilon", [-0.1, 0.5, 0.7, float("nan"), "0.1"])
def test_epsilon_outside_its_range(epsilon):
    with pytest.raises(InvalidParameter) as error:
        generate_beliefs(U, AFFORDANCES, DEMOS, epsilon=epsilon)
    assert error.value.field == "epsilon"


@pytest.mark.parametrize("threshold", [0, -0.2, 1.01, float("nan")])
def test_threshold_outside_its_range(threshold):
    with pytest.raises(InvalidParameter) as error:
        generate_beliefs(U, AFFORDANCES, DEMOS, threshold=threshold)
    assert error.value.field == "threshold"
    with pytest.raises(InvalidParameter):
        label(0.5, threshold)


def test_errors_share_one_root_and_no_numpy_traceback():
    for error in (UnknownValue, MissingCategory, EmptyDemonstrations, InvalidParameter,
                  EmptyPool, UnknownAffordance):
        assert issubclass(error, LearningError)
    beliefs = generate_beliefs(U, AFFORDANCES, DEMOS)
    with pytest.raises(InvalidParameter):
        select_experiments(beliefs, OBJECTS, k=0)
    with pytest.raises(InvalidParameter):
        beliefs["carry"].update(enc("light", "small"), enc("light", "small"), True)
    with pytest.raises(InvalidParameter):
        beliefs["stack"].update(enc("light", "small"), None, True)
    with pytest.raises(InvalidParameter):
        make_strategy("clever")


def test_a_contradicted_pool_raises_and_keeps_its_state():
    space = OptionSpace(U, ((0b001,), (0b111,), (0b11,)))  # one model: weight=light
    belief = RoleBelief(space, 0.0)
    with pytest.raises(EmptyPool):
        belief.update(enc("light", "large"), False)
    assert belief.size == 1 and belief.total == 1.0


def test_replay_rebuilds_the_same_posterior():
    rng = np.random.default_rng(7)
    outcomes = []
    live = generate_beliefs(U, AFFORDANCES, DEMOS, epsilon=0.1)
    for _ in range(12):
        name = ["carry", "stack"][int(rng.integers(2))]
        tool = OBJECTS[int(rng.integers(len(OBJECTS)))]
        affected = OBJECTS[int(rng.integers(len(OBJECTS)))] if name == "stack" else None
        success = bool(rng.integers(2))
        live[name].update(tool, affected, success)
        outcomes.append(Outcome(name, tool, affected, success))
    again = replay(U, AFFORDANCES, DEMOS, outcomes, epsilon=0.1)
    np.testing.assert_array_equal(again["carry"].single.weights, live["carry"].single.weights)
    np.testing.assert_array_equal(again["stack"].pair.joint, live["stack"].pair.joint)
    for role in ("tool", "affected", "relation"):
        np.testing.assert_array_equal(again["stack"].model_weights(role),
                                      live["stack"].model_weights(role))
    with pytest.raises(UnknownAffordance):
        replay(U, AFFORDANCES, DEMOS, [Outcome("insert", OBJECTS[0], OBJECTS[1], True)])


def _run(strategy_name, seed=0, limit=200):
    rng = np.random.default_rng(seed)
    # Both rules are models of the generated pools: (light ∨ medium) ∧ (small ∨ medium) for
    # carry; a light tool on a medium or large affected object for stack.
    truth = {"carry": lambda o: o[0] < 2 and o[1] < 2,
             "stack": lambda t, a: t[0] == 0 and a[1] >= 1}
    beliefs = generate_beliefs(U, AFFORDANCES, DEMOS, epsilon=0.0)
    strategy = make_strategy(strategy_name, seed=seed)
    done = 0
    while done < limit and not should_stop(beliefs, OBJECTS).stop:
        choice = strategy.choose(beliefs, OBJECTS, 1)
        if not choice:
            break
        e = choice[0]
        tool = OBJECTS[e.tool]
        affected = None if e.affected is None else OBJECTS[e.affected]
        ok = truth[e.affordance](tool) if affected is None else truth[e.affordance](tool, affected)
        beliefs[e.affordance].update(tool, affected, bool(ok))
        done += 1
    return done, beliefs


def test_strategies_reach_the_stopping_rule_and_info_gain_needs_fewest():
    runs = {name: _run(name) for name in ("info_gain", "linear", "random")}
    for name, (done, beliefs) in runs.items():
        assert should_stop(beliefs, OBJECTS).stop, name
    assert runs["info_gain"][0] <= runs["linear"][0]
    assert runs["info_gain"][0] <= runs["random"][0]
    assert _run("random", seed=3)[0] == _run("random", seed=3)[0]


def test_ranking_is_deterministic_on_ties():
    beliefs = generate_beliefs(U, AFFORDANCES, DEMOS)
    first = select_experiments(beliefs, OBJECTS, k=20)
    assert first == select_experiments(beliefs, OBJECTS, k=20)
    keys = [(-round(e.gain, 12), e.affordance, e.tool, -1 if e.affected is None else e.affected)
            for e in first]
    assert keys == sorted(keys)
    assert all(e.informs for e in first)
    stack = next(e for e in first if e.affordance == "stack")
    assert stack.informs == ("stack/tool", "stack/affected", "stack/relation")


def test_stopping_rule_min_gain():
    beliefs = generate_beliefs(U, AFFORDANCES, DEMOS)
    assert not should_stop(beliefs, OBJECTS).stop
    assert should_stop(beliefs, OBJECTS, min_gain=2.0).stop
    with pytest.raises(InvalidParameter):
        should_stop(beliefs, OBJECTS, min_gain=-1)
