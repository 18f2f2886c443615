"""The tray task end to end: which objects, how many slots, the plan, and each step with
the prediction it relies on."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from planner.domain import Built, build
from planner.engines import DEFAULT_ENGINE, Solution, check, pddl_texts, solve, serialised
from planner.slots import slot_centres
from planner.task import LeftOut, Prediction, TrayTask, select

__all__ = ["Step", "TrayPlan", "plan_tray", "steps_of", "far_first"]


@dataclass(frozen=True)
class Step:
    index: int
    action: str                     # pick | carry | place | stack | insert
    tool: str
    affected: str | None = None     # stack / insert: what it goes onto or into
    slot: int | None = None         # place: the slot's number (0-based)
    slot_xy: tuple[float, float] | None = None   # place: centre in the tray frame (m)
    relies_on: tuple[Prediction, ...] = ()

    def as_dict(self) -> dict:
        return {"index": self.index, "action": self.action, "tool": self.tool,
                "affected": self.affected, "slot": self.slot,
                "slot_xy": list(self.slot_xy) if self.slot_xy else None,
                "relies_on": [p.as_dict() for p in self.relies_on]}


@dataclass
class TrayPlan:
    status: str                     # solved | unsolvable | timeout
    engine: str
    seconds: float
    steps: list[Step]
    handled: tuple[str, ...]
    already: tuple[str, ...]
    left_out: tuple[LeftOut, ...]
    slots: list[tuple[float, float]]
    reasons: list[str] = field(default_factory=list)
    domain_pddl: str = ""
    problem_pddl: str = ""
    validated: bool = False


def steps_of(task: TrayTask, built: Built, solution: Solution) -> list[Step]:
    """The solution's actions as steps over the task's object names."""
    names = built.names
    steps = []
    for index, (action, args) in enumerate(solution.actions):
        tool = names[args[0]]
        if action in ("pick", "carry"):
            p = task.prediction("carry", tool)
            steps.append(Step(index, action, tool, relies_on=(p,) if p else ()))
        elif action == "place":
            slot = built.slot_names.index(args[1])
            p = task.prediction("place", tool)
            steps.append(Step(index, action, tool, slot=slot, slot_xy=built.slots[slot],
                              relies_on=(p,) if p else ()))
        else:
            affected = names[args[1]]
            p = task.prediction(action, tool, affected)
            steps.append(Step(index, action, tool, affected, relies_on=(p,) if p else ()))
    return steps


def far_first(task: TrayTask, built: Built, solution: Solution) -> Solution:
    """The solution with its towers built one after the other, the farthest from the robot
    first (the tray frame's y grows away from it), each from its base up, when that order
    is valid (checked by the validator); else the solution as it was.

    The arm reaches a slot from the robot's side: coming down behind a tall tower, its
    forearm sweeps the tower over (measured: the simulated PR2 placing the butter behind
    the 30 cm cereal box with the banana on it threw both off the table)."""
    names = built.names
    towers = built.selection.towers
    where: dict[str, tuple[float, int]] = {}
    for tower in towers.values():
        for level, member in enumerate(tower.members):
            where[member] = (-tower.centre[1], level)
    for name, (x, y) in task.layout.positions.items():   # onto what stands there already
        where.setdefault(name, (-y, 0))
    below = {**task.layout.stacked, **task.layout.inside}
    blocks: list[tuple[tuple[float, int, int], list]] = []
    current: list = []
    for action in solution.actions:
        current.append(action)
        if action[0] in ("place", "stack", "insert"):
            base = names[action[1][0]]
            if base not in where and action[0] != "place":
                base = names[action[1][1]]     # onto something already on the tray
            while base not in where and base in below:
                base = below[base]
            key = where.get(base, (0.0, 0))
            blocks.append(((key[0], key[1], len(blocks)), current))
            current = []
    if current:
        blocks.append(((float("inf"), 0, len(blocks)), current))
    ordered = [a for _, block in sorted(blocks, key=lambda b: b[0]) for a in block]
    if ordered == solution.actions or not check(built.problem, ordered)[0]:
        return solution
    return replace(solution, actions=ordered)


def _unsolvable_reasons(task: TrayTask, built: Built) -> list[str]:
    selection = built.selection
    free = max(0, len(built.slots) - len(task.layout.on_tray))
    bases = set(selection.handled) | set(selection.already)
    alone = [n for n in selection.handled
             if not any(task.holds(a, n, b) for a in ("stack", "insert") for b in bases - {n})]
    unplaceable_bases = [n for n in selection.handled if not task.holds("place", n)]
    reasons = []
    if len(alone) > free:
        reasons.append(f"{len(alone)} objects can rest only directly on the tray "
                       f"({', '.join(alone)}), and it has {free} free slot"
                       f"{'s' if free != 1 else ''}")
    if not free and not selection.already:
        reasons.append("the tray has no free slot and nothing on it to stack onto")
    if not reasons:
        reasons.append(f"no order of place, stack and insert puts all {len(selection.handled)} "
                       f"objects on the tray with {free} free slot{'s' if free != 1 else ''}"
                       + (f" ({len(unplaceable_bases)} of them cannot be placed directly)"
                          if unplaceable_bases else ""))
    return reasons


@serialised
def plan_tray(task: TrayTask, *, engine: str = DEFAULT_ENGINE, timeout: float = 30.0) -> TrayPlan:
    """Plan the tray task; the answer always carries the PDDL and the objects left out."""
    if task.slots is None and task.room == "packed":
        # The tray's room: the towers packed beside what already stands on it.
        selection = select(task, packed=True)
        slots = [tuple(task.layout.positions.get(n, (0.0, 0.0))) for n in task.layout.on_tray]
        slots += [tower.centre for tower in selection.towers.values()]
    else:
        # Equal cells: the given number, or as large as the largest footprint to place.
        first = select(task)
        placeable = [i for i in task.items
                     if i.name in first.handled and task.holds("place", i.name)]
        slots = slot_centres(task.tray, placeable, task.slots)
        free = max(0, len(slots) - len(task.layout.on_tray))
        selection = select(task, free) if task.partial else first
    built = build(task, slots, selection)
    domain, problem = pddl_texts(built.problem)
    plan = TrayPlan("solved", engine, 0.0, [], selection.handled, selection.already,
                    selection.left_out, slots, domain_pddl=domain, problem_pddl=problem)
    if not selection.handled:
        plan.reasons = ["nothing to do: every object is on the tray or left out"]
        plan.validated = True
        return plan
    solution = solve(built.problem, engine=engine, timeout=timeout)
    plan.status, plan.seconds, plan.validated = solution.status, solution.seconds, \
        solution.validated
    if solution.status == "solved":
        if selection.towers:
            solution = far_first(task, built, solution)
        plan.steps = steps_of(task, built, solution)
    elif solution.status == "unsolvable":
        plan.reasons = [*_unsolvable_reasons(task, built), solution.detail]
    else:
        plan.reasons = [solution.detail]
    return plan
