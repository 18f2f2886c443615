"""Evaluation metrics against values computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from learning.errors import InvalidParameter
from learning.metrics import (
    Confusion,
    baselines,
    confusion,
    distinguishable_classes,
    effective_models,
    lower_bound,
)
from learning.pools import Demonstration, generate_beliefs
from learning.universe import Universe

T, F = True, False


def test_scores_of_a_skewed_case_by_hand():
    truth = np.array([T, T, F, F, F, F, F, F, F, F])
    predicted = np.array([T, F, T, F, F, F, F, F, F, F])
    c = confusion(truth, predicted)
    assert (c.tp, c.fp, c.tn, c.fn) == (1, 1, 7, 1)
    assert c.accuracy == 0.8
    assert c.recall == 0.5 and c.precision == 0.5 and c.specificity == 7 / 8
    assert c.balanced_accuracy == (0.5 + 7 / 8) / 2
    # "No" everywhere scores 80% too, but a balanced accuracy of exactly one half.
    no = baselines(truth, truth)["all_no"]
    assert no.accuracy == 0.8 and no.balanced_accuracy == 0.5 and math.isnan(no.precision)
    assert (c + no).cases == 20


def test_baselines_by_hand():
    truth = np.array([T, F, F, F])
    trained_on = np.array([T, T, T, F])  # the training environment mostly affords
    scores = baselines(truth, trained_on)
    assert scores["all_no"].accuracy == 0.75
    assert scores["all_yes"].accuracy == 0.25 and scores["all_yes"].balanced_accuracy == 0.5
    assert scores["majority"].accuracy == 0.25  # it predicts "yes"
    assert baselines(truth, np.array([T, F]))["majority"].accuracy == 0.75  # ties say "no"


def test_one_class_only_scores_on_that_class():
    c = confusion(np.array([F, F, F]), np.array([F, T, F]))
    assert math.isnan(c.recall) and c.balanced_accuracy == pytest.approx(2 / 3)


def test_effective_number_of_models_and_the_lower_bound():
    assert effective_models(np.ones(8)) == pytest.approx(8.0)
    assert effective_models(np.array([3.0, 1.0])) == pytest.approx(2 ** (
        -(0.75 * math.log2(0.75) + 0.25 * math.log2(0.25))))
    # Groups of equal weight: 2 models of weight 1 and 2 of weight 0 are worth 2.
    assert effective_models(np.array([1.0, 0.0]), np.array([2, 2])) == pytest.approx(2.0)
    assert [lower_bound(n) for n in (1, 2, 4, 5, 16, 17)] == [0, 1, 2, 3, 4, 5]
    with pytest.raises(InvalidParameter):
        lower_bound(0)
    with pytest.raises(InvalidParameter):
        confusion(np.array([T]), np.array([T, F]))


def test_distinguishable_classes_on_the_available_objects():
    u = Universe.of({"weight": ["light", "heavy"], "size": ["small", "large"]},
                    ordinal=["weight", "size"])
    demos = [Demonstration("carry", u.encode({"weight": "light", "size": "small"}))]
    carry = generate_beliefs(u, {"carry": ("tool",)}, demos)["carry"]
    # Four models: ⊤, light, small, light ∧ small.
    assert carry.single.space.size == 4
    everything = np.array([[0, 0], [0, 1], [1, 0], [1, 1]])
    assert distinguishable_classes(carry, everything) == 4
    # Only light objects available: "light" is "⊤" and "light ∧ small" is "small" there.
    assert distinguishable_classes(carry, np.array([[0, 0], [0, 1]])) == 2
    # One object that every model accepts: one class, nothing to learn.
    assert distinguishable_classes(carry, np.array([[0, 0]])) == 1
