"""The benchmarks (never run as tests for their figures) answer ``--help`` without
measuring anything, and each one's ``--quick`` run works end to end (a smoke run of every
section: its figures are not checked, only that it ends well and prints them)."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from app.config import PROJECT_ROOT

pytestmark = pytest.mark.process

#: Every bench (``bench/_*.py`` are their shared helpers, not benches).
BENCHES = sorted(path.name for path in (PROJECT_ROOT / "bench").glob("*.py")
                 if not path.name.startswith("_"))

#: The variables by which a pytest-xdist worker picks a PostgreSQL database of its own
#: (``tests/backends.py``): a bench, a process of its own, uses the server's database.
_WORKER_VARIABLES = ("PYTEST_XDIST_WORKER", "PYTEST_XDIST_TESTRUNUID")


def _bench(name: str, *args: str, timeout: float) -> tuple[subprocess.CompletedProcess, float]:
    start = time.monotonic()
    env = {k: v for k, v in os.environ.items() if k not in _WORKER_VARIABLES}
    result = subprocess.run([sys.executable, str(PROJECT_ROOT / "bench" / name), *args],
                            capture_output=True, text=True, timeout=timeout, check=False,
                            cwd=PROJECT_ROOT, env=env)
    return result, time.monotonic() - start


@pytest.mark.parametrize("name", BENCHES)
def test_help_exits_at_once(name):
    result, _ = _bench(name, "--help", timeout=60)
    assert result.returncode == 0, result.stderr
    # The usage and nothing else: no figure was printed.
    assert result.stdout.startswith("usage:") and "--quick" in result.stdout
    assert not any(figure in result.stdout for figure in ("Single-role pools", "[sqlite]",
                                                          "experiments  wall median"))


def test_learning_core_quick_runs():
    result, _ = _bench("learning_core.py", "--quick", timeout=120)
    assert result.returncode == 0, result.stderr
    for heading in ("Single-role pools", "Two-role pools", "ideal stack pair"):
        assert heading in result.stdout


#: (bench, extra arguments, a line its quick run prints, marks); learning_core.py above.
#: Quick wall times on a shared 2-core machine in the comments: ``slow`` past about 30 s.
QUICK_RUNS = [
    pytest.param("cypher.py", (), "process hop", marks=pytest.mark.slow,
                 id="cypher"),  # 52 s
    pytest.param("demonstrations.py", (), "soft pool", id="demonstrations"),  # 1 s
    pytest.param("equivalence.py", (), "== push_pull:", marks=pytest.mark.sim,
                 id="equivalence"),  # 15 s
    pytest.param("event_streams.py", (), "p99 / no streams", id="event_streams"),  # 15 s
    pytest.param("evaluate.py", ("--out", "{tmp}/report"), "expressibility ceiling:",
                 marks=[pytest.mark.sim, pytest.mark.slow], id="evaluate"),  # 40 s
    pytest.param("floods.py", (), "spoofed X-Forwarded-For", marks=pytest.mark.slow,
                 id="floods"),  # 25 s
    pytest.param("grasp_density.py", (), "Carry success over", marks=pytest.mark.sim,
                 id="grasp_density"),  # 12 s
    pytest.param("ideal_objects.py", ("--transfer", "2"), "rooms at 95 % of the balanced",
                 marks=pytest.mark.sim, id="ideal_objects"),  # 20 s
    pytest.param("place_density.py", (), "scene kept:", marks=pytest.mark.sim,
                 id="place_density"),  # 4 s
    pytest.param("placement.py", (), "Evaluation on 1 layouts",
                 marks=[pytest.mark.sim, pytest.mark.slow], id="placement"),  # 45 s
    pytest.param("planner.py", (), "pyperplan / FD", id="planner"),  # 3 s
    pytest.param("predictions.py", (), "outcomes meanwhile",
                 marks=[pytest.mark.postgres, pytest.mark.slow], id="predictions"),  # 40 s
    pytest.param("service.py", (), "POST /predictions, 100 objects",
                 marks=[pytest.mark.postgres, pytest.mark.slow], id="service"),  # 50 s
    pytest.param("sqlite_writers.py", (), "503 after the busy timeout", marks=pytest.mark.slow,
                 id="sqlite_writers"),  # 20 s
    pytest.param("sim.py", (), "toy learning run, sim executor: done", marks=pytest.mark.sim,
                 id="sim"),  # 27 s
]


def test_every_bench_has_a_quick_run_test():
    assert sorted([p.values[0] for p in QUICK_RUNS] + ["learning_core.py"]) == BENCHES


@pytest.mark.parametrize(("name", "args", "heading"), QUICK_RUNS)
def test_quick_runs(name, args, heading, tmp_path):
    result, _ = _bench(name, "--quick", *(a.format(tmp=tmp_path) for a in args),
                       timeout=280)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
    assert heading in result.stdout, result.stdout
