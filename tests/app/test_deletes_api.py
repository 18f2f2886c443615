"""Deletes say what they do: a node still used by an experiment, a claim, a run or an
outcome is refused with 409 and ``references`` (never the "retry" of a lost race), and an
object's ground-truth labels go only when asked, with a report."""

from __future__ import annotations

import pytest

from sqlalchemy import func, select

from graph.models import GroundTruth
from tests.factories import assert_problem, counts

pytestmark = pytest.mark.dialect


def _toy(client):
    page = client.get("/objects", params={"environment": "toy", "limit": 100}).json()["items"]
    return {o["name"]: o for o in page}


def _claimed(client, actor="pr2"):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    [e] = client.post("/experiments/select", json={"environment": "toy"}).json()
    assert client.post(f"/experiments/{e['id']}/claim", json={"actor": actor}).status_code == 200
    return e


def test_an_object_a_proposed_experiment_uses_is_refused_with_references(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    [e] = client.post("/experiments/select", json={"environment": "toy"}).json()
    before = counts(client)
    body = assert_problem(client.delete(f"/objects/{e['tool_id']}"), 409, "id")
    assert body["references"]["experiments"] == 1
    assert "retry" not in body["detail"]
    assert counts(client) == before


def test_an_actor_holding_a_claim_is_refused_with_references(client):
    robot = client.post("/actors", json={"name": "claimer", "kind": "robot"}).json()
    _claimed(client, "claimer")
    body = assert_problem(client.delete(f"/actors/{robot['id']}"), 409, "id")
    assert body["references"] == {"experiments": 1}


def test_an_outcomes_action_is_refused_with_references(client):
    e = _claimed(client)
    done = client.post(f"/experiments/{e['id']}/outcome", json={"actor": "pr2", "success": True})
    body = assert_problem(client.delete(f"/actions/{done.json()['action_id']}"), 409, "id")
    assert body["references"] == {"experiments": 1}


def test_an_affordance_and_an_environment_experiments_use_are_refused(client):
    aff = client.post("/affordances", json={"name": "lift", "roles": ["tool"]}).json()
    env = client.post("/environments", json={"name": "empty-lab"}).json()
    assert client.delete(f"/affordances/{aff['id']}").status_code == 204
    assert client.delete(f"/environments/{env['id']}").status_code == 204
    client.post("/runs", json={"environment": "toy"})
    toy = client.get("/environments", params={"name": "toy"}).json()["items"][0]
    body = assert_problem(client.delete(f"/environments/{toy['id']}"), 409, "id")
    assert body["references"]["runs"] == 1


def test_an_objects_ground_truth_goes_only_when_asked(client, session):
    # A breakfast object: calibrated labels, no demonstrations.
    cube = client.get("/objects", params={"environment": "breakfast", "limit": 1}).json()["items"][0]

    def labels():
        return session.scalar(select(func.count()).select_from(GroundTruth).where(
            (GroundTruth.tool_id == cube["id"]) | (GroundTruth.affected_id == cube["id"])))

    held = labels()
    assert held > 0
    body = assert_problem(client.delete(f"/objects/{cube['id']}"), 409, "id")
    assert body["references"] == {"ground_truth": held}
    assert labels() == held
    gone = client.delete(f"/objects/{cube['id']}", params={"cascade": "true"})
    assert gone.status_code == 200, gone.text
    assert gone.json() == {"deleted": {"object": cube["id"], "ground_truth": held}}
    assert labels() == 0
    assert client.get(f"/objects/{cube['id']}").status_code == 404
