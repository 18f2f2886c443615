"""Experiment strategies behind one small protocol.

- ``info_gain`` (default): the candidates of largest information gain (paper 001).
- ``random``: uniformly random candidates from a seeded generator.
- ``linear``: the paper's baseline, testing candidate models one by one: the first
  surviving hypothesis (in enumeration order, weight at least the listing floor of the
  heaviest; for two-role affordances the first such joint triple) is tested by the
  candidate on which its prediction differs most from the current vote; when no
  candidate tells it apart, the next affordance's is tested.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from learning.belief import visible
from learning.errors import InvalidParameter
from learning.information import gain_from_vote, predictive
from learning.pools import AffordanceBelief
from learning.selection import RankedExperiment, candidate_table, select_experiments

__all__ = ["Strategy", "InfoGain", "RandomStrategy", "Linear", "make_strategy", "STRATEGIES",
           "REGISTRY"]


class Strategy(Protocol):
    name: str

    def choose(self, beliefs: Mapping[str, AffordanceBelief], objects: np.ndarray,
               k: int = 1) -> list[RankedExperiment]:
        """Up to ``k`` experiments to run next."""
        ...


def _ranked(belief: AffordanceBelief, tool: int, affected: int, vote: float) -> RankedExperiment:
    return RankedExperiment(
        belief.name, int(tool), None if affected < 0 else int(affected),
        float(gain_from_vote(vote, belief.epsilon)), float(predictive(vote, belief.epsilon)),
        float(vote), tuple(f"{belief.name}/{r}" for r in belief.pool_names()))


@dataclass
class InfoGain:
    name: str = "info_gain"

    def choose(self, beliefs, objects, k=1):
        return select_experiments(beliefs, objects, k)


@dataclass
class RandomStrategy:
    seed: int = 0
    name: str = "random"
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def choose(self, beliefs, objects, k=1):
        table = []
        for name in sorted(beliefs):
            tool, affected, vote = candidate_table(beliefs[name], objects)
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

    def choose(self, beliefs, objects, k=1):
        objects = np.asarray(objects, dtype=np.int64)
        for name in sorted(beliefs):
            belief = beliefs[name]
            tool, affected, vote = candidate_table(belief, objects)
            prediction = _first_model_prediction(belief, objects)
            if prediction is None or len(vote) == 0:
                continue
            difference = np.round(np.abs(prediction - vote), 12)
            if difference.max() <= 0:
                continue
            order = np.lexsort((affected, tool, -difference))[:k]
            return [_ranked(belief, tool[i], affected[i], vote[i]) for i in order
                    if difference[i] > 0]
        return []


#: Each strategy by name, built from a seed (only ``random`` uses it). A new strategy
#: registers itself here; the service's schemas take their choices from this.
REGISTRY: dict[str, Callable[[int], Strategy]] = {
    "info_gain": lambda seed: InfoGain(),
    "random": lambda seed: RandomStrategy(seed),
    "linear": lambda seed: Linear(),
}
STRATEGIES = tuple(REGISTRY)


def make_strategy(name: str, *, seed: int = 0) -> Strategy:
    factory = REGISTRY.get(name)
    if factory is None:
        raise InvalidParameter(f"strategy must be one of {', '.join(STRATEGIES)}, not {name!r}",
                               field="strategy")
    return factory(seed)
