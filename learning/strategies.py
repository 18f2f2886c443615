"""Experiment strategies behind one small protocol.

- ``info_gain`` (default): the candidates of largest information gain (paper 001).
- ``random``: uniformly random candidates from a seeded generator.
- ``learning_progress``: paper 002's intrinsic motivation: the affordance whose
  prediction accuracy rises fastest, then the object farthest from those explored.
- ``linear``: the paper's baseline, testing candidate models one by one: the first
  surviving hypothesis (in enumeration order, weight at least the listing floor of the
  heaviest; for two-role affordances the first such joint triple) is tested by the
  candidate on which its prediction differs most from the current vote; when no
  candidate tells it apart, the next affordance's is tested.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from learning.belief import visible
from learning.errors import InvalidParameter
from learning.information import gain_from_vote, predictive
from learning.pools import AffordanceBelief
from learning.selection import (Excluded, RankedExperiment, candidate_table, open_cases,
                                select_experiments)

__all__ = ["Strategy", "InfoGain", "RandomStrategy", "Linear", "LearningProgress", "Step",
           "make_strategy", "learning_progress", "smoothed_accuracy", "STRATEGIES", "REGISTRY",
           "NEEDS_HISTORY"]


class Strategy(Protocol):
    name: str

    def choose(self, beliefs: Mapping[str, AffordanceBelief], objects: np.ndarray,
               k: int = 1, exclude: Excluded | None = None) -> list[RankedExperiment]:
        """Up to ``k`` experiments to run next, none of them among ``exclude``."""
        ...


def _ranked(belief: AffordanceBelief, tool: int, affected: int, vote: float) -> RankedExperiment:
    return RankedExperiment(
        belief.name, int(tool), None if affected < 0 else int(affected),
        float(gain_from_vote(vote, belief.epsilon)), float(predictive(vote, belief.epsilon)),
        float(vote), tuple(f"{belief.name}/{r}" for r in belief.pool_names()))


@dataclass
class InfoGain:
    name: str = "info_gain"
    #: Beliefs of presupposed affordances that ``beliefs`` may leave out (carry, when
    #: only place is asked about): :func:`learning.selection.select_experiments`.
    context: Mapping[str, AffordanceBelief] | None = None

    def choose(self, beliefs, objects, k=1, exclude=None):
        return select_experiments(beliefs, objects, k, exclude, self.context)


@dataclass
class RandomStrategy:
    seed: int = 0
    name: str = "random"
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def choose(self, beliefs, objects, k=1, exclude=None):
        table = []
        for name in sorted(beliefs):
            tool, affected, vote = candidate_table(beliefs[name], objects,
                                                   (exclude or {}).get(name))
            table += [(name, t, a, v) for t, a, v in zip(tool, affected, vote)]
        if not table:
            return []
        picks = self.rng.choice(len(table), size=min(k, len(table)), replace=False)
        return [_ranked(beliefs[table[i][0]], *table[i][1:]) for i in picks]


def _first_model_prediction(belief: AffordanceBelief, objects: np.ndarray) -> np.ndarray | None:
    """Predictions of the first surviving hypothesis on every candidate, or None."""
    n = len(objects)
    if not belief.two_role:
        weights = belief.single.weights.reshape(-1)  # type: ignore[union-attr]
        alive = np.flatnonzero(visible(weights, belief.single.floor))  # type: ignore[union-attr]
        if len(alive) == 0:
            return None
        index = np.unravel_index(alive[0], belief.single.space.shape)  # type: ignore[union-attr]
        space = belief.single.space  # type: ignore[union-attr]
        return np.prod([space.accept[c][index[c], objects[:, c]] for c in range(len(index))],
                       axis=0) if index else np.ones(n)
    pair = belief.pair
    assert pair is not None
    live = np.argwhere(visible(pair.joint, pair.floor))
    if len(live) == 0:
        return None
    # The first surviving joint hypothesis: the lowest group triple, and in each group
    # its first model.
    first = []
    for groups, g in zip((pair.tool, pair.affected, pair.relation), live[0]):
        model = int(np.flatnonzero(groups.labels == g)[0])
        first.append(np.unravel_index(model, groups.space.shape) if groups.space.shape else ())

    def accepts(space, index, codes):
        if not index:
            return np.ones(codes.shape[:-1])
        return np.prod([space.accept[c][index[c], codes[..., c]] for c in range(len(index))],
                       axis=0)

    tool = accepts(pair.tool.space, first[0], objects)
    affected = accepts(pair.affected.space, first[1], objects)
    relation = accepts(pair.relation.space, first[2],
                       belief.universe.relate(objects[:, None, :], objects[None, :, :]))
    both = tool[:, None] * affected[None, :] * relation
    mask = ~np.eye(n, dtype=bool)
    return both[mask]


@dataclass
class Linear:
    name: str = "linear"

    def choose(self, beliefs, objects, k=1, exclude=None):
        objects = np.asarray(objects, dtype=np.int64)
        for name in sorted(beliefs):
            belief = beliefs[name]
            tool, affected, vote = candidate_table(belief, objects)
            prediction = _first_model_prediction(belief, objects)
            if prediction is None:
                continue
            keep = open_cases(tool, affected, (exclude or {}).get(name))
            tool, affected, vote, prediction = (x[keep] for x in (tool, affected, vote,
                                                                  prediction))
            if len(vote) == 0:
                continue
            difference = np.round(np.abs(prediction - vote), 12)
            if difference.max() <= 0:
                continue
            order = np.lexsort((affected, tool, -difference))[:k]
            return [_ranked(belief, tool[i], affected[i], vote[i]) for i in order
                    if difference[i] > 0]
        return []


@dataclass(frozen=True)
class Step:
    """One past experiment of an affordance, as learning progress needs it: whether the
    predictor got it right before seeing the outcome, and the objects it explored."""

    correct: bool
    tool: np.ndarray
    affected: np.ndarray | None = None


def smoothed_accuracy(correct: Sequence[bool], t: int, theta: int) -> float:
    """γ̄(t): the mean of the per-step accuracies γ(t - j), j = 0..θ (those that exist);
    steps are numbered from 1.

    >>> smoothed_accuracy([False, True, True], 3, 5)
    0.6666666666666666
    """
    window = [float(c) for c in correct[max(0, t - theta - 1):t]]
    return sum(window) / len(window) if window else 0.0


def learning_progress(correct: Sequence[bool], tau: int = 2, theta: int = 5) -> float:
    """LP(t) = γ̄(t) − γ̄(t − τ) after the t = len(correct) steps so far (paper 002); an
    affordance with fewer than τ + 1 steps has not shown its progress yet: +∞, so it is
    explored first.

    >>> learning_progress([False, False, True, True], tau=2, theta=0)
    1.0
    """
    t = len(correct)
    if t < tau + 1:
        return math.inf
    return smoothed_accuracy(correct, t, theta) - smoothed_accuracy(correct, t - tau, theta)


def _onehot(universe, codes: np.ndarray) -> np.ndarray:
    offsets = np.cumsum((0,) + universe.sizes[:-1])
    out = np.zeros((len(codes), universe.n_values))
    out[np.arange(len(codes))[:, None], offsets + codes] = 1.0
    return out


@dataclass
class LearningProgress:
    """Intrinsically motivated exploration (paper 002): the affordance whose predictor's
    accuracy rises fastest (LP, ε-greedy), then the object (pair) farthest in total
    Euclidean distance (one-hot property values) from the objects it already explored.

    ``history`` gives, per affordance, its experiments so far in order. A step's accuracy
    γ(t) is whether the prediction made before the outcome (P(success) ≥ 0.5) was right:
    the ratio of correct predictions on the objects explored at that step.
    """

    history: Mapping[str, Sequence[Step]] = field(default_factory=dict)
    seed: int = 0
    tau: int = 2
    theta: int = 5
    greedy: float = 0.05
    name: str = "learning_progress"
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def progress(self) -> dict[str, float]:
        return {name: learning_progress([s.correct for s in steps], self.tau, self.theta)
                for name, steps in self.history.items()}

    def _affordance(self, names: list[str]) -> str:
        if self.rng.random() < self.greedy:
            return names[int(self.rng.integers(len(names)))]
        lp = {name: learning_progress([s.correct for s in self.history.get(name, ())],
                                      self.tau, self.theta) for name in names}
        return max(names, key=lambda name: (lp[name], -names.index(name)))

    def choose(self, beliefs, objects, k=1, exclude=None):
        objects = np.asarray(objects, dtype=np.int64)
        names = sorted(beliefs)
        if not names or len(objects) == 0:
            return []
        name = self._affordance(names)
        belief = beliefs[name]
        tool, affected, vote = candidate_table(belief, objects, (exclude or {}).get(name))
        if len(tool) == 0:
            return []
        explored = self.history.get(name, ())
        features = _onehot(belief.universe, objects)
        distance = np.zeros(len(tool))
        if explored:
            seen_tools = _onehot(belief.universe, np.stack([s.tool for s in explored]))
            distance += np.linalg.norm(features[tool][:, None, :] - seen_tools[None],
                                       axis=2).sum(axis=1)
            if belief.two_role:
                seen = _onehot(belief.universe, np.stack([s.affected for s in explored]))
                distance += np.linalg.norm(features[affected][:, None, :] - seen[None],
                                           axis=2).sum(axis=1)
        order = np.lexsort((affected, tool, -np.round(distance, 9)))[:k]
        return [_ranked(belief, tool[i], affected[i], vote[i]) for i in order]


#: Each strategy by name, built from a seed (``random`` and ``learning_progress`` use it)
#: and the history of experiments (``learning_progress``). A new strategy registers
#: itself here; the service's schemas take their choices from this.
REGISTRY: dict[str, Callable[[int, Mapping[str, Sequence[Step]]], Strategy]] = {
    "info_gain": lambda seed, history: InfoGain(),
    "random": lambda seed, history: RandomStrategy(seed),
    "linear": lambda seed, history: Linear(),
    "learning_progress": lambda seed, history: LearningProgress(history, seed),
}
STRATEGIES = tuple(REGISTRY)
#: The strategies that choose from the history of experiments (the caller supplies it).
NEEDS_HISTORY = frozenset({"learning_progress"})


def make_strategy(name: str, *, seed: int = 0,
                  history: Mapping[str, Sequence[Step]] | None = None) -> Strategy:
    factory = REGISTRY.get(name)
    if factory is None:
        raise InvalidParameter(f"strategy must be one of {', '.join(STRATEGIES)}, not {name!r}",
                               field="strategy")
    return factory(seed, history or {})
