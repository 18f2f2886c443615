"""Where no hypothesis fits the evidence, information gain can stay high on the same cases
for good; a cap on how often one case is tried (``exclude``) ends the loop there."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from learning.pools import Demonstration, generate_beliefs
from learning.selection import open_cases, select_experiments
from learning.stopping import MAX_TRIALS, should_stop
from learning.strategies import make_strategy
from learning.universe import Universe

UNIVERSE = Universe.of({"size": ["small", "large"], "colour": ["red", "blue"]})
SMALL_RED, LARGE_RED, SMALL_BLUE, LARGE_BLUE = ([0, 0], [1, 0], [0, 1], [1, 1])
#: Demonstrated small and red: the pool is size (any or small) x colour (any or red). A
#: large red object is carried, a small blue one too, a large blue one not: three models
#: mispredict one of the three each, so every round of them leaves the posterior split.
OBJECTS = np.array([SMALL_RED, LARGE_RED, SMALL_BLUE, LARGE_BLUE])
OUTCOME = {0: True, 1: True, 2: True, 3: False}


def _beliefs():
    demos = [Demonstration("carry", np.array(SMALL_RED))] * 2
    return generate_beliefs(UNIVERSE, {"carry": ("tool",)}, demos, epsilon=0.05)


def _loop(max_trials: int | None, budget: int = 40) -> tuple[int, Counter]:
    beliefs, tried = _beliefs(), Counter()
    for step in range(budget):
        exclude = ({"carry": np.array([(t, -1) for t, n in tried.items() if n >= max_trials])}
                   if max_trials is not None and any(n >= max_trials for n in tried.values())
                   else None)
        if should_stop(beliefs, OBJECTS, 0.01, exclude).stop:
            return step, tried
        [choice] = select_experiments(beliefs, OBJECTS, 1, exclude)
        tried[choice.tool] += 1
        beliefs["carry"].update(OBJECTS[choice.tool], None, OUTCOME[choice.tool])
    return budget, tried


def test_without_a_cap_the_same_cases_are_tried_to_the_budget():
    steps, tried = _loop(None)
    assert steps == 40 and tried[1] + tried[2] + tried[3] == 40


def test_with_a_cap_each_case_is_tried_at_most_that_often_and_the_loop_stops():
    steps, tried = _loop(MAX_TRIALS)
    assert steps < 40
    assert max(tried.values()) <= MAX_TRIALS
    assert tried[1] == tried[2] == tried[3] == MAX_TRIALS


@pytest.mark.parametrize("strategy", ["info_gain", "random", "linear", "learning_progress"])
def test_no_strategy_proposes_an_excluded_case(strategy):
    beliefs = _beliefs()
    exclude = {"carry": np.array([(1, -1), (3, -1)])}
    for seed in range(5):
        chosen = make_strategy(strategy, seed=seed).choose(beliefs, OBJECTS, 4, exclude)
        assert chosen and all(c.tool not in (1, 3) for c in chosen), (strategy, chosen)


def test_open_cases_for_pairs_and_single_roles():
    tool, affected = np.array([0, 0, 1, 2]), np.array([1, 2, 0, 0])
    assert open_cases(tool, affected, np.array([(0, 2), (2, 0)])).tolist() == [
        True, False, True, False]
    assert open_cases(np.arange(3), np.full(3, -1), np.array([(1, -1)])).tolist() == [
        True, False, True]
    assert open_cases(np.arange(3), np.full(3, -1), None).all()
