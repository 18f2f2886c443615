"""``akg demo`` against a live server, through the public API only (issue 19, point 1):
from an empty (migrated) database to pools reduced, predictions, a validated plan; a
rerun changes nothing; interrupted while it follows a run, it resumes that run.

The table executor keeps these tests to seconds; the simulated PR2's demo is what the
README's tour shows (its output was captured from a real run)."""

from __future__ import annotations

import os
import signal
import subprocess
import time

import httpx2 as httpx
import pytest

from tests.app.servers import AKG, akg, headers_for, servers

pytestmark = pytest.mark.process


def _counts(base: str) -> dict[str, int]:
    out = {}
    for path in ("/actions", "/runs", "/plans", "/experiments", "/objects"):
        out[path] = httpx.get(f"{base}{path}", params={"limit": 1}).json()["total"]
    # Pool history (a regeneration adds a point), beliefs' versions, ground truth
    for pool in httpx.get(f"{base}/pools").json():
        history = httpx.get(f"{base}/pools/{pool['affordance']}/{pool['role']}/history")
        out[f"history {pool['affordance']}/{pool['role']}"] = len(history.json())
        out[f"evidence {pool['affordance']}/{pool['role']}"] = pool["evidence"]
    for env in ("toy", "breakfast", "bathroom", "chemistry"):
        out[f"labels {env}"] = len(httpx.get(f"{base}/ground-truth",
                                             params={"environment": env}).json())
    return out


def _row(out: str, *cells: str) -> bool:
    """A table row of ``out`` whose first cells are ``cells`` (whatever the widths)."""
    for line in out.splitlines():
        found = [c.strip() for c in line.strip().strip("│").split("│")]
        if found[:len(cells)] == list(cells):
            return True
    return False


def _demo(base: str, url: str, tmp_path, *args: str) -> subprocess.CompletedProcess[str]:
    key = headers_for(base)["Authorization"].removeprefix("Bearer ")
    return akg("demo", "--url", base, "--executor", "table", "--out", str(tmp_path / "out"),
               *args, url=url, key=key, timeout=300, env={"COLUMNS": "120"})


def test_the_demo_from_an_empty_database_then_again(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    with servers(url, count=1) as [base]:
        first = _demo(base, url, tmp_path)
        assert first.returncode == 0, first.stdout + first.stderr
        out = first.stdout
        assert _row(out, "objects", "53", "0") and _row(out, "property categories", "11", "0")
        # the 8 carry streams: perceived as the demonstrations they record, all recorded
        assert _row(out, "carry", "8", "1193", "8", "8", "0"), out
        assert "(a new run)" in out and "pools reduced  8 of 8: 44.0 ->" in out
        assert "13 objects of breakfast x 4 affordances predicted (accuracy carry 100%" in out
        assert "solved" in out and ", validated" in out and "skipped (table executor)" in out
        pddl = sorted(p.name for p in (tmp_path / "out").iterdir())
        assert pddl == ["plan-1-domain.pddl", "plan-1-problem.pddl"]
        assert "(define (domain" in (tmp_path / "out" / pddl[0]).read_text()
        before = _counts(base)
        assert before["/runs"] == 1 and before["/plans"] == 1 and before["/actions"] > 27

        again = _demo(base, url, tmp_path)
        assert again.returncode == 0, again.stdout + again.stderr
        assert _counts(base) == before                        # nothing made twice
        assert _row(again.stdout, "objects", "0", "53")
        assert _row(again.stdout, "carry", "8", "1193", "8", "0", "8")
        assert "done, with the same demonstrations: shown again" in again.stdout
        assert "made after the run, shown again" in again.stdout
        assert "hypotheses generated before; no new demonstration since" in again.stdout
        summary = out[out.index("Summary"):]
        assert again.stdout[again.stdout.index("Summary"):] == summary


def _wait_for(base: str, run_id: int, status: str, seconds: float = 60) -> dict:
    deadline = time.monotonic() + seconds
    while True:
        run = httpx.get(f"{base}/runs/{run_id}").json()
        if run["status"] == status:
            return run
        assert time.monotonic() < deadline, run
        time.sleep(0.3)


def test_an_interrupted_demo_follows_then_resumes_the_run(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=1) as [base]:
        headers = headers_for(base)
        assert httpx.post(f"{base}/hypotheses/generate", json={},
                          headers=headers).status_code == 200
        run = httpx.post(f"{base}/runs", headers=headers, json={
            "environment": "toy", "executor": "table", "max_experiments": 8,
            "pace_seconds": 0.3}).json()
        _wait_for(base, run["id"], "running")
        while httpx.get(f"{base}/runs/{run['id']}").json()["experiments_done"] < 1:
            time.sleep(0.1)
        # The worker frozen where it is: the run stays running while the demo follows it.
        pid = _worker_pid(url, run["id"])
        os.kill(pid, signal.SIGSTOP)
        key = headers["Authorization"].removeprefix("Bearer ")
        env = {**os.environ, "AKG_DATABASE_URL": url, "AKG_API_KEY": key,
               "AKG_LOCAL_KEY_FILE": os.devnull, "PYTHONUNBUFFERED": "1", "COLUMNS": "120"}
        # SIGINT as a terminal delivers it: a suite started in the background (`cmd &` in
        # a script) ignores SIGINT, and a child inherits that, so Python would not turn it
        # into KeyboardInterrupt; the demo gets the default disposition back.
        proc = subprocess.Popen([AKG, "demo", "--url", base, "--executor", "table",
                                 "--out", str(tmp_path / "out")], env=env, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        seen = ""
        while f"run {run['id']} (following the run already going)" not in seen:
            line = proc.stdout.readline()
            assert line, seen
            seen += line
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=30)
        assert proc.returncode == 130, seen + rest
        assert "interrupted: what the service runs goes on" in rest
        assert httpx.get(f"{base}/runs/{run['id']}").json()["status"] == "running"
    # The server stops; then the worker dies mid-run (as a machine's restart would do).
    os.kill(pid, signal.SIGKILL)
    with servers(url, count=1) as [base]:
        # Seen once the process is gone (or its heartbeat is stale).
        _wait_for(base, run["id"], "interrupted")
        resumed = _demo(base, url, tmp_path)
        assert resumed.returncode == 0, resumed.stdout + resumed.stderr
        assert f"run {run['id']} (resuming the interrupted run)" in resumed.stdout
        assert httpx.get(f"{base}/runs", params={"limit": 1}).json()["total"] == 1
        state = httpx.get(f"{base}/runs/{run['id']}").json()
        assert state["status"] == "done" and state["experiments_done"] == 8
        assert f"run {run['id']}: 8 experiments" in resumed.stdout


def _worker_pid(url: str, run_id: int) -> int:
    from sqlalchemy.orm import sessionmaker

    from graph.db import make_engine
    from graph.models import Run

    engine = make_engine(url)
    try:
        with sessionmaker(bind=engine)() as session:
            return session.get(Run, run_id).worker_pid
    finally:
        engine.dispose()
