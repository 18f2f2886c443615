"""Several robots at once, on two server processes sharing one database (each backend):
no experiment claimed twice, no outcome lost or double-counted, and the final posterior
equals the sequential replay of the recorded evidence."""

from __future__ import annotations

import threading
import uuid
from concurrent.futures import ThreadPoolExecutor

import httpx2 as httpx
import numpy as np
import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import sessionmaker

from graph.beliefs import load
from graph.models import Action, Affordance, Experiment
from tests import rules
from tests.app.servers import child_url, headers_for, servers
from tests.app.test_learning_api import _replayed_posterior

OUTCOMES = 100
ROBOTS = 8


@pytest.fixture
def shared(database):
    with servers(child_url(database), count=2) as bases:
        yield database, bases


def _objects(http):
    page = http.get("/objects", params={"environment": "toy", "limit": 1000}).json()
    return {o["id"]: o["properties"] for o in page["items"]}


@pytest.mark.process
@pytest.mark.dialect
def test_eight_robots_post_a_hundred_outcomes(shared):
    engine, bases = shared
    with httpx.Client(base_url=bases[0], timeout=30, headers=headers_for(bases[0])) as http:
        assert http.post("/hypotheses/generate", json={}).status_code == 200
        for i in range(ROBOTS):
            assert http.post("/actors", json={"name": f"robot-{i}", "kind": "robot"}).status_code == 201
        objects = _objects(http)

    lock = threading.Lock()
    posted: list[int] = []
    claims: dict[int, str] = {}
    errors: list[str] = []

    def robot(i: int) -> None:
        name = f"robot-{i}"
        with httpx.Client(base_url=bases[i % 2], timeout=30, headers=headers_for(bases[i % 2])) as http:
            while True:
                with lock:
                    if len(posted) >= OUTCOMES:
                        return
                http.post("/experiments/select", json={"environment": "toy", "k": 2,
                                                        "strategy": "random", "seed": i})
                claimed = http.post("/experiments/next", json={"actor": name},
                                    headers={"Idempotency-Key": str(uuid.uuid4())})
                if claimed.status_code == 204:
                    continue
                if claimed.status_code != 200:
                    errors.append(claimed.text)
                    return
                e = claimed.json()
                with lock:
                    if e["id"] in claims:
                        errors.append(f"experiment {e['id']} claimed twice")
                    claims[e["id"]] = name
                    if len(posted) >= OUTCOMES:
                        return  # leave it claimed: its lease runs out
                    posted.append(e["id"])
                tool = objects[e["tool_id"]]
                affected = objects[e["affected_id"]] if e["affected_id"] else None
                body = {"actor": name, "success": rules.outcome(e["affordance"], tool, affected)}
                key = str(uuid.uuid4())
                first = http.post(f"/experiments/{e['id']}/outcome", json=body,
                                  headers={"Idempotency-Key": key})
                retry = http.post(f"/experiments/{e['id']}/outcome", json=body,
                                  headers={"Idempotency-Key": key})
                if first.status_code != 200 or retry.json() != first.json():
                    errors.append(f"{first.status_code} {first.text} / {retry.text}")

    with ThreadPoolExecutor(ROBOTS) as pool:
        list(pool.map(robot, range(ROBOTS)))
    assert not errors, errors[:3]
    assert len(posted) == OUTCOMES

    with sessionmaker(bind=engine)() as session:
        actions = session.scalar(select(func.count()).select_from(Action)
                                 .where(Action.source == "experiment"))
        done = session.scalars(select(Experiment).where(Experiment.status == "done")).all()
        assert actions == OUTCOMES == len(done)
        assert len({e.action_id for e in done}) == OUTCOMES
        assert {e.id for e in done} == set(posted)
        worst = 0.0
        for affordance in session.scalars(select(Affordance)):
            replayed, _ = _replayed_posterior(session, affordance.name)
            stored = load(session, affordance).belief
            # Every outcome the independent replay applied (carry's include the first stage
            # of the attempts that presuppose it) is counted once.
            assert stored_evidence(session, affordance) == len(replayed.history)
            for role in stored.pool_names():
                worst = max(worst, float(np.abs(stored.model_weights(role)
                                                - replayed.model_weights(role)).max()))
        assert worst <= 1e-9, worst


def stored_evidence(session, affordance) -> int:
    from graph.models import Belief

    return session.scalars(select(Belief.evidence).where(Belief.affordance_id == affordance.id)).one()


@pytest.mark.process
@pytest.mark.dialect
def test_twenty_concurrent_requests_with_one_key_have_one_effect(shared):
    engine, bases = shared
    with httpx.Client(base_url=bases[0], timeout=30, headers=headers_for(bases[0])) as http:
        http.post("/hypotheses/generate", json={"affordances": ["carry"]})
        [e] = http.post("/experiments/select", json={"environment": "toy"}).json()
        assert http.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"}).status_code == 200

    def post(i: int):
        with httpx.Client(base_url=bases[i % 2], timeout=30, headers=headers_for(bases[i % 2])) as http:
            return http.post(f"/experiments/{e['id']}/outcome",
                             json={"actor": "pr2", "success": False},
                             headers={"Idempotency-Key": "one-key"})

    with ThreadPoolExecutor(20) as pool:
        responses = list(pool.map(post, range(20)))
    assert {r.status_code for r in responses} == {200}, [r.text for r in responses][:3]
    assert len({r.text for r in responses}) == 1
    with sessionmaker(bind=engine)() as session:
        assert session.scalar(select(func.count()).select_from(Action)
                              .where(Action.source == "experiment")) == 1
        carry = session.scalars(select(Affordance).where(Affordance.name == "carry")).one()
        assert stored_evidence(session, carry) == 1
