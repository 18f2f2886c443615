"""The ``sim`` experiment executor: each experiment is a real intervention on the
simulated PR2 whose outcome nobody wrote down in advance.

Objects are given as body specs (built from their stored values and attributes by
:func:`sim.bodies.spec_of`) under whatever keys the caller uses for objects (ids). Each
experiment runs on a fresh scene seeded by ``seed`` and the experiment's number, so a run
is reproducible; ``noise`` perturbs the objects' start poses (metres).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from learning.errors import InvalidParameter
from learning.executors import MAX_POSE_NOISE, Execution, NotInScene
from sim.bodies import BodySpec
from sim.primitives import attempt

__all__ = ["SimExecutor", "MAX_POSE_NOISE"]



@dataclass
class SimExecutor:
    bodies: Mapping[Any, BodySpec]
    noise: float = 0.0
    seed: int = 0
    snapshots: bool = True
    name: str = "sim"
    count: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.noise, (int, float)) and 0 <= self.noise <= MAX_POSE_NOISE):
            raise InvalidParameter(f"pose noise must be in [0, {MAX_POSE_NOISE}] m, "
                                   f"not {self.noise!r}", field="noise")

    def execute(self, affordance: str, tool: Any, affected: Any = None) -> Execution:
        for key in (tool, affected):
            if key is not None and key not in self.bodies:
                raise NotInScene(f"object {key!r} is not in the simulated scene",
                                         field="executor")
        self.count += 1
        result = attempt(affordance, self.bodies[tool],
                         self.bodies[affected] if affected is not None else None,
                         seed=self.seed * 100_003 + self.count, noise=self.noise,
                         snapshots=self.snapshots)
        effects = {"executor": "sim", "reason": result.reason,
                   "wall_seconds": round(result.wall_seconds, 3),
                   "sim_seconds": round(result.sim_seconds, 3), **result.effects}
        pictures = {k: v for k, v in (("before", result.before_png), ("after", result.after_png))
                    if v is not None}
        return Execution(result.success, effects, pictures)
