"""Regenerating the pools while robots post outcomes loses nothing (each backend, two
server processes on one database): afterwards every belief counts exactly its outcome
actions and equals the replay of the recorded evidence."""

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
from graph.models import Action, Affordance, Belief, Pool, PoolHistory
from tests import rules
from tests.app.servers import child_url, headers_for, servers
from tests.app.test_learning_api import _replayed_posterior

ROBOTS = 8
#: The storm lasts until it has interleaved enough regenerations with enough outcomes
#: (how long that takes depends on the machine, which this test does not measure), or
#: fails at this deadline.
GENERATIONS, OUTCOMES, DEADLINE_SECONDS = 10, 20, 120.0


def _robot(base, name, objects, seed, stop, errors, counter, lock):
    rng = np.random.default_rng(seed)
    with httpx.Client(base_url=base, timeout=60, headers=headers_for(base)) as http:
        while not stop.is_set():
            http.post("/experiments/select", json={"environment": "toy", "k": 2,
                                                    "strategy": "random",
                                                    "seed": int(rng.integers(1 << 30))})
            claimed = http.post("/experiments/next", json={"actor": name},
                                headers={"Idempotency-Key": str(uuid.uuid4())})
            if claimed.status_code == 204:
                continue
            if claimed.status_code != 200:
                errors.append(f"claim {claimed.status_code} {claimed.text}")
                return
            e = claimed.json()
            tool = objects[e["tool_id"]]
            affected = objects[e["affected_id"]] if e["affected_id"] else None
            body = {"actor": name, "success": rules.outcome(e["affordance"], tool, affected)}
            posted = http.post(f"/experiments/{e['id']}/outcome", json=body,
                               headers={"Idempotency-Key": str(uuid.uuid4())})
            if posted.status_code != 200:
                errors.append(f"outcome {posted.status_code} {posted.text}")
                return
            with lock:
                counter[0] += 1


@pytest.mark.parametrize("seed", range(int(os.environ.get("AKG_RACE_SEEDS", 2))))
@pytest.mark.process
@pytest.mark.dialect
def test_regenerating_during_outcomes_loses_none(database, seed):
    with servers(child_url(database), count=2) as bases:
        with httpx.Client(base_url=bases[0], timeout=60, headers=headers_for(bases[0])) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
            for i in range(ROBOTS):
                assert http.post("/actors", json={"name": f"robot-{i}",
                                                  "kind": "robot"}).status_code == 201
            page = http.get("/objects", params={"environment": "toy", "limit": 1000}).json()
            objects = {o["id"]: o["properties"] for o in page["items"]}
        stop, lock = threading.Event(), threading.Lock()
        errors: list[str] = []
        counter = [0]
        generations = 0
        with ThreadPoolExecutor(ROBOTS) as pool:
            robots = [pool.submit(_robot, bases[i % 2], f"robot-{i}", objects, seed * 100 + i,
                                  stop, errors, counter, lock) for i in range(ROBOTS)]
            deadline = time.monotonic() + DEADLINE_SECONDS
            with httpx.Client(base_url=bases[1], timeout=60, headers=headers_for(bases[1])) as http:
                while (time.monotonic() < deadline and not errors
                       and (generations < GENERATIONS or counter[0] < OUTCOMES)):
                    regenerated = http.post("/hypotheses/generate", json={})
                    assert regenerated.status_code == 200, regenerated.text
                    generations += 1
                    time.sleep(0.2)
            stop.set()
            for robot in robots:
                robot.result()
        assert not errors, errors[:3]
        assert counter[0] >= OUTCOMES and generations >= GENERATIONS, (counter[0], generations)

    with sessionmaker(bind=database)() as session:
        for affordance in session.scalars(select(Affordance)):
            replayed, _ = _replayed_posterior(session, affordance.name)
            # Every outcome the independent replay applies, counted once (carry's include
            # the first stage of the attempts that presuppose it).
            outcomes = len(replayed.history)
            evidence = session.scalar(select(Belief.evidence).where(
                Belief.affordance_id == affordance.id))
            assert evidence == outcomes, (affordance.name, evidence, outcomes)
            stored = load(session, affordance).belief
            for role in stored.pool_names():
                np.testing.assert_allclose(stored.model_weights(role),
                                           replayed.model_weights(role), atol=1e-9, rtol=0)
            # The learning curve kept every point: one per generation and one per outcome.
            tool = session.scalars(select(Pool.id).where(Pool.affordance_id == affordance.id,
                                                         Pool.role == "tool")).one()
            events = dict(session.execute(
                select(PoolHistory.event, func.count()).where(PoolHistory.pool_id == tool)
                .group_by(PoolHistory.event)).all())
            assert events == {"generated": generations + 1, "outcome": outcomes} if outcomes \
                else {"generated": generations + 1}, events
