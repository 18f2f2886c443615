"""The tiers keep their promises (tests/README.md): a test runs on PostgreSQL only when it is
marked ``dialect``, and a test that builds a simulator scene or starts akg's code in a
subprocess without its marker fails, saying which marker it needs."""

from __future__ import annotations

import subprocess
import sys

import pytest

from app.config import PROJECT_ROOT
from tests.conftest import backends_of


def _backends(request) -> list[str]:
    """The databases this test is parametrised over (what conftest's generator gives it)."""
    return [param.id for param in backends_of(request.node)]


def test_a_test_with_a_database_runs_on_sqlite_alone(engine, request):
    assert _backends(request) == ["sqlite"]
    assert engine.dialect.name == "sqlite" and request.node.callspec.id == "sqlite"


@pytest.mark.dialect
def test_a_dialect_test_runs_on_both_backends(engine, request):
    assert _backends(request) == ["sqlite", "postgresql"]
    assert engine.dialect.name == request.node.callspec.id
    postgres = request.node.callspec.id == "postgresql"
    assert (request.node.get_closest_marker("postgres") is not None) == postgres


@pytest.mark.dialect("postgresql")
def test_a_test_may_name_the_one_backend_it_needs(engine, request):
    assert _backends(request) == ["postgresql"]
    assert engine.dialect.name == "postgresql"


@pytest.mark.learned
def test_a_learned_test_starts_from_toy_learned(engine, client, request):
    assert _backends(request) == ["sqlite-learned"]
    runs = client.get("/runs").json()["items"]
    assert [(r["environment"], r["status"]) for r in runs] == [("toy", "done")]


def test_a_simulator_scene_needs_the_sim_marker():
    from sim.scene import Scene

    with pytest.raises(AssertionError, match="not marked 'sim'"):
        Scene()


@pytest.mark.sim
def test_with_the_marker_the_scene_is_built():
    from sim.scene import Scene

    with Scene() as scene:
        assert scene.robot is not None


@pytest.mark.parametrize("argv", [
    ["akg", "--help"],
    [sys.executable, "-c", "print(1)"],
    [sys.executable, "-m", "app.cli", "--help"],
    [sys.executable, str(PROJECT_ROOT / "bench" / "planner.py"), "--help"],
])
def test_akgs_code_in_a_subprocess_needs_the_process_marker(argv):
    with pytest.raises(AssertionError, match="not marked 'process'"):
        subprocess.run(argv, capture_output=True, check=False)


def test_a_planners_own_driver_is_part_of_the_planner():
    # what unified-planning's pyperplan engine starts (planner/engines.py)
    run = subprocess.run([sys.executable, "-m", "pyperplan", "--help"], capture_output=True,
                         text=True, check=False, timeout=60)
    assert run.returncode == 0 and "usage" in run.stdout.lower()
