"""Noise: a noise-aware belief keeps the true model on top; the paper's hard pruning loses it."""

from __future__ import annotations

from tests.learning.noise_trials import rate


def test_noise_aware_belief_keeps_the_true_model_on_top():
    counts = rate(0.1, trials=100)
    print(f"epsilon=0.1, 10% flipped, 50 experiments: {counts}")
    assert counts["kept"] >= 95, counts


def test_hard_pruning_loses_the_true_model_under_noise():
    counts = rate(0.0, trials=100)
    print(f"epsilon=0, 10% flipped, 50 experiments: {counts}")
    assert counts["pruned"] > 0, counts
