"""Set-up plans on small scenes whose answers are known by hand."""

from __future__ import annotations

from planner.engines import parse_pddl, solve
from planner.setup import preconditions_hold, setup_plan

NAMES = ["tool", "a", "b", "cup", "x"]


def moves(plan):
    return [(s.action, s.item, s.support) for s in plan.steps]


def test_nothing_to_do_when_the_preconditions_hold():
    plan = setup_plan(NAMES, {"a": "b"}, {}, "tool", "cup")
    assert plan.status == "solved" and plan.steps == []
    assert preconditions_hold(NAMES, {"a": "b"}, {}, "tool", "cup")


def test_a_tool_under_a_tower_is_cleared_top_down():
    plan = setup_plan(NAMES, {"a": "b", "b": "tool"}, {}, "tool")
    assert plan.status == "solved"
    assert moves(plan) == [("unstack", "a", "b"), ("put-down", "a", None),
                           ("unstack", "b", "tool"), ("put-down", "b", None)]


def test_the_target_is_emptied_and_the_tool_taken_down():
    plan = setup_plan(NAMES, {"tool": "a"}, {"x": "cup"}, "tool", "cup")
    assert plan.status == "solved"
    done = moves(plan)
    assert ("take-out", "x", "cup") in done and ("unstack", "tool", "a") in done
    assert done.count(("put-down", "x", None)) == 1 and ("put-down", "tool", None) in done
    assert not preconditions_hold(NAMES, {"tool": "a"}, {"x": "cup"}, "tool", "cup")


def test_the_setup_pddl_solves_outside_akg():
    plan = setup_plan(NAMES, {"a": "tool"}, {}, "tool", engine="pyperplan")
    assert plan.status == "solved" and moves(plan)[0] == ("unstack", "a", "tool")
    solution = solve(parse_pddl(plan.domain_pddl, plan.problem_pddl), engine="fast-downward")
    assert solution.status == "solved" and solution.validated
