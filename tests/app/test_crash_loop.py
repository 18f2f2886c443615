"""The crash loop (issue 16, test 4), each backend: robots post outcomes as fast as they can
while the server is killed (SIGKILL) at random moments and started again (``AKG_CRASH_KILLS``
times: 15 in CI, which keeps the whole CI under an hour; the issue's figure is 50, by hand); they
retry what got no answer with the same Idempotency-Key. Afterwards ``akg check`` finds
no violation (one outcome action per closed experiment, every belief equal to a replay of
its evidence, and on SQLite ``PRAGMA integrity_check`` ok), and every acknowledged
outcome is in the store. The restart times are printed."""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import threading
import time
import uuid

import httpx2 as httpx
import numpy as np
import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import sessionmaker

from graph.models import Affordance, Environment, Experiment, Object
from tests.app.servers import AKG, _admin_headers, akg, child_url, free_port, wait_until_answers

pytestmark = [pytest.mark.process, pytest.mark.dialect, pytest.mark.slow]

KILLS, ROBOTS, EXPERIMENTS = int(os.environ.get("AKG_CRASH_KILLS", 15)), 4, 3000


class Server:
    """One ``akg serve`` on a fixed port, killed and started again by the test."""

    def __init__(self, url: str) -> None:
        self.url, self.port = url, free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.proc: subprocess.Popen | None = None

    def start(self) -> float:
        started = time.monotonic()
        env = {**os.environ, "AKG_DATABASE_URL": self.url, "AKG_PORT": str(self.port),
               "AKG_LOG_LEVEL": "warning", "AKG_RATE_LIMIT": ""}
        self.proc = subprocess.Popen([AKG, "serve"], env=env, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        wait_until_answers(self.base, self.proc, lambda: "the server exited", path="/ready")
        return time.monotonic() - started

    def kill(self) -> None:
        os.kill(self.proc.pid, signal.SIGKILL)
        self.proc.wait()


def _proposed(engine, count: int) -> None:
    with sessionmaker(bind=engine)() as session:
        toy = session.scalars(select(Environment).where(Environment.name == "toy")).one()
        objects = session.scalars(select(Object).where(Object.environment_id == toy.id)).all()
        affordances = {a.name: a for a in session.scalars(select(Affordance))}
        rows = []
        for i in range(count):
            tool = objects[i % len(objects)]
            if i % 2:
                rows.append(Experiment(affordance=affordances["carry"], environment_id=toy.id,
                                       tool=tool, strategy="random", mode="available",
                                       gain=1.0, p_success=0.5, informs=["carry"],
                                       belief_version=0))
            else:
                affected = objects[(i // 2 + 1 + i % len(objects)) % len(objects)]
                if affected.id == tool.id:
                    affected = objects[(objects.index(tool) + 1) % len(objects)]
                rows.append(Experiment(affordance=affordances["stack"], environment_id=toy.id,
                                       tool=tool, affected=affected, strategy="random",
                                       mode="available", gain=1.0, p_success=0.5,
                                       informs=["stack"], belief_version=0))
        session.add_all(rows)
        session.commit()


def _until_answered(send, stop: threading.Event):
    """``send()`` again (the same request, the same key) until the server answers."""
    while not stop.is_set():
        try:
            return send()
        except httpx.TransportError:
            time.sleep(0.05)
    return None


def _robot(base, headers, name, stop, acknowledged, errors):
    with httpx.Client(base_url=base, timeout=10, headers=headers) as http:
        while not stop.is_set():
            key = str(uuid.uuid4())
            claimed = _until_answered(lambda: http.post(
                "/experiments/next", json={"actor": name, "ttl_seconds": 120},
                headers={"Idempotency-Key": key}), stop)
            if claimed is None or claimed.status_code == 204:
                return
            if claimed.status_code != 200:
                errors.append(f"claim {claimed.status_code} {claimed.text}")
                return
            e = claimed.json()
            body = {"actor": name, "success": bool(e["id"] % 2),
                    "effects": {"grasp": "top", "released": True}}
            key = str(uuid.uuid4())
            posted = _until_answered(lambda: http.post(
                f"/experiments/{e['id']}/outcome", json=body,
                headers={"Idempotency-Key": key}), stop)
            if posted is None:
                return
            if posted.status_code != 200:
                errors.append(f"outcome {posted.status_code} {posted.text}")
                return
            acknowledged.append(e["id"])


def test_fifty_kills_during_an_outcome_storm_leave_a_consistent_store(database, capsys):
    url = child_url(database)
    headers = _admin_headers(url)
    server = Server(url)
    first_start = server.start()
    with httpx.Client(base_url=server.base, timeout=60, headers=headers) as http:
        assert http.post("/hypotheses/generate", json={}).status_code == 200
        for i in range(ROBOTS):
            assert http.post("/actors", json={"name": f"storm-{i}", "kind": "robot"}
                             ).status_code == 201
    _proposed(database, EXPERIMENTS)
    stop = threading.Event()
    acknowledged: list[int] = []
    errors: list[str] = []
    robots = [threading.Thread(target=_robot, args=(server.base, headers, f"storm-{i}", stop,
                                                    acknowledged, errors))
              for i in range(ROBOTS)]
    for robot in robots:
        robot.start()
    rng = np.random.default_rng(16)
    restarts = []
    try:
        for _ in range(KILLS):
            time.sleep(float(rng.uniform(0.05, 0.6)))
            server.kill()
            restarts.append(server.start())
            assert not errors, errors[:3]
    finally:
        time.sleep(1.0)
        stop.set()
        for robot in robots:
            robot.join(timeout=60)
        server.kill()
    assert errors == [], errors[:3]

    check = akg("check", "--json", url=url, timeout=600)
    report = json.loads(check.stdout)
    with sessionmaker(bind=database)() as session:
        done = set(session.scalars(select(Experiment.id).where(Experiment.status == "done")))
        claimed = session.scalar(select(func.count()).select_from(Experiment)
                                 .where(Experiment.status == "claimed"))
    with capsys.disabled():
        print(f"\ncrash loop ({database.dialect.name}): {KILLS} SIGKILLs, {len(acknowledged)} "
              f"outcomes acknowledged, {len(done)} experiments done, {claimed} left claimed "
              f"(leases that outlived a lost answer); restart to /ready median "
              f"{statistics.median(restarts):.2f} s, max {max(restarts):.2f} s (first start "
              f"{first_start:.2f} s); akg check: {len(report['violations'])} violations")
    assert check.returncode == 0, report["violations"][:10]
    assert set(acknowledged) <= done                 # nothing acknowledged was lost
    assert len(acknowledged) == len(set(acknowledged))
    assert len(acknowledged) > KILLS                 # the storm did go on between kills
