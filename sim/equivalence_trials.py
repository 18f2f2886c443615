"""Paper 000's three equivalence experiments on the simulated PR2, as interaction records.

- ``uncover`` ((actor, action) equivalence, 15 trials per actor–action): a red mark on the
  table is hidden under a blue toy box; the PR2's right arm moves the box aside, its left
  arm without a gripper pokes it, the teleoperator side-pushes it. Effect:
  ``mark_visible``.
- ``colours`` (object equivalence, 25 trials per object): the PR2 pushes a blue and an
  orange box of the same size, mass and surface off the mark. Effect: ``mark_visible``.
- ``push_pull`` (action equivalence, 30 trials per action): the PR2 brings the toy box
  to x = 0.72 ± 0.02 m by pushing it from nearer (x 0.60–0.66) or pulling it from
  farther (x 0.78–0.82), its base driven 10 cm towards the table so both are within
  reach. Effect: ``final_x``; ``object_x_start`` is a feature.

Every trial is a fresh scene with its own seed; what varies between trials is what varies
on a robot: where the robot sees the object (``sim.interactions.PERCEPTION_SD``), the
teleoperator's less exact hand, and for push–pull where the box starts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from learning.equivalence import Effect, Record
from learning.errors import InvalidParameter
from sim.bodies import BodySpec
from sim.interactions import interact

__all__ = ["EXPERIMENTS", "Experiment", "run", "TOY", "ORANGE_TOY", "PAPER"]

#: The toy: a blue 8 cm box of 200 g (the paper's "color: blue, shape: box" toy).
TOY = BodySpec("toy", (0.08, 0.08, 0.08), 0.2, "cube", 0.0, 0.0, 0.7, None,
               (0.1, 0.3, 0.9, 1.0))
ORANGE_TOY = BodySpec("orange-toy", (0.08, 0.08, 0.08), 0.2, "cube", 0.0, 0.0, 0.7, None,
                      (1.0, 0.55, 0.0, 1.0))
FEATURES = {"toy": {"shape": "box", "colour": "blue"},
            "orange-toy": {"shape": "box", "colour": "orange"}}
#: (actor name, embodiment, human).
RIGHT = ("pr2", "pr2-right-arm", False)
LEFT = ("pr2-left", "pr2-left-arm-no-gripper", False)
PERSON = ("human-teleop", "pr2-right-arm", True)
MARK_XY = (0.60, -0.05)

#: The paper's probabilities, by (actor, action, object).
PAPER = {
    "uncover": {("pr2", "move_aside", "toy"): 0.98, ("pr2-left", "poke", "toy"): 0.97,
                ("human-teleop", "side_push", "toy"): 0.94},
    "colours": {("pr2", "push", "toy"): 0.95, ("pr2", "push", "orange-toy"): 0.95},
    "push_pull": {("pr2", "pull", "toy"): 0.97, ("pr2", "push", "toy"): 0.89},
}


@dataclass(frozen=True)
class Experiment:
    name: str
    #: (actor, embodiment, human, action, body, trials)
    runs: tuple[tuple[str, str, bool, str, BodySpec, int], ...]
    effect: Effect
    trial: Callable[..., dict]


def _uncover(actor, embodiment, human, action, body, seed, rng):
    distance = 0.08 if action == "poke" else 0.12
    return interact(actor, embodiment, action, body, MARK_XY, mark=True, distance=distance,
                    seed=seed, human=human)


def _push_pull(actor, embodiment, human, action, body, seed, rng):
    x = rng.uniform(0.60, 0.66) if action == "push" else rng.uniform(0.78, 0.82)
    return interact(actor, embodiment, action, body, (float(x), -0.05), to_x=0.72,
                    base_x=0.10, seed=seed, human=human)


EXPERIMENTS = {
    "uncover": Experiment("uncover", (
        (*RIGHT, "move_aside", TOY, 15), (*LEFT, "poke", TOY, 15),
        (*PERSON, "side_push", TOY, 15)), Effect("mark_visible", equals=True), _uncover),
    "colours": Experiment("colours", (
        (*RIGHT, "push", TOY, 25), (*RIGHT, "push", ORANGE_TOY, 25)),
        Effect("mark_visible", equals=True), _uncover),
    "push_pull": Experiment("push_pull", (
        (*RIGHT, "push", TOY, 30), (*RIGHT, "pull", TOY, 30)),
        Effect("final_x", lower=0.70, upper=0.74), _push_pull),
}


def run(name: str, *, trials: int | None = None, seed: int = 0,
        progress: Callable[[int, int], None] | None = None) -> list[Record]:
    """The experiment's interaction records (``trials`` per run instead of the paper's)."""
    if name not in EXPERIMENTS:
        raise InvalidParameter(f"unknown experiment {name!r}; one of "
                               f"{', '.join(EXPERIMENTS)}", field="experiment")
    experiment = EXPERIMENTS[name]
    rng = np.random.default_rng(seed)
    plan = [(run_, k) for run_ in experiment.runs for k in range(trials or run_[5])]
    records = []
    for i, ((actor, embodiment, human, action, body, _), k) in enumerate(plan):
        result = experiment.trial(actor, embodiment, human, action, body,
                                  seed * 100_003 + i, rng)
        effects = {key: v for key, v in result.effects.items()
                   if key not in ("mark_pixels", "failure", "object_x_start")}
        effects["failed"] = result.failure is not None
        features = dict(FEATURES[body.name])
        if name == "push_pull":
            features["object_x_start"] = result.effects["object_x_start"]
        records.append(Record(actor, action, body.name, features, effects, embodiment))
        if progress is not None:
            progress(i + 1, len(plan))
    return records
