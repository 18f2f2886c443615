"""The example planner client and the "can it carry?" script, run as processes against a
real server process, so that they never rot."""

from __future__ import annotations

import os
import subprocess
import sys

import httpx2 as httpx
import pytest

from app.config import PROJECT_ROOT
from tests.app.servers import akg, headers_for, servers

pytestmark = [pytest.mark.process, pytest.mark.xdist_group("example-clients")]


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('clients') / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=1) as [served]:
        assert httpx.post(f"{served}/hypotheses/generate", headers=headers_for(served),
                          json={}, timeout=120).status_code == 200
        yield served


def _example(base: str, name: str, *args: str, key: str | None = None):
    env = {**os.environ, "AKG_URL": base}
    env.pop("AKG_API_KEY", None)
    if key:
        env["AKG_API_KEY"] = key
    return subprocess.run([sys.executable, str(PROJECT_ROOT / "examples" / name), *args],
                          capture_output=True, text=True, timeout=900, cwd=PROJECT_ROOT,
                          env=env)


def test_can_it_carry_answers_for_a_new_object_with_its_reason(base):
    listed = _example(base, "can_it_carry.py", "--list")
    assert listed.returncode == 0, listed.stderr
    assert "weight" in listed.stdout and "light" in listed.stdout
    light = _example(base, "can_it_carry.py", "--name", "Tin can", "size=small",
                     "weight=light", "shape=cylinder")
    assert light.returncode == 0, light.stderr
    first = light.stdout.splitlines()[0]
    assert first.startswith("Can the robot carry Tin can? ") and "certainty" in first
    assert "weight=light" in light.stdout and "why: " in light.stdout
    heavy = _example(base, "can_it_carry.py", "--name", "Anvil", "size=large", "weight=heavy")
    assert heavy.returncode == 0 and "Anvil? no" in heavy.stdout, heavy.stdout
    # A value the schema does not have: the service's problem, naming the field.
    wrong = _example(base, "can_it_carry.py", "weight=feathery")
    assert wrong.returncode == 1 and "error 422" in wrong.stderr, wrong.stderr
    assert _example(base, "can_it_carry.py", "weightlight").returncode == 2
    # Measured instead of described: size, height and weight are derived by the service
    # (8 cm across: the gripper closes on it, medium), and the answer reasons with them;
    # calling a 2.4 kg object light is refused with the rule
    measured = _example(base, "can_it_carry.py", "--name", "Kettlebell", "--dimensions",
                        "0.08", "0.08", "0.1", "--mass", "2.4", "shape=cylinder")
    asked, why = measured.stdout.split("why: ")
    assert measured.returncode == 0 and "weight=" not in asked and "size=" not in asked
    assert "size=medium" in why, measured.stdout
    said = _example(base, "can_it_carry.py", "--dimensions", "0.08", "0.08", "0.1",
                    "--mass", "2.4", "weight=light")
    assert said.returncode == 1 and "1.8 kg" in said.stderr \
        and "(objects.0.properties.weight)" in said.stderr, said.stderr


def test_the_planner_client_plans_writes_the_pddl_and_executes(base, tmp_path):
    refused = _example(base, "planner_client.py", "--environment", "breakfast", "--execute",
                       key="akg_not-a-key")
    assert refused.returncode == 1 and "error 401" in refused.stderr, refused.stderr
    admin = headers_for(base)["Authorization"].removeprefix("Bearer ")
    # One free slot keeps the execution to a manoeuvre or two (the whole tray is
    # tests/app/test_plan_execution.py's and the demo's).
    done = _example(base, "planner_client.py", "--environment", "breakfast", "--trust", "0.5",
                    "--slots", "1", "--out", str(tmp_path), "--execute", key=admin)
    lines = done.stdout.splitlines()
    assert lines[0].startswith("plan ") and ": solved in " in lines[0], done.stdout + done.stderr
    assert (tmp_path / f"plan-{lines[0].split()[1].rstrip(':')}-domain.pddl").read_text() \
        .lstrip().startswith("(define")
    assert any(line.startswith("execution ") for line in lines), done.stdout + done.stderr
    plan_id = int(lines[0].split()[1].rstrip(":"))
    state = httpx.get(f"{base}/plans/{plan_id}", headers=headers_for(base)).json()
    assert state["execution_status"] in ("done", "failed")
    assert len(state["slots"]) == 1 and state["trace"]["steps"]
    assert done.returncode == (0 if state["execution_status"] == "done" else 1)
