"""Background learning runs in worker processes, against real server processes: a run
reaches the stopping rule; a killed worker leaves an interrupted run (no half-applied
outcome) that resumes; a cancelled run stops.

The tests that interrupt a run give it ``min_gain: 0``, so that only "one distinguishable
class per pool" can stop it early (which takes the toy environment over 100 experiments,
more than they allow), and they act on what they poll from the run, never on a sleep.
"""

from __future__ import annotations

import itertools
import os
import signal
import time

import httpx2 as httpx
import numpy as np
import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import sessionmaker

from graph.beliefs import load
from graph.models import Action, Affordance, Belief, Experiment, Run
from tests import rules
from tests.app.servers import child_url, headers_for, servers
from tests.app.test_learning_api import _replayed_posterior
from tests.factories import copy_of


def toy_labels(http) -> list[dict]:
    objects = http.get("/objects", params={"environment": "toy", "limit": 1000}).json()["items"]
    labels = []
    for name, roles in (("carry", 1), ("place", 1), ("stack", 2), ("insert", 2)):
        if roles == 1:
            labels += [{"affordance": name, "tool": o["name"],
                        "label": rules.outcome(name, o["properties"])} for o in objects]
        else:
            labels += [{"affordance": name, "tool": t["name"], "affected": a["name"],
                        "label": rules.outcome(name, t["properties"], a["properties"])}
                       for t, a in itertools.permutations(objects, 2)]
    return labels


def _prepare(base):
    with httpx.Client(base_url=base, timeout=30, headers=headers_for(base)) as http:
        written = http.put("/ground-truth", json={"environment": "toy", "labels": toy_labels(http)})
        assert written.status_code == 200, written.text
        assert http.post("/hypotheses/generate", json={}).status_code == 200


def _until(http, run_id, done, timeout=120, interval=0.1):
    """Poll the run until ``done(run)`` holds; fail with the run at the deadline."""
    deadline = time.monotonic() + timeout
    while True:
        run = http.get(f"/runs/{run_id}").json()
        if done(run):
            return run
        assert time.monotonic() < deadline, run
        time.sleep(interval)


def _wait(http, run_id, statuses, timeout=120):
    return _until(http, run_id, lambda run: run["status"] in statuses, timeout, interval=0.2)


def _running_with(http, run_id, experiments, timeout=60):
    """Poll until the run has done ``experiments`` experiments; it must not end first."""
    def enough(run):
        assert run["status"] in ("queued", "running"), run
        return run["experiments_done"] >= experiments
    return _until(http, run_id, enough, timeout)


def _consistent(engine):
    """Every outcome applied whole: evidence counted once per experiment action, and the
    stored posterior equals the replay of the recorded actions."""
    with sessionmaker(bind=engine)() as session:
        actions = session.scalar(select(func.count()).select_from(Action)
                                 .where(Action.source == "experiment"))
        evidence = session.scalar(select(func.sum(Belief.evidence)))
        done = session.scalar(select(func.count()).select_from(Experiment)
                              .where(Experiment.status == "done"))
        assert actions == done
        replayed_total = 0
        for affordance in session.scalars(select(Affordance)):
            replayed, _ = _replayed_posterior(session, affordance.name)
            # Counted once: what the independent replay applies (for carry, with the first
            # stage of the attempts that presuppose it; for those, not the failures
            # before the tool was let go).
            replayed_total += len(replayed.history)
            stored = load(session, affordance).belief
            for role in stored.pool_names():
                np.testing.assert_allclose(stored.model_weights(role),
                                           replayed.model_weights(role), atol=1e-9, rtol=0)
        assert evidence == replayed_total
        return actions


@pytest.mark.process
@pytest.mark.dialect
def test_a_run_reaches_the_stopping_rule(database):
    with servers(child_url(database), count=1) as [base]:
        _prepare(base)
        with httpx.Client(base_url=base, timeout=30, headers=headers_for(base)) as http:
            started = http.post("/runs", json={"environment": "toy", "max_experiments": 100})
            assert started.status_code == 202, started.text
            run = _wait(http, started.json()["id"], {"done", "failed"})
            assert run["status"] == "done", run
            assert run["result"]["reason"].startswith("stopping rule")
            assert 5 <= run["experiments_done"] < 100
            assert run["experiments_done"] == _consistent(database)
            accuracy = http.post("/evaluations", json={"environment": "toy"}).json()["results"]
            assert {a["affordance"] for a in accuracy} == {"carry", "place", "stack", "insert"}
            carry = next(a for a in accuracy if a["affordance"] == "carry")
            assert carry["accuracy"] == 1.0 and carry["cases"] == 15


@pytest.mark.process
@pytest.mark.dialect
def test_a_killed_worker_leaves_an_interrupted_run_that_resumes(database):
    url = child_url(database)
    with servers(url, count=1) as [base]:
        _prepare(base)
        with httpx.Client(base_url=base, timeout=30, headers=headers_for(base)) as http:
            run = http.post("/runs", json={"environment": "toy", "max_experiments": 40,
                                           "min_gain": 0, "pace_seconds": 0.3}).json()
            _running_with(http, run["id"], 3)
            with sessionmaker(bind=database)() as session:
                pid = session.get(Run, run["id"]).worker_pid
            # Freeze the worker where it is, so it cannot reach max_experiments while
            # the server stops.
            os.kill(pid, signal.SIGSTOP)
    # The server is gone; now the worker dies mid-run.
    os.kill(pid, signal.SIGKILL)
    with servers(url, count=1) as [base]:
        with httpx.Client(base_url=base, timeout=30, headers=headers_for(base)) as http:
            # Seen as soon as the process is gone, or once its heartbeat is stale (a
            # killed process nobody has reaped yet still answers kill(0)).
            def interrupted(run):
                assert run["status"] in ("running", "interrupted"), run
                return run["status"] == "interrupted"
            _until(http, run["id"], interrupted, timeout=60)
            done_before = _consistent(database)
            assert done_before >= 3
            resumed = http.post(f"/runs/{run['id']}/resume")
            assert resumed.status_code == 202, resumed.text
            final = _wait(http, run["id"], {"done", "failed"})
            assert final["status"] == "done", final
            assert _consistent(database) == final["experiments_done"] >= done_before


@pytest.mark.process
@pytest.mark.dialect
def test_a_cancelled_run_stops(database):
    with servers(child_url(database), count=1) as [base]:
        _prepare(base)
        with httpx.Client(base_url=base, timeout=30, headers=headers_for(base)) as http:
            run = http.post("/runs", json={"environment": "toy", "max_experiments": 100,
                                           "min_gain": 0, "pace_seconds": 0.2}).json()
            _running_with(http, run["id"], 1)
            assert http.post(f"/runs/{run['id']}/cancel").status_code == 200
            final = _wait(http, run["id"], {"cancelled", "done"})
            assert final["status"] == "cancelled", final
            assert 1 <= final["experiments_done"] < 100, final
            assert http.post(f"/runs/{run['id']}/cancel").status_code == 409
            assert http.post(f"/runs/{run['id']}/resume").status_code == 409
        _consistent(database)


@pytest.mark.process
def test_a_run_without_ground_truth_fails_with_the_reason(database):
    with servers(child_url(database), count=1) as [base]:
        with httpx.Client(base_url=base, timeout=30, headers=headers_for(base)) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
            env, _ = copy_of(http, "breakfast")
            run = http.post("/runs", json={"environment": env}).json()
            final = _wait(http, run["id"], {"done", "failed"})
            assert final["status"] == "failed"
            assert "MissingGroundTruth" in final["error"] and "no ground truth" in final["error"]
    _consistent(database)


@pytest.mark.process
@pytest.mark.sim
@pytest.mark.slow
def test_a_sim_run_reaches_the_stopping_rule_with_pictures(database):
    """The sim executor: every experiment is a physical attempt on the simulated PR2 whose
    outcome the perception pipeline decides; no ground truth is stored or read. One
    backend is enough for the simulator (the embedded default; plans execute on
    PostgreSQL in tests/app/test_plan_execution.py), the run loop is tested on both."""
    with servers(child_url(database), count=1) as [base]:
        with httpx.Client(base_url=base, timeout=30, headers=headers_for(base)) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
            assert http.post("/runs", json={"environment": "toy", "executor": "sim",
                                            "noise": 0.2}).status_code == 422
            started = http.post("/runs", json={"environment": "toy", "executor": "sim",
                                               "max_experiments": 80, "noise": 0.005})
            assert started.status_code == 202, started.text
            run = _wait(http, started.json()["id"], {"done", "failed"}, timeout=900)
            assert run["status"] == "done", run
            assert run["result"]["reason"].startswith("stopping rule"), run["result"]
            assert run["experiments_done"] == _consistent(database)
            with sessionmaker(bind=database)() as session:
                experiment = session.scalars(select(Experiment).where(
                    Experiment.run_id == run["id"]).order_by(Experiment.id)).first()
                action = session.get(Action, experiment.action_id)
                assert action.effects["executor"] == "sim" and "perceived" in action.effects
            kinds = http.get(f"/experiments/{experiment.id}/snapshots").json()
            assert kinds == {"snapshots": ["before", "after"]}
            picture = http.get(f"/experiments/{experiment.id}/snapshots/after")
            assert picture.headers["content-type"] == "image/png"
            assert picture.content.startswith(b"\x89PNG")
            assert http.get(f"/experiments/{experiment.id}/snapshots/sideways").status_code == 422


@pytest.mark.sim
def test_where_the_room_teaches_nothing_more_a_sim_run_builds_the_ideal_object(database):
    """ideal_objects (issue 37, part 3): carry learned in a room of one object. Its own
    experiments soon teach less than min_gain, where the stopping rule would stop; the run
    builds the ideal object instead (values from learning.selection, attributes drawn by
    sim.rooms.object_with that derive exactly those values), tries it on the simulated
    PR2, and stops only when no buildable object would teach. The table executor refuses."""
    from app.exceptions import InvalidSetting
    from app.schemas.environments import EnvironmentCreate
    from app.schemas.learning import GenerateIn
    from app.schemas.objects import ObjectBulkCreate, ObjectCreate
    from app.schemas.runs import RunIn
    from app.services import environments as environment_service
    from app.services import learning as learning_service
    from app.services import runs as run_service
    from app.services.objects import create_objects
    from app.worker import execute_run
    from graph.models import Environment, Object

    sessions = sessionmaker(bind=database)
    with sessions() as session:
        learning_service.generate(session=session, data=GenerateIn(affordances=["carry"]))
        env = environment_service.create_environment(
            session=session, data=EnvironmentCreate(name="one-object room"))
        create_objects(session=session, data=ObjectBulkCreate(items=[ObjectCreate(
            name="Red Plastic Block", environment_id=env.id,
            properties={"color": "red", "material": "plastic", "rigidity": "hard",
                        "surface": "smooth", "concavity": "none", "shape": "cuboid"},
            attributes={"dimensions_m": [0.06, 0.05, 0.04], "mass_kg": 0.1})]))
        admission = run_service.Admission(max_active=4)
        with pytest.raises(InvalidSetting) as refused:
            run_service.create_run(session=session, admission=admission, data=RunIn(
                environment="one-object room", executor="table", ideal_objects=True))
        assert refused.value.field == "ideal_objects"
        run = run_service.create_run(session=session, admission=admission, data=RunIn(
            environment="one-object room", executor="sim", ideal_objects=True,
            max_experiments=6, min_gain=0.05))
        run_id = run.id
    assert execute_run(sessions, run_id) == "done"
    with sessions() as session:
        run = session.get(Run, run_id)
        env = session.scalars(select(Environment).where(
            Environment.name == "one-object room")).one()
        built = session.scalars(select(Object).where(
            Object.environment_id == env.id, Object.name.like("Ideal object %"))).all()
        assert built, run.result
        ideal = built[0]
        assert ideal.name == "Ideal object 1 (carry tool)"
        assert ideal.attributes["dimensions_m"] and ideal.attributes["mass_kg"] > 0
        tried = session.scalars(select(Experiment).where(
            Experiment.run_id == run_id, Experiment.tool_id == ideal.id)).all()
        assert tried and all(e.status == "done" for e in tried)
        action = session.get(Action, tried[0].action_id)
        assert action.effects["executor"] == "sim"
        assert run.experiments_done > 1
