"""The ``sim-scene`` executor: experiments on the simulated PR2 in one persistent scene,
each preceded by the set-up plan its preconditions need.

The ``sim`` executor builds a fresh two-object scene per experiment, so an experiment's
preconditions always hold. Here every object of the environment stands on one table for
the whole run and what an experiment did stays done (a stacked tool stays stacked). Before
each experiment the scene is observed; if the tool or the affected object is under
something, holds something or stands on something, :func:`planner.setup.setup_plan`
plans the moves that free them (unstack, take out, put down on a free spot of the table),
the PR2 performs them, and only then the experiment. The set-up plan and how each move
went are stored with the experiment's outcome (``effects["setup"]``). This module joins
the planner and the simulator, which know nothing of each other.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from learning.executors import MAX_POSE_NOISE, Execution, NotInScene
from learning.errors import InvalidParameter
from planner.setup import setup_plan

__all__ = ["SceneExecutor"]


@dataclass
class SceneExecutor:
    bodies: Mapping[Any, Any]          # object key -> sim.bodies.BodySpec
    noise: float = 0.0
    seed: int = 0
    snapshots: bool = True
    #: Past successful placements by (surface, shape): where a place puts the object down.
    placements: Mapping[tuple[str, str], Any] = field(default_factory=dict)
    name: str = "sim-scene"
    count: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        from sim.tabletop import Tabletop   # the simulator is loaded only where it runs

        if not (isinstance(self.noise, (int, float)) and 0 <= self.noise <= MAX_POSE_NOISE):
            raise InvalidParameter(f"pose noise must be in [0, {MAX_POSE_NOISE}] m, "
                                   f"not {self.noise!r}", field="noise")
        self.names = {key: spec.name for key, spec in self.bodies.items()}
        self.table = Tabletop(list(self.bodies.values()), with_tray=False,
                              reachable=list(self.names.values()), seed=self.seed,
                              noise=self.noise, snapshots=self.snapshots,
                              placements=self.placements)

    def close(self) -> None:
        self.table.close()

    def execute(self, affordance: str, tool: Any, affected: Any = None) -> Execution:
        for key in (tool, affected):
            if key is not None and key not in self.bodies:
                raise NotInScene(f"object {key!r} is not in the simulated scene", field="executor")
        self.count += 1
        tool_name = self.names[tool]
        affected_name = self.names.get(affected) if affected is not None else None
        observed = self.table.observe()
        plan = setup_plan(self.names.values(), observed["stacked"], observed["inside"],
                          tool_name, affected_name)
        moves = []
        for step in plan.steps:
            if step.action != "put-down":
                continue   # each pick-up / unstack / take-out ends in a put-down: one move
            moved = self.table.put_down(step.item)
            moves.append({"object": step.item, "success": moved.success,
                          "failure": moved.failure})
        if affordance == "place":
            spot = self.table.free_spot(tool_name)
            outcome = self.table.perform("place", tool_name, table_xy=spot) if spot else None
        else:
            outcome = self.table.perform(affordance, tool_name, affected_name)
        if outcome is None:
            # Not attempted (no free spot on the table): evidence about no model.
            return Execution(False, {"executor": self.name, "reason": "no free spot",
                                     "failure": "not_attempted", "setup": plan.as_dict()})
        effects = {**outcome.effects, "executor": self.name,
                   "setup": {**plan.as_dict(), "moves": moves}}
        pictures = {k: v for k, v in (("before", outcome.before_png),
                                      ("after", outcome.after_png)) if v is not None}
        return Execution(outcome.success, effects, pictures)
