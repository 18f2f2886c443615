"""The SVM baseline of paper 002: forward selection finds the one feature that decides."""

from __future__ import annotations

import numpy as np

from learning.baseline_svm import FeatureSVM, feature_names, features
from learning.universe import Universe

U = Universe.of({"weight": ["light", "medium", "heavy"], "size": ["small", "medium", "large"],
                 "color": ["red", "green", "blue"]}, ordinal=["weight", "size"])


def test_forward_selection_picks_the_deciding_feature_first():
    rng = np.random.default_rng(0)
    codes = np.stack([rng.integers(0, 3, 60) for _ in range(3)], axis=1)
    y = codes[:, 0] != 2  # everything but heavy affords: weight decides
    names = feature_names(U, two_role=False)
    svm = FeatureSVM(max_features=1).fit(features(U, codes), y, names)
    assert svm.selected == ["weight=heavy"]
    test = np.stack([rng.integers(0, 3, 40) for _ in range(3)], axis=1)
    assert (svm.predict(features(U, test)) == (test[:, 0] != 2)).all()


def test_pairs_have_tool_affected_and_relation_features():
    tools, affected = np.array([[0, 0, 0], [2, 2, 1]]), np.array([[1, 1, 2], [0, 0, 0]])
    x = features(U, tools, affected)
    names = feature_names(U, two_role=True)
    assert x.shape == (2, len(names)) == (2, 9 + 9 + 6)
    assert names[-1] == "relation size=larger" and x[1, names.index("relation weight=larger")]


def test_one_label_only_predicts_it():
    codes = np.array([[0, 0, 0], [0, 1, 2]])
    svm = FeatureSVM().fit(features(U, codes), np.array([True, True]),
                           feature_names(U, two_role=False))
    assert svm.predict(features(U, np.array([[2, 2, 2]]))).tolist() == [True]
    assert svm.selected == []
