"""The learning-progress strategy (paper 002) chooses as its rule says: the affordance
whose smoothed prediction accuracy rose most over τ steps (unexplored ones first), then
the object farthest from those already explored."""

from __future__ import annotations

import math

import numpy as np
import pytest

from learning.pools import Demonstration, generate_beliefs
from learning.strategies import (
    LearningProgress,
    Step,
    learning_progress,
    make_strategy,
    smoothed_accuracy,
)
from learning.universe import Universe

U = Universe.of({"weight": ["light", "medium", "heavy"], "size": ["small", "medium", "large"],
                 "color": ["red", "blue"]}, ordinal=["weight", "size"])
OBJECTS = np.array([[0, 0, 0], [0, 0, 1], [2, 2, 1], [1, 1, 0], [0, 2, 0]])
T, F = True, False


def test_smoothed_accuracy_and_progress_by_hand():
    correct = [F, F, T, F, T, T, T]
    # γ̄(7) over steps 2..7 (θ = 5): 4/6; γ̄(5) over steps 1..5: 2/5.
    assert smoothed_accuracy(correct, 7, 5) == pytest.approx(4 / 6)
    assert smoothed_accuracy(correct, 5, 5) == pytest.approx(2 / 5)
    assert learning_progress(correct, tau=2, theta=5) == pytest.approx(4 / 6 - 2 / 5)
    assert learning_progress([T, F], tau=2) == math.inf  # not enough steps yet
    # Accuracy that stopped rising shows no progress, however high it is.
    assert learning_progress([T] * 8) == 0.0


def _beliefs():
    demos = [Demonstration("carry", OBJECTS[0]), Demonstration("place", OBJECTS[0]),
             Demonstration("place", OBJECTS[1])]
    return generate_beliefs(U, {"carry": ("tool",), "place": ("tool",)}, demos)


def _steps(pattern, tool=OBJECTS[0]):
    return [Step(c, tool) for c in pattern]


def test_the_affordance_of_largest_progress_is_chosen():
    beliefs = _beliefs()
    # carry's accuracy rises over the last steps; place's is high but flat.
    history = {"carry": _steps([F, F, F, T, T]), "place": _steps([T, T, T, T, T])}
    strategy = LearningProgress(history, seed=0, greedy=0.0)
    assert strategy.progress()["carry"] > strategy.progress()["place"] == 0.0
    [choice] = strategy.choose(beliefs, OBJECTS)
    assert choice.affordance == "carry"
    # An affordance not explored yet goes first.
    fresh = LearningProgress({"carry": _steps([F, F, F, T, T])}, seed=0, greedy=0.0)
    assert fresh.choose(beliefs, OBJECTS)[0].affordance == "place"


def test_the_object_farthest_from_the_explored_ones_is_chosen():
    beliefs = _beliefs()
    # Explored light small red: the heavy large blue object differs in every category.
    history = {"carry": _steps([F, F, F, T, T], tool=OBJECTS[0]), "place": _steps([T] * 5)}
    [choice] = LearningProgress(history, seed=0, greedy=0.0).choose(beliefs, OBJECTS)
    assert (choice.affordance, choice.tool) == ("carry", 2)


def test_exploration_is_epsilon_greedy_and_seeded():
    beliefs = _beliefs()
    history = {"carry": _steps([F, F, F, T, T]), "place": _steps([T] * 5)}
    picks = [LearningProgress(history, seed=s).choose(beliefs, OBJECTS)[0].affordance
             for s in range(400)]
    # With ε = 0.05 about 2.5% of the choices are place (a random pick of two).
    assert 0 < picks.count("place") < 40
    again = [LearningProgress(history, seed=s).choose(beliefs, OBJECTS)[0].affordance
             for s in range(400)]
    assert picks == again
    assert isinstance(make_strategy("learning_progress", seed=3, history=history),
                      LearningProgress)
