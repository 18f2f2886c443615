"""``akg check``: a store the API wrote passes every check; each kind of damage a crash or
a hand edit could leave is found, named, and makes the command exit 1."""

from __future__ import annotations

import json

import pytest
from sqlalchemy import delete, select, update
from sqlalchemy.orm import sessionmaker

from app.services.consistency import CHECKS, check_store
from graph.beliefs import load
from graph.learning_store import store_update
from graph.models import Affordance, Belief, Event, Experiment, Model, Pool, Snapshot
from tests.app.servers import akg, child_url
from tests.app.test_learning_api import _objects, _run_outcome
from tests.backends import BACKENDS, fresh_database
from tests.factories import bundled_app, keyed_client


def _outcomes(client, n: int) -> list[dict]:
    """``n`` experiments proposed, claimed and given the rules' outcome; one more proposed."""
    objects = _objects(client, "toy")
    done = []
    for i in range(n + 1):
        [experiment] = client.post("/experiments/select", json={
            "environment": "toy", "affordances": ["stack" if i % 2 else "carry"],
            "strategy": "random", "seed": i}).json()
        if i == n:
            break
        claimed = client.post(f"/experiments/{experiment['id']}/claim", json={"actor": "pr2"})
        assert claimed.status_code == 200, claimed.text
        posted = _run_outcome(client, experiment, objects)
        assert posted.status_code == 200, posted.text
        done.append(experiment)
    return done


def _found(session, check: str) -> list[str]:
    report = check_store(session)
    return [f"{v.subject}: {v.detail}" for v in report.violations if v.check == check]


def test_a_store_the_api_wrote_passes_and_every_damage_is_found(client, session):
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    done = _outcomes(client, 4)
    session.expire_all()
    report = check_store(session)
    assert report.ok, report.violations
    assert list(report.examined) == list(CHECKS)
    assert report.examined["outcomes"] == 5 and report.examined["beliefs"] == 4
    assert report.examined["events"] > 0

    # outcomes: a done experiment that lost its action; a proposed one that has one.
    first, second = done[0]["id"], done[1]["id"]
    action = session.get(Experiment, first).action_id
    session.execute(update(Experiment).where(Experiment.id == first).values(action_id=None))
    session.flush()
    found = _found(session, "outcomes")
    assert f"experiment {first}: done, but names no outcome action" in found
    session.execute(update(Experiment).where(Experiment.id == first).values(action_id=action))
    proposed = session.scalars(select(Experiment.id).where(Experiment.status == "proposed")
                               ).first()
    session.execute(update(Experiment).where(Experiment.id == second).values(
        action_id=session.get(Experiment, done[2]["id"]).action_id))
    session.flush()
    found = _found(session, "outcomes")
    assert any(f.startswith("action ") and "the outcome of 2 experiments" in f for f in found)
    assert any(f.startswith(f"experiment {second}: its outcome action") for f in found)

    # beliefs: a posterior moved by an outcome no action records; a wrong evidence count.
    session.rollback()
    carry = session.scalars(select(Affordance).where(Affordance.name == "carry")).one()
    loaded = load(session, carry)
    belief = loaded.belief
    # An object the carry models disagree on (a failure on it moves their weights).
    codes = [belief.universe.encode(o["properties"]) for o in _objects(client, "toy").values()]
    votes = [float(belief.role_vote("tool", c[None, :])[0]) for c in codes]
    disputed = next(c for c, v in zip(codes, votes) if 0.01 < v < 0.99)
    belief.update(disputed, None, False)
    store_update(session, loaded.row, belief)
    session.flush()
    found = _found(session, "beliefs")
    assert any(f.startswith("belief of carry: tool weights differ from a replay") for f in found)
    assert any(f.startswith("belief of carry: counts") for f in found)
    session.rollback()
    assert _found(session, "beliefs") == []

    # models: evidence hides models (size shrinks) while their rows stay: no violation
    # (the crash loop's storm found the check had mistaken one for the other)
    shrunk = session.scalars(select(Pool).where(Pool.role == "tool")
                             .where(Pool.affordance_id == carry.id)).one()
    shrunk.size = 1
    session.flush()
    assert _found(session, "models") == []
    shrunk.size = shrunk.consistent + 1
    session.flush()
    assert _found(session, "models") == [
        f"pool {shrunk.id} (tool): shows {shrunk.consistent + 1} models of a space of "
        f"{shrunk.consistent}"]
    session.rollback()

    # models: a model row gone; snapshots: a picture of an experiment never done.
    pool = session.scalars(select(Pool).where(Pool.role == "tool")
                           .where(Pool.affordance_id == carry.id)).one()
    victim = session.scalars(select(Model.id).where(Model.pool_id == pool.id)).first()
    session.execute(delete(Model).where(Model.id == victim))
    session.add(Snapshot(experiment_id=proposed, kind="before", png=b"\x89PNG"))
    session.flush()
    assert _found(session, "models") == [
        f"pool {pool.id} (tool): holds {pool.consistent - 1} model rows; its space has "
        f"{pool.consistent} models"]
    assert _found(session, "snapshots") == [
        f"snapshot {session.scalars(select(Snapshot.id)).one()} (before): its experiment "
        f"{proposed} is proposed, not done"]

    # events: a second outcome of one experiment, and an event naming a missing one.
    session.add(Event(kind="experiment.outcome", payload={"experiment": first, "actor": "pr2",
                                                          "success": True, "action": action}))
    session.add(Event(kind="experiment.claimed", payload={"experiment": 10_000_000}))
    session.flush()
    found = _found(session, "events")
    assert len(found) == 2
    assert any(f"a second outcome of experiment {first}" in f for f in found)
    assert any("names experiment 10000000, which does not exist" in f for f in found)
    assert not check_store(session).ok


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.process
def test_the_command_exits_1_and_lists_what_it_found(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (engine, _):
        app = bundled_app(engine, tmp_path)
        sessions = sessionmaker(bind=engine, expire_on_commit=False)
        with keyed_client(app) as client:
            assert client.post("/hypotheses/generate", json={}).status_code == 200
            done = _outcomes(client, 2)
        url = child_url(engine)
        clean = akg("check", url=url)
        assert clean.returncode == 0, clean.stdout + clean.stderr
        assert "ok: no violations" in clean.stdout and "beliefs" in clean.stdout

        with sessions() as session:
            session.execute(update(Experiment).where(Experiment.id == done[0]["id"])
                            .values(action_id=None))
            session.execute(update(Belief).values(evidence=Belief.evidence + 1))
            session.commit()
        broken = akg("check", url=url)
        assert broken.returncode == 1
        assert f"outcomes: experiment {done[0]['id']}: done, but names no outcome action" \
            in broken.stdout
        assert "violations" in broken.stdout.splitlines()[-1]
        document = json.loads(akg("check", "--json", url=url).stdout)
        assert document["ok"] is False
        by_check = {c["check"]: c["violations"] for c in document["checks"]}
        assert by_check["outcomes"] == 1 and by_check["beliefs"] == 4
        # Its outcome event still names the action the experiment lost.
        assert by_check["events"] == 1
        assert by_check["models"] == by_check["snapshots"] == by_check["storage"] == 0
        if backend == "sqlite":
            # A row written with foreign keys off (a hand edit): the storage check sees it.
            import sqlite3
            raw = sqlite3.connect(engine.url.database)
            raw.execute("PRAGMA foreign_keys=OFF")
            raw.execute("INSERT INTO snapshot (experiment_id, kind, png, created_at) "
                        "VALUES (10000000, 'after', x'89', '2026-12-21 00:00:00')")
            raw.commit()
            raw.close()
            document = json.loads(akg("check", "--json", url=url).stdout)
            found = [v for v in document["violations"] if v["check"] in ("storage", "snapshots")]
            assert [v["check"] for v in found] == ["snapshots", "storage"]
            assert found[1]["detail"] == "refers to a missing experiment row"
