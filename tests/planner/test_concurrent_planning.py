"""Plans made at once in one process (as a server's threads make them) each solve their
own problem: Fast Downward's translator output no longer goes to a shared working
directory, where one run read another's task ("The name pick does not correspond to any
item", seen when two test runs planned at once)."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

from planner.setup import setup_plan


def _moves(plan):
    return [(s.action, s.item, s.support) for s in plan.steps]


def test_plans_made_at_once_in_one_folder_each_solve_their_own_problem(tmp_path):
    # towers of different heights: each answer says which problem it solved
    cases = []
    for height in range(1, 7):
        names = [f"b{k}" for k in range(height)] + ["tool"]
        on = {names[k]: names[k + 1] for k in range(height)}
        cases.append((names, on))
    before = os.getcwd()
    os.chdir(tmp_path)   # one working directory for every run, as a server has
    try:
        with ThreadPoolExecutor(max_workers=6) as pool:
            plans = list(pool.map(lambda c: setup_plan(c[0], c[1], {}, "tool"),
                                  cases * 3))
    finally:
        os.chdir(before)
    for (names, on), plan in zip(cases * 3, plans):
        assert plan.status == "solved", plan
        unstacked = [m[1] for m in _moves(plan) if m[0] == "unstack"]
        assert unstacked == [n for n in names[:-1]], (on, _moves(plan))
    assert not list(tmp_path.iterdir())   # nothing left in the working directory
