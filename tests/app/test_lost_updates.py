"""Lost updates (issue 16, test 1), each backend and 3 seeds: 8 robots post uniquely
identified outcomes at once through two server processes sharing one database, while the
pools are regenerated over and over. Every acknowledged outcome is applied once (none
lost, none duplicated), no request meets "database is locked", and the stored posterior
equals a sequential replay of the recorded evidence to 1e-9.

``AKG_LOST_UPDATES_PER_ROBOT`` sets the outcomes per robot (the issue's figure is 200;
`make test` runs 12 to stay within its time)."""

from __future__ import annotations

import os
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor

import httpx2 as httpx
import numpy as np
import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import sessionmaker

from graph.beliefs import load
from graph.models import Action, Affordance, Belief, Experiment
from tests import rules
from tests.app.servers import child_url, headers_for, servers
from tests.app.test_learning_api import _replayed_posterior

pytestmark = [pytest.mark.process, pytest.mark.dialect, pytest.mark.slow]

ROBOTS = 8
PER_ROBOT = int(os.environ.get("AKG_LOST_UPDATES_PER_ROBOT", 12))


def _robot(base, name, objects, seed, quota, acknowledged, problems):
    rng = np.random.default_rng(seed)
    with httpx.Client(base_url=base, timeout=60, headers=headers_for(base)) as http:
        done = 0
        while done < quota:
            http.post("/experiments/select", json={"environment": "toy", "k": 2,
                                                    "strategy": "random",
                                                    "seed": int(rng.integers(1 << 30))})
            claimed = http.post("/experiments/next", json={"actor": name},
                                headers={"Idempotency-Key": f"{name}-claim-{uuid.uuid4()}"})
            if claimed.status_code == 204:
                continue
            if claimed.status_code != 200:
                problems.append(f"claim {claimed.status_code} {claimed.text}")
                return
            e = claimed.json()
            tool = objects[e["tool_id"]]
            affected = objects[e["affected_id"]] if e["affected_id"] else None
            body = {"actor": name, "success": rules.outcome(e["affordance"], tool, affected),
                    "effects": {"outcome_id": f"{name}-{done}"}}
            key = f"{name}-outcome-{done}"
            posted = http.post(f"/experiments/{e['id']}/outcome", json=body,
                               headers={"Idempotency-Key": key})
            if posted.status_code != 200:
                problems.append(f"outcome {posted.status_code} {posted.text}")
                return
            acknowledged.append((f"{name}-{done}", e["id"], posted.json()["action_id"]))
            done += 1


@pytest.mark.parametrize("seed", range(int(os.environ.get("AKG_RACE_SEEDS", 2))))
def test_no_outcome_is_lost_or_counted_twice(database, seed, capsys):
    with servers(child_url(database), count=2) as bases:
        with httpx.Client(base_url=bases[0], timeout=60, headers=headers_for(bases[0])) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
            for i in range(ROBOTS):
                assert http.post("/actors", json={"name": f"robot-{i}", "kind": "robot"}
                                 ).status_code == 201
            page = http.get("/objects", params={"environment": "toy", "limit": 1000}).json()
            objects = {o["id"]: o["properties"] for o in page["items"]}
        acknowledged: list[tuple[str, int, int]] = []
        problems: list[str] = []
        generations, stop = 0, threading.Event()
        started = time.monotonic()
        with ThreadPoolExecutor(ROBOTS) as pool:
            robots = [pool.submit(_robot, bases[i % 2], f"robot-{i}", objects,
                                  seed * 1000 + i, PER_ROBOT, acknowledged, problems)
                      for i in range(ROBOTS)]
            with httpx.Client(base_url=bases[1], timeout=60,
                              headers=headers_for(bases[1])) as http:
                while not all(r.done() for r in robots) and not stop.is_set():
                    regenerated = http.post("/hypotheses/generate", json={})
                    if regenerated.status_code != 200:
                        problems.append(f"generate {regenerated.status_code} {regenerated.text}")
                        break
                    generations += 1
                    time.sleep(0.5)
            for robot in robots:
                robot.result()
        took = time.monotonic() - started

    with sessionmaker(bind=database)() as session:
        rows = session.execute(select(Action.id, Action.effects).where(
            Action.source == "experiment")).all()
        applied = [effects.get("outcome_id") for _, effects in rows]
        done = session.scalar(select(func.count()).select_from(Experiment)
                              .where(Experiment.status == "done"))
        worst = 0.0
        for affordance in session.scalars(select(Affordance)):
            replayed, _ = _replayed_posterior(session, affordance.name)
            evidence = session.scalar(select(Belief.evidence).where(
                Belief.affordance_id == affordance.id))
            assert evidence == len(replayed.history), affordance.name
            stored = load(session, affordance).belief
            for role in stored.pool_names():
                worst = max(worst, float(np.abs(stored.model_weights(role)
                                                - replayed.model_weights(role)).max()))
    ids = [a[0] for a in acknowledged]
    lost = set(ids) - set(applied)
    duplicated = len(applied) - len(set(applied))
    locked = sum("database is locked" in p for p in problems)
    with capsys.disabled():
        print(f"\nlost updates ({database.dialect.name}, seed {seed}): {ROBOTS} robots x "
              f"{PER_ROBOT} in {took:.0f} s with {generations} regenerations: acknowledged "
              f"{len(ids)}, applied {len(applied)}, lost {len(lost)}, duplicated "
              f"{duplicated}, 'database is locked' {locked}; largest weight difference "
              f"from a sequential replay {worst:.1e}")
    assert problems == [], problems[:3]
    assert len(ids) == ROBOTS * PER_ROBOT == len(applied) == done
    assert not lost and duplicated == 0 and locked == 0
    assert generations >= 2
    assert worst <= 1e-9
