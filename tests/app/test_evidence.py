"""The stored posterior is always a replay of the recorded evidence, whatever writes the
evidence: regenerating (which keeps the learning curve), correcting or deleting an
action, recording a demonstration or an action directly, editing an object (which must
not rewrite what its past actions say), and beliefs stored by an earlier release."""

from __future__ import annotations

import io

import numpy as np
import pytest
from sqlalchemy import select

from app.services.evidence import rebuild_stale
from graph.beliefs import load
from graph.models import Affordance, Belief, Pool
from tests.app.test_learning_api import _objects, _replayed_posterior, _run_outcome
from tests.factories import assert_problem

pytestmark = pytest.mark.dialect


def _assert_replayed(session, name):
    replayed, affordance = _replayed_posterior(session, name)
    stored = load(session, affordance).belief
    for role in stored.pool_names():
        np.testing.assert_allclose(stored.model_weights(role), replayed.model_weights(role),
                                   atol=1e-9, rtol=0)
    return stored


def _outcomes(client, n, affordance="carry"):
    toy = _objects(client, "toy")
    actions = []
    for i in range(n):
        [e] = client.post("/experiments/select", json={
            "environment": "toy", "affordances": [affordance], "strategy": "random",
            "seed": i}).json()
        assert client.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"}).status_code == 200
        done = _run_outcome(client, e, toy)
        assert done.status_code == 200, done.text
        actions.append(done.json()["action_id"])
    return actions


def test_regenerating_keeps_the_pools_and_their_learning_curve(client, session):
    first = client.post("/hypotheses/generate", json={"affordances": ["carry", "stack"]}).json()
    _outcomes(client, 3)
    stacked = _outcomes(client, 2, "stack")
    # A stack begins by carrying the tool: a success is also a carry outcome (a failure
    # that states no reason does not say whether the tool was carried).
    carried = sum(client.get(f"/actions/{a}").json()["success"] for a in stacked)
    again = client.post("/hypotheses/generate", json={"affordances": ["carry", "stack"]})
    assert again.status_code == 200
    assert again.json()["replayed_outcomes"] == {"carry": 3 + carried, "stack": 2}
    before = {(p["affordance"], p["role"]) for p in first["pools"]}
    assert before == {(p["affordance"], p["role"]) for p in again.json()["pools"]}
    carry = [p["event"] for p in client.get("/pools/carry/tool/history").json()]
    assert carry == ["generated"] + ["outcome"] * (3 + carried) + ["generated"]
    stack = [p["event"] for p in client.get("/pools/stack/relation/history").json()]
    assert stack == ["generated", "outcome", "outcome", "generated"]
    _assert_replayed(session, "carry")
    _assert_replayed(session, "stack")


def test_correcting_an_outcome_updates_the_posterior_in_the_same_transaction(client, session):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    [action] = _outcomes(client, 1)
    was = client.get(f"/actions/{action}").json()["success"]
    fixed = client.patch(f"/actions/{action}", json={"success": not was})
    assert fixed.status_code == 200, fixed.text
    assert fixed.json()["success"] is (not was)
    _assert_replayed(session, "carry")
    history = client.get("/pools/carry/tool/history").json()
    assert [p["event"] for p in history][-1] == "corrected"
    # What an experiment tested is not evidence one can move: it says how to correct.
    other = next(o for o in _objects(client, "toy").values()
                 if o["id"] != client.get(f"/actions/{action}").json()["tool_id"])
    body = assert_problem(client.patch(f"/actions/{action}", json={"tool_id": other["id"]}),
                          409, "tool_id")
    assert "success" in body["detail"]
    assert_problem(client.patch(f"/actions/{action}", json={"source": "demonstration"}), 409,
                   "source")
    _assert_replayed(session, "carry")


def test_an_edited_object_changes_future_predictions_only(client, session):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    actions = _outcomes(client, 4)
    stored = _assert_replayed(session, "carry").model_weights("tool").copy()
    tool = client.get(f"/actions/{actions[0]}").json()["tool_id"]
    observed = client.get(f"/objects/{tool}").json()["properties"]
    before = client.post("/predictions", json={"environment": "toy"}).json()
    edited = client.patch(f"/objects/{tool}", json={"properties": {
        "size": "large" if observed["size"] != "large" else "small",
        "weight": "heavy" if observed["weight"] != "heavy" else "light"},
        "overrides": ["size", "weight"]})      # against its attributes
    assert edited.status_code == 200, edited.text
    # Regenerating replays the evidence with the values the object was observed with.
    assert client.post("/hypotheses/generate", json={"affordances": ["carry"]}).status_code == 200
    session.expire_all()
    np.testing.assert_allclose(_assert_replayed(session, "carry").model_weights("tool"), stored,
                               atol=1e-12, rtol=0)
    # ... while the object's predictions follow its new values.
    after = client.post("/predictions", json={"environment": "toy"}).json()

    def certainty(answer):
        carry = next(a for a in answer["affordances"] if a["affordance"] == "carry")
        return next(o["certainty"] for o in carry["objects"] if o["object_id"] == tool)

    assert certainty(after) != certainty(before)


def test_demonstrations_and_actions_recorded_later_are_followed(client, session):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    toy = {o["name"]: o for o in _objects(client, "toy").values()}
    size_before = client.get("/pools").json()
    demo = client.post("/demonstrations", json={
        "affordance": "carry", "actor": "human-teleop", "environment": "toy",
        "tool": "Toy Box"})
    assert demo.status_code == 201, demo.text
    _assert_replayed(session, "carry")
    direct = client.post("/actions", json={
        "affordance_id": demo.json()[0]["affordance_id"] if isinstance(demo.json(), list)
        else demo.json()["affordance_id"],
        "actor_id": client.get("/actors", params={"name": "pr2"}).json()["items"][0]["id"],
        "tool_id": toy["Red Cube"]["id"], "source": "experiment", "success": False})
    assert direct.status_code == 201, direct.text
    stored = _assert_replayed(session, "carry")
    assert client.get("/pools").json() != size_before
    # Deleting the direct action takes its evidence away again.
    assert client.delete(f"/actions/{direct.json()['id']}").status_code == 204
    session.expire_all()
    assert _assert_replayed(session, "carry").single.mistakes.sum() != stored.single.mistakes.sum()


def test_an_outcome_action_cannot_be_deleted_and_says_why(client, session):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    [action] = _outcomes(client, 1)
    body = assert_problem(client.delete(f"/actions/{action}"), 409, "id")
    assert body["references"] == {"experiments": 1}
    _assert_replayed(session, "carry")


def test_the_last_demonstration_of_a_learned_affordance_stays(client, session):
    aff = client.post("/affordances", json={"name": "push", "roles": ["tool"]}).json()
    toy = {o["name"]: o for o in _objects(client, "toy").values()}
    demo = client.post("/demonstrations", json={
        "affordance": "push", "actor": "human-teleop", "environment": "toy",
        "tool": "Red Cube"})
    assert demo.status_code == 201, demo.text
    demo_id = demo.json()[0]["id"] if isinstance(demo.json(), list) else demo.json()["id"]
    assert client.post("/hypotheses/generate", json={"affordances": ["push"]}).status_code == 200
    assert_problem(client.delete(f"/actions/{demo_id}"), 409, "affordance")
    assert client.get(f"/actions/{demo_id}").status_code == 200
    assert aff["name"] == "push" and toy


def test_posteriors_of_an_earlier_release_are_rebuilt_from_the_evidence(client, session):
    client.post("/hypotheses/generate", json={"affordances": ["carry", "stack"]})
    _outcomes(client, 2)
    # What an earlier release stored: pruned float weights, no mistake counts.
    for row in session.scalars(select(Belief)):
        buffer = io.BytesIO()
        np.savez(buffer, weights=np.ones(3))
        row.state = buffer.getvalue()
        row.version += 1  # as a fresh process after the upgrade: nothing cached
    session.commit()
    body = assert_problem(client.post("/predictions", json={"environment": "toy"}), 409)
    assert "akg migrate" in body["detail"]
    assert sorted(rebuild_stale(session=session)) == ["carry", "stack"]
    _assert_replayed(session, "carry")
    carry = session.scalars(select(Affordance).where(Affordance.name == "carry")).one()
    pool = session.scalars(select(Pool).where(Pool.affordance_id == carry.id)).one()
    assert pool.size >= 1
    assert [p["event"] for p in client.get("/pools/carry/tool/history").json()][-1] == "rebuilt"
    assert client.post("/predictions", json={"environment": "toy"}).status_code == 200
