"""Experiment executors behind one protocol: given an experiment, say what happened.

``table`` looks outcomes up in measured ground-truth labels, optionally flipping each
with seeded noise (for fast, exact benchmarks). The simulator adds ``sim``; robots that
claim experiments over HTTP are the third way.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from learning.errors import InvalidParameter, LearningError

__all__ = ["Execution", "Executor", "TableExecutor", "ExecutionError", "MissingGroundTruth",
           "NotInScene", "MAX_POSE_NOISE",
           "EXECUTORS"]

#: The largest pose noise (metres of start-pose perturbation) a simulated executor takes.
MAX_POSE_NOISE = 0.05
#: The executors a learning run can use: stored ground truth, the simulated PR2 (a fresh
#: scene per experiment), or the simulated PR2 in one persistent scene with set-up plans.
EXECUTORS = ("table", "sim", "sim-scene")

#: (affordance, tool key, affected key or None)
Case = tuple[str, Any, Any]


class ExecutionError(LearningError):
    """An executor could not carry out the experiment asked of it."""


class MissingGroundTruth(ExecutionError):
    """The table has no label for the experiment asked of it."""


class NotInScene(ExecutionError):
    """The simulated scene has no body for an object the experiment uses."""


@dataclass(frozen=True)
class Execution:
    success: bool
    effects: dict[str, Any] = field(default_factory=dict)
    #: Pictures of the scene by kind (``before``, ``after``), PNG bytes.
    snapshots: Mapping[str, bytes] = field(default_factory=dict)


class Executor(Protocol):
    name: str

    def execute(self, affordance: str, tool: Any, affected: Any = None) -> Execution:
        """Carry out one experiment and report its outcome."""
        ...


@dataclass
class TableExecutor:
    """Outcomes from ground-truth labels; each flipped with probability ``noise``.

    ``presupposes`` maps an affordance to the one its attempts begin with (place ->
    carry): a failure the labels give (not a flipped outcome) is reported with the stage
    the tool's presupposed label says it failed at, as the calibration attempts it replays
    did: before the tool was let go (``effects["failure"] = "not_held"``) where that label
    is false, after it (``"not_kept"``) where it is true."""

    labels: Mapping[Case, bool]
    noise: float = 0.0
    seed: int = 0
    name: str = "table"
    presupposes: Mapping[str, str] = field(default_factory=dict)
    rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.noise, (int, float)) and 0 <= self.noise <= 0.5):
            raise InvalidParameter(f"noise must be in [0, 0.5], not {self.noise!r}", field="noise")
        self.rng = np.random.default_rng(self.seed)

    def runs(self, affordance: str, tool: Any, affected: Any = None) -> bool:
        """Whether the table holds a label for this case (an environment calibrated on a
        sample of its pairs has none for the others)."""
        return (affordance, tool, affected) in self.labels

    def execute(self, affordance: str, tool: Any, affected: Any = None) -> Execution:
        key = (affordance, tool, affected)
        if key not in self.labels:
            raise MissingGroundTruth(f"no ground truth for {affordance} of {tool!r}"
                                     + (f" on {affected!r}" if affected is not None else ""),
                                     field="executor")
        truth = bool(self.labels[key])
        flipped = bool(self.rng.random() < self.noise)
        effects: dict[str, Any] = {"executor": "table", "label": truth, "flipped": flipped}
        first = self.presupposes.get(affordance)
        carried = self.labels.get((first, tool, None)) if first is not None else None
        if not truth and not flipped and carried is not None:
            effects["failure"] = "not_kept" if carried else "not_held"
        return Execution(truth != flipped, effects)
