"""Solving a problem: Fast Downward (``up-fast-downward``, the default) or pyperplan, and
every plan checked by unified-planning's sequential plan validator before it is returned.

pyperplan is pure Python and cannot be interrupted in-process (``up-pyperplan`` warns
"Pyperplan does not support timeout"), so akg runs it as its own process on the exported
PDDL and kills it at the time limit; its plan is read back with unified-planning's PDDL
reader and validated like any other. A planner that answers nothing in time gives
``timeout``; a goal no plan reaches gives ``unsolvable`` — neither is an error.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.engines import ValidationResultStatus
from unified_planning.io import PDDLReader, PDDLWriter
from unified_planning.model import Problem
from unified_planning.plans import SequentialPlan
from unified_planning.shortcuts import PlanValidator, get_environment
from up_fast_downward import FastDownwardPDDLPlanner

from learning.errors import InvalidParameter
from planner.options import DEFAULT_ENGINE, ENGINES, MAX_TIMEOUT

__all__ = ["ENGINES", "DEFAULT_ENGINE", "Solution", "solve", "pddl_texts", "parse_pddl",
           "MAX_TIMEOUT", "PLANNING_LOCK", "serialised"]

get_environment().credits_stream = None   # no banner on stdout for every planner call

#: unified-planning's global environment is not thread-safe: its walkers memoise in shared
#: dictionaries, so two threads building or solving problems at once can read each
#: other's entries (``KeyError: true`` in the substituter, seen with six threads). Every
#: entry point that touches it holds this lock, so a server's threads plan one at a time.
PLANNING_LOCK = threading.RLock()

_T = TypeVar("_T", bound=Callable[..., Any])


def serialised(function: _T) -> _T:
    """Run ``function`` holding :data:`PLANNING_LOCK`."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with PLANNING_LOCK:
            return function(*args, **kwargs)
    return wrapper  # type: ignore[return-value]

_SOLVED = {Status.SOLVED_SATISFICING, Status.SOLVED_OPTIMALLY}
_UNSOLVABLE = {Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY}


@dataclass
class Solution:
    status: str                          # solved | unsolvable | timeout
    engine: str
    seconds: float
    actions: list[tuple[str, tuple[str, ...]]] = field(default_factory=list)
    validated: bool = False
    detail: str = ""


@serialised
def pddl_texts(problem: Problem) -> tuple[str, str]:
    """(domain, problem) PDDL text an outside planner accepts."""
    writer = PDDLWriter(problem)
    return writer.get_domain(), writer.get_problem()


@serialised
def parse_pddl(domain: str, problem: str) -> Problem:
    """A problem read back from PDDL text with unified-planning's reader."""
    return PDDLReader().parse_problem_string(domain, problem)


def _check(engine: str, timeout: float) -> None:
    if engine not in ENGINES:
        raise InvalidParameter(f"planner must be one of {', '.join(ENGINES)}, not {engine!r}",
                               field="planner")
    if not (0 < timeout <= MAX_TIMEOUT):
        raise InvalidParameter(f"timeout must be in (0, {MAX_TIMEOUT:g}] s", field="timeout")


def _validate(problem: Problem, plan: SequentialPlan) -> tuple[bool, str]:
    with PlanValidator(name="sequential_plan_validator") as validator:
        result = validator.validate(problem, plan)
    ok = result.status == ValidationResultStatus.VALID
    return ok, "" if ok else f"the plan validator refused the plan: {result.reason}"


def _actions(plan: SequentialPlan) -> list[tuple[str, tuple[str, ...]]]:
    return [(a.action.name, tuple(str(p) for p in a.actual_parameters)) for a in plan.actions]


class _FastDownward(FastDownwardPDDLPlanner):
    """Fast Downward with its translator output in the call's own temporary folder (where
    unified-planning writes the domain, problem and plan): the driver's default is
    ``output.sas`` in the working directory, so two plans made at once there (two requests
    to one server, two servers in one folder) read each other's task."""

    def _base_cmd(self, plan_filename: str) -> list[str]:
        sas = os.path.join(os.path.dirname(plan_filename), "output.sas")
        return [*super()._base_cmd(plan_filename), "--sas-file", sas]


def _fast_downward(problem: Problem, timeout: float) -> tuple[str, SequentialPlan | None, str]:
    with _FastDownward() as planner:
        result = planner.solve(problem, timeout=timeout)
    if result.status in _SOLVED:
        return "solved", result.plan, ""
    if result.status in _UNSOLVABLE:
        return "unsolvable", None, "Fast Downward proved that no plan reaches the goal"
    if result.status == Status.TIMEOUT:
        return "timeout", None, f"Fast Downward found no plan within {timeout:g} s"
    return "unsolvable", None, f"Fast Downward ended with {result.status.name}"


def _pyperplan(problem: Problem, timeout: float) -> tuple[str, SequentialPlan | None, str]:
    writer = PDDLWriter(problem)
    with tempfile.TemporaryDirectory(prefix="akg-pyperplan-") as tmp:
        domain, task = Path(tmp, "domain.pddl"), Path(tmp, "problem.pddl")
        domain.write_text(writer.get_domain())
        task.write_text(writer.get_problem())
        command = [sys.executable, "-m", "pyperplan", "-l", "warning", "-s", "gbf", "-H", "hff",
                   str(domain), str(task)]
        try:
            run = subprocess.run(command, capture_output=True, text=True, timeout=timeout,
                                 env={**os.environ, "PYTHONHASHSEED": "0"})
        except subprocess.TimeoutExpired:
            return "timeout", None, f"pyperplan found no plan within {timeout:g} s"
        solution = Path(f"{task}.soln")
        if not solution.exists():
            if run.returncode != 0:
                return "unsolvable", None, f"pyperplan failed: {run.stderr.strip()[-300:]}"
            return "unsolvable", None, "pyperplan's complete search found no plan"
        text = solution.read_text()
    plan = PDDLReader().parse_plan_string(problem, text, writer.get_item_named)
    return "solved", plan, ""


@serialised
def check(problem: Problem, actions: list[tuple[str, tuple[str, ...]]]) -> tuple[bool, str]:
    """Whether ``actions`` (name, parameter names) is a valid plan of ``problem`` (the same
    validator as :func:`solve`'s)."""
    from unified_planning.plans import ActionInstance

    plan = SequentialPlan([ActionInstance(problem.action(name),
                                          tuple(problem.object(p) for p in params))
                           for name, params in actions])
    return _validate(problem, plan)


@serialised
def solve(problem: Problem, *, engine: str = DEFAULT_ENGINE, timeout: float = 30.0) -> Solution:
    """Solve ``problem`` with ``engine`` within ``timeout`` seconds; a plan is returned only
    if the validator accepts it."""
    _check(engine, timeout)
    started = time.perf_counter()
    status, plan, detail = (_fast_downward if engine == "fast-downward" else _pyperplan)(
        problem, timeout)
    solution = Solution(status, engine, 0.0, detail=detail)
    if plan is not None:
        ok, why = _validate(problem, plan)
        if not ok:   # never hand out a plan the validator refuses
            solution.status, solution.detail = "unsolvable", why
        else:
            solution.actions, solution.validated = _actions(plan), True
    solution.seconds = time.perf_counter() - started
    return solution
