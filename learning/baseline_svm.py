"""The baseline learner of paper 002: per affordance, an RBF support-vector machine on
one-hot property features, with sequential forward feature selection.

A single-role case is the object's one-hot values; a pair is the tool's, the affected
object's and the pair's ordinal relations (smaller / equal / larger per ordinal
category), one-hot. The selected features are the learner's "distinctive features",
the counterpart of the causal models' explanations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sklearn.feature_selection import SequentialFeatureSelector
from sklearn.svm import SVC

from learning.errors import InvalidParameter
from learning.universe import RELATIONS, Universe

__all__ = ["FeatureSVM", "features", "feature_names", "MAX_FEATURES"]

#: Paper 002 keeps at most this many distinctive features.
MAX_FEATURES = 10


def _onehot(sizes: Sequence[int], codes: np.ndarray) -> np.ndarray:
    offsets = np.cumsum((0, *sizes[:-1]))
    out = np.zeros((len(codes), sum(sizes)))
    if len(codes):
        out[np.arange(len(codes))[:, None], offsets + codes] = 1.0
    return out


def features(universe: Universe, tools: np.ndarray, affected: np.ndarray | None = None
             ) -> np.ndarray:
    """One-hot features of objects, or of (tool, affected) pairs with their relations."""
    tools = np.asarray(tools, dtype=np.int64).reshape(-1, len(universe.categories))
    parts = [_onehot(universe.sizes, tools)]
    if affected is not None:
        affected = np.asarray(affected, dtype=np.int64).reshape(-1, len(universe.categories))
        relational = universe.relational()
        parts += [_onehot(universe.sizes, affected),
                  _onehot(relational.sizes, universe.relate(tools, affected))]
    return np.hstack(parts)


def feature_names(universe: Universe, two_role: bool) -> list[str]:
    """The name of each feature column: ``size=small``, ``affected size=small``,
    ``relation size=smaller``."""
    own = [f"{c.name}={v}" for c in universe.categories for v in c.values]
    if not two_role:
        return own
    relations = [f"relation {c.name}={r}" for c in universe.relational().categories
                 for r in RELATIONS]
    return [f"tool {n}" for n in own] + [f"affected {n}" for n in own] + relations


@dataclass
class FeatureSVM:
    """An RBF SVC on the features forward selection keeps (at most ``max_features``,
    chosen by cross-validated accuracy where both labels have at least two examples);
    with one label only it predicts that label."""

    max_features: int = MAX_FEATURES
    seed: int = 0

    def fit(self, x: np.ndarray, y: np.ndarray, names: Sequence[str]) -> "FeatureSVM":
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=bool)
        if len(x) != len(y) or len(x) == 0:
            raise InvalidParameter(f"{len(x)} cases for {len(y)} labels", field="y")
        self.names = list(names)
        self.constant: bool | None = None
        if len(set(y.tolist())) < 2:
            self.constant, self.selected = bool(y[0]), []
            return self
        informative = np.flatnonzero(x.std(axis=0) > 0)  # a constant column tells nothing
        folds = min(5, int(min(y.sum(), (~y).sum())))
        k = min(self.max_features, len(informative))
        if folds >= 2 and k < len(informative):
            selector = SequentialFeatureSelector(SVC(kernel="rbf"), n_features_to_select=k,
                                                 direction="forward", cv=folds)
            selector.fit(x[:, informative], y)
            self.columns = informative[selector.get_support()]
            self.selected = [self.names[c] for c in self.columns]
        else:
            # Too few examples of a label to cross-validate a selection (or nothing to
            # select): every informative feature, none reported as distinctive.
            self.columns, self.selected = informative, []
        self.model = SVC(kernel="rbf", random_state=self.seed).fit(x[:, self.columns], y)
        return self

    def predict(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64)
        if self.constant is not None:
            return np.full(len(x), self.constant)
        return self.model.predict(x[:, self.columns]).astype(bool)
