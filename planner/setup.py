"""Set-up plans: what the robot does before an experiment so that its preconditions hold.

An experiment tries an affordance with a tool (and an affected object) as the calibration
measured it: the tool standing free on the table, the affected object standing free on
the table with nothing on or in it. In a scene that earlier experiments changed, that may
not hold (the tool is under something, the target holds something). The set-up domain is
the blocks world of the scene — ``pick-up`` from the table, ``unstack`` from an object,
``take-out`` of a container, ``put-down`` on a free spot of the table — and the goal is the
experiment's precondition. No learned predicate is needed: these are the moves the robot
makes to clear things, and the simulator judges each one.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Object, Problem, UserType

from planner.domain import pddl_name
from planner.engines import DEFAULT_ENGINE, pddl_texts, solve, serialised

__all__ = ["SetupStep", "SetupPlan", "setup_plan", "preconditions_hold"]

_ITEM = UserType("item")


@dataclass(frozen=True)
class SetupStep:
    action: str                 # pick-up | unstack | take-out | put-down
    item: str
    support: str | None = None  # what it was on or in

    def as_dict(self) -> dict:
        return {"action": self.action, "object": self.item, "from": self.support}


@dataclass
class SetupPlan:
    status: str                 # solved | unsolvable | timeout (solved with no steps: holds)
    steps: list[SetupStep] = field(default_factory=list)
    domain_pddl: str = ""
    problem_pddl: str = ""
    reasons: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"status": self.status, "steps": [s.as_dict() for s in self.steps],
                "reasons": self.reasons}


def _needed(tool: str, affected: str | None) -> tuple[str, ...]:
    return (tool,) if affected is None else (tool, affected)


def preconditions_hold(names, stacked: Mapping[str, str], inside: Mapping[str, str],
                       tool: str, affected: str | None = None) -> bool:
    """The tool (and affected object) stand on the table with nothing on or in them."""
    covered = set(stacked.values()) | set(inside.values())
    raised = set(stacked) | set(inside)
    return all(n not in covered and n not in raised for n in _needed(tool, affected))


@serialised
def setup_plan(names, stacked: Mapping[str, str], inside: Mapping[str, str], tool: str,
               affected: str | None = None, *, engine: str = DEFAULT_ENGINE,
               timeout: float = 30.0) -> SetupPlan:
    """The moves that free ``tool`` (and ``affected``): ``stacked`` and ``inside`` say what
    rests on or in what (everything else stands on the table)."""
    names = list(names)
    if preconditions_hold(names, stacked, inside, tool, affected):
        return SetupPlan("solved")
    f = {n: Fluent(n, BoolType(), **p) for n, p in {
        "on-table": {"o": _ITEM}, "on": {"o": _ITEM, "b": _ITEM},
        "in": {"o": _ITEM, "b": _ITEM}, "clear": {"o": _ITEM}, "holding": {"o": _ITEM},
        "hand-empty": {}}.items()}
    problem = Problem("setup")
    for fluent in f.values():
        problem.add_fluent(fluent, default_initial_value=False)

    def action(name, **params):
        a = InstantaneousAction(name, **{k: _ITEM for k in params})
        return a, [a.parameter(k) for k in params]

    pick, (o,) = action("pick-up", o=None)
    for pre in (f["on-table"](o), f["clear"](o), f["hand-empty"]()):
        pick.add_precondition(pre)
    pick.add_effect(f["holding"](o), True)
    pick.add_effect(f["on-table"](o), False)
    pick.add_effect(f["hand-empty"](), False)
    actions = [pick]
    for name, relation in (("unstack", "on"), ("take-out", "in")):
        a, (o, b) = action(name, o=None, b=None)
        for pre in (f[relation](o, b), f["clear"](o), f["hand-empty"]()):
            a.add_precondition(pre)
        a.add_effect(f["holding"](o), True)
        a.add_effect(f[relation](o, b), False)
        a.add_effect(f["clear"](b), True)
        a.add_effect(f["hand-empty"](), False)
        actions.append(a)
    put, (o,) = action("put-down", o=None)
    put.add_precondition(f["holding"](o))
    put.add_effect(f["on-table"](o), True)
    put.add_effect(f["holding"](o), False)
    put.add_effect(f["hand-empty"](), True)
    actions.append(put)
    problem.add_actions(actions)

    taken: set[str] = set()
    objects = {n: Object(pddl_name(n, taken), _ITEM) for n in names}
    problem.add_objects(list(objects.values()))
    covered = set(stacked.values()) | set(inside.values())
    problem.set_initial_value(f["hand-empty"](), True)
    for n, obj in objects.items():
        if n not in covered:
            problem.set_initial_value(f["clear"](obj), True)
        if n not in stacked and n not in inside:
            problem.set_initial_value(f["on-table"](obj), True)
    for upper, lower in stacked.items():
        problem.set_initial_value(f["on"](objects[upper], objects[lower]), True)
    for upper, lower in inside.items():
        problem.set_initial_value(f["in"](objects[upper], objects[lower]), True)
    for n in _needed(tool, affected):
        problem.add_goal(f["on-table"](objects[n]))
        problem.add_goal(f["clear"](objects[n]))
    problem.add_goal(f["hand-empty"]())
    domain, text = pddl_texts(problem)
    solution = solve(problem, engine=engine, timeout=timeout)
    plan = SetupPlan(solution.status, domain_pddl=domain, problem_pddl=text)
    if solution.status != "solved":
        plan.reasons = [solution.detail]
        return plan
    back = {obj.name: n for n, obj in objects.items()}
    for name, args in solution.actions:
        item = back[args[0]]
        support = back[args[1]] if len(args) > 1 else None
        plan.steps.append(SetupStep(name, item, support))
    return plan
