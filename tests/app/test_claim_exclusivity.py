"""Claim exclusivity (issue 16, test 2), each backend, two server processes on one
database: 16 pollers drain 500 experiments while one robot process, killed (SIGKILL) with
an experiment claimed, never posts. No experiment is handed to two pollers, none is left
over, and the dead robot's experiment is claimed again once its lease runs out (within
the TTL + 10 %)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor

import httpx2 as httpx
import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import sessionmaker

from graph.models import Action, Affordance, Environment, Experiment, Object
from tests.app.servers import child_url, headers_for, servers

pytestmark = [pytest.mark.process, pytest.mark.dialect]

EXPERIMENTS = int(os.environ.get("AKG_CLAIM_EXPERIMENTS", 200))
POLLERS, LEASE_SECONDS = 16, 4.0

#: The robot that dies: it claims one experiment, says which, and waits to be killed.
_DOOMED = """
import json, sys, httpx2 as httpx
answer = httpx.post(sys.argv[1] + "/experiments/next", timeout=30,
                    headers={"Authorization": sys.argv[2]},
                    json={"actor": "doomed", "ttl_seconds": float(sys.argv[3])})
print(json.dumps(answer.json()), flush=True)
sys.stdin.read()
"""


def _post(http, path: str, body: dict, retried: list[str], attempts: int = 5):
    """POST as a robot should: a 503 with Retry-After (a write that waited out SQLite's
    busy timeout on a starved machine: nothing was written) is sent again after that
    pause, with the same Idempotency-Key, so a retry can never claim or count twice."""
    key = str(uuid.uuid4())
    for _ in range(attempts):
        answer = http.post(path, json=body, headers={"Idempotency-Key": key})
        if answer.status_code != 503 or "Retry-After" not in answer.headers:
            return answer
        retried.append(path)
        time.sleep(float(answer.headers["Retry-After"]))
    return answer


def _proposed(engine, count: int) -> None:
    """``count`` proposed carry experiments over the toy objects (committed), with gains
    that order them."""
    with sessionmaker(bind=engine)() as session:
        carry = session.scalars(select(Affordance).where(Affordance.name == "carry")).one()
        toy = session.scalars(select(Environment).where(Environment.name == "toy")).one()
        objects = session.scalars(select(Object).where(Object.environment_id == toy.id)).all()
        session.add_all(Experiment(affordance=carry, environment_id=toy.id,
                                   tool=objects[i % len(objects)], strategy="random",
                                   mode="available", gain=1.0 - i / count, p_success=0.5,
                                   informs=["carry"], belief_version=0)
                        for i in range(count))
        session.commit()


def test_pollers_drain_every_experiment_once_while_a_robot_dies_holding_one(database, capsys):
    url = child_url(database)
    with servers(url, count=2) as bases:
        admin = headers_for(bases[0])
        with httpx.Client(base_url=bases[0], timeout=60, headers=admin) as http:
            assert http.post("/hypotheses/generate", json={"affordances": ["carry"]}
                             ).status_code == 200
            for i in range(POLLERS):
                assert http.post("/actors", json={"name": f"poller-{i}", "kind": "robot"}
                                 ).status_code == 201
            assert http.post("/actors", json={"name": "doomed", "kind": "robot"}
                             ).status_code == 201
        _proposed(database, EXPERIMENTS)

        doomed = subprocess.Popen([sys.executable, "-c", _DOOMED, bases[1],
                                   admin["Authorization"], str(LEASE_SECONDS)],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        held = json.loads(doomed.stdout.readline())
        claimed_at = time.monotonic()
        os.kill(doomed.pid, signal.SIGKILL)
        doomed.wait()

        lock = threading.Lock()
        claims: dict[int, list[str]] = {}
        reclaimed_after: list[float] = []
        errors: list[str] = []
        retried: list[str] = []

        def poller(i: int) -> None:
            name = f"poller-{i}"
            with httpx.Client(base_url=bases[i % 2], timeout=60,
                              headers=headers_for(bases[i % 2])) as http:
                idle_since = None
                while True:
                    answer = _post(http, "/experiments/next",
                                   {"actor": name, "ttl_seconds": 60}, retried)
                    if answer.status_code == 204:
                        # nothing open: done once the dead robot's lease has run out too
                        idle_since = idle_since or time.monotonic()
                        if time.monotonic() - claimed_at > 3 * LEASE_SECONDS and \
                                time.monotonic() - idle_since > 1:
                            return
                        time.sleep(0.05)
                        continue
                    idle_since = None
                    if answer.status_code != 200:
                        errors.append(f"claim {answer.status_code} {answer.text}")
                        return
                    e = answer.json()
                    with lock:
                        claims.setdefault(e["id"], []).append(name)
                        if e["id"] == held["id"]:
                            reclaimed_after.append(time.monotonic() - claimed_at)
                    posted = _post(http, f"/experiments/{e['id']}/outcome",
                                   {"actor": name, "success": e["id"] % 3 == 0}, retried)
                    if posted.status_code != 200:
                        errors.append(f"outcome {posted.status_code} {posted.text}")
                        return

        started = time.monotonic()
        with ThreadPoolExecutor(POLLERS) as pool:
            list(pool.map(poller, range(POLLERS)))
        took = time.monotonic() - started

    assert errors == [], errors[:3]
    double = {e: who for e, who in claims.items() if len(who) > 1}
    with sessionmaker(bind=database)() as session:
        left = session.scalar(select(func.count()).select_from(Experiment)
                              .where(Experiment.status != "done"))
        actions = session.scalar(select(func.count()).select_from(Action)
                                 .where(Action.source == "experiment"))
    with capsys.disabled():
        print(f"\nclaim exclusivity ({database.dialect.name}): {len(claims)} experiments "
              f"drained by {POLLERS} pollers in {took:.1f} s; {len(double)} double claims, "
              f"{left} stranded; the dead robot's experiment claimed again after "
              f"{reclaimed_after[0] if reclaimed_after else float('nan'):.2f} s "
              f"(lease {LEASE_SECONDS:g} s); {len(retried)} requests retried after a 503")
    assert double == {}
    assert left == 0 and actions == EXPERIMENTS == len(claims)
    assert len(reclaimed_after) == 1
    assert LEASE_SECONDS * 0.9 <= reclaimed_after[0] <= LEASE_SECONDS * 1.1
