"""Object requests (issue 37, part 3): the ideal object as something a person brings on a
real deployment. The ideal experiment is an open request; an object with the requested
values (any of each category's alternatives) fulfils it, and robots then claim it like
any experiment; an object that does not fit is refused naming the field, changing nothing."""

from __future__ import annotations

import pytest

from tests.factories import assert_problem

#: JSON null and SQL NULL differ by backend: which experiments are requests is read from
#: the ``ideal`` document on both.
pytestmark = pytest.mark.dialect


def _open_request(client) -> dict:
    assert client.post("/hypotheses/generate", json={"affordances": ["carry"]}).status_code == 200
    made = client.post("/experiments/select", json={"environment": "toy", "mode": "ideal"})
    assert made.status_code == 201, made.text
    [experiment] = made.json()
    assert experiment["mode"] == "ideal" and experiment["tool_id"] is None
    return experiment


def _object(client, name, properties) -> int:
    env = next(e for e in client.get("/environments").json()["items"] if e["name"] == "toy")
    made = client.post("/objects", json={"name": name, "environment_id": env["id"],
                                         "properties": properties})
    assert made.status_code == 201, made.text
    return made.json()["id"]


def test_an_ideal_experiment_is_an_open_request_a_fitting_object_fulfils(client):
    experiment = _open_request(client)
    listed = client.get("/object-requests", params={"status": "open"}).json()["items"]
    [request] = [r for r in listed if r["id"] == experiment["id"]]
    tool = request["roles"]["tool"]
    assert request["status"] == "open" and request["affordance"] == "carry"
    assert set(tool["values"]) == set(tool["alternatives"])
    assert all(tool["values"][c] in allowed for c, allowed in tool["alternatives"].items())
    # Colour never matters to carry: any colour fulfils it.
    assert len(tool["alternatives"]["color"]) > 1

    fits = {c: allowed[0] for c, allowed in tool["alternatives"].items()}
    fixed = [c for c, allowed in tool["alternatives"].items() if len(allowed) == 1]
    assert fixed, tool  # something is asked for
    category = fixed[0]
    values = {v["name"] for v in next(
        c for c in client.get("/property-categories").json() if c["name"] == category)["values"]}
    wrong = {**fits, category: sorted(values - {fits[category]})[0]}
    misfit = _object(client, "Not What Was Asked", wrong)
    refused = client.post(f"/object-requests/{experiment['id']}/fulfil", json={"tool_id": misfit})
    assert_problem(refused, 422, "tool_id")
    assert category in refused.json()["detail"]
    assert client.get(f"/object-requests/{experiment['id']}").json()["status"] == "open"

    brought = _object(client, "What Was Asked", fits)
    done = client.post(f"/object-requests/{experiment['id']}/fulfil", json={"tool_id": brought})
    assert done.status_code == 200, done.text
    assert done.json()["status"] == "fulfilled" and done.json()["tool_id"] == brought
    again = client.post(f"/object-requests/{experiment['id']}/fulfil", json={"tool_id": brought})
    assert again.status_code == 200
    assert_problem(client.post(f"/object-requests/{experiment['id']}/fulfil",
                               json={"tool_id": misfit}), 409, "experiment_id")
    assert_problem(client.post(f"/object-requests/{experiment['id']}/fulfil",
                               json={"tool_id": brought, "affected_id": misfit}), 409,
                   "experiment_id")

    # A robot claims it as an experiment on an available object and reports its outcome.
    claimed = client.post("/experiments/next", json={"actor": "pr2", "environment": "toy"})
    assert claimed.status_code == 200 and claimed.json()["id"] == experiment["id"]
    assert claimed.json()["mode"] == "available" and claimed.json()["tool_id"] == brought
    posted = client.post(f"/experiments/{experiment['id']}/outcome",
                         json={"actor": "pr2", "success": True})
    assert posted.status_code == 200, posted.text
    fulfilled = client.get("/object-requests", params={"status": "fulfilled"}).json()["items"]
    assert [r["id"] for r in fulfilled] == [experiment["id"]]


def test_what_is_not_a_request_or_not_its_shape_is_refused(client):
    experiment = _open_request(client)
    plain = client.post("/experiments/select", json={"environment": "toy"}).json()[0]
    assert_problem(client.get(f"/object-requests/{plain['id']}"), 404, "experiment_id")
    listed = {r["id"] for r in client.get("/object-requests").json()["items"]}
    assert experiment["id"] in listed and plain["id"] not in listed
    assert_problem(client.post(f"/object-requests/{plain['id']}/fulfil",
                               json={"tool_id": plain["tool_id"]}), 422, "experiment_id")
    assert_problem(client.post(f"/object-requests/{experiment['id']}/fulfil",
                               json={"tool_id": plain["tool_id"], "affected_id": 1}), 422,
                   "affected_id")
    assert_problem(client.post(f"/object-requests/{experiment['id']}/fulfil",
                               json={"tool_id": 999_999}), 404, "tool_id")
    assert_problem(client.post(f"/object-requests/{experiment['id']}/fulfil", json={}), 422,
                   "tool_id")
    assert_problem(client.get("/object-requests", params={"status": "lost"}), 422, "status")
    assert client.get(f"/object-requests/{experiment['id']}").json()["status"] == "open"
