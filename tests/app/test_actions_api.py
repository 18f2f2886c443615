"""Actions over HTTP: round trips, role rules, filters, and refusals that write nothing."""

from __future__ import annotations

import pytest

from tests.factories import actor, assert_problem, counts, created, environment, obj


def _ids(client):
    affordances = {a["name"]: a["id"] for a in client.get("/affordances").json()["items"]}
    toy = {o["name"]: o["id"]
           for o in client.get("/objects", params={"environment": "toy"}).json()["items"]}
    pr2 = client.get("/actors", params={"name": "pr2"}).json()["items"][0]["id"]
    return affordances, toy, pr2


def test_action_round_trip(client):
    affordances, toy, pr2 = _ids(client)
    made = created(client.post("/actions", json={
        "affordance_id": affordances["stack"], "actor_id": pr2,
        "tool_id": toy["Tennis Ball"], "affected_id": toy["Red Cube"],
        "source": "experiment", "success": False,
        "started_at": "2026-12-13T10:00:00+01:00", "ended_at": "2026-12-13T09:01:11Z",
        "effects": {"tool_displacement_m": 0.21, "rolled_off": True},
        "external_id": "exp-1"}))
    assert made["affordance"] == "stack" and made["tool"] == "Tennis Ball"
    assert made["affected"] == "Red Cube" and made["environment"] == "toy"
    assert made["started_at"] == "2026-12-13T09:00:00Z"
    assert made["success"] is False and made["effects"]["rolled_off"] is True
    assert client.get(f"/actions/{made['id']}").json() == made

    patched = client.patch(f"/actions/{made['id']}", json={"success": True, "effects": {}})
    assert patched.status_code == 200, patched.text
    assert patched.json()["success"] is True and patched.json()["effects"] == {}
    assert client.delete(f"/actions/{made['id']}").status_code == 204
    assert_problem(client.get(f"/actions/{made['id']}"), 404, "action_id")


def test_environment_defaults_to_the_tools(client):
    affordances, toy, pr2 = _ids(client)
    made = created(client.post("/actions", json={
        "affordance_id": affordances["carry"], "actor_id": pr2, "tool_id": toy["Red Cube"],
        "source": "experiment"}))
    assert made["environment"] == "toy" and made["success"] is True


@pytest.mark.parametrize("change, status, field", [
    ({"affordance": "stack", "affected": None}, 422, "affected_id"),
    ({"affordance": "carry", "affected": "Red Cube"}, 422, "affected_id"),
    ({"affordance": "insert", "affected": "Tennis Ball", "tool": "Tennis Ball"}, 422,
     "affected_id"),
    ({"source": "dream"}, 422, "source"),
    ({"tool_id": 999999}, 404, "tool_id"),
    ({"actor_id": 999999}, 404, "actor_id"),
    ({"affordance_id": 999999}, 404, "affordance_id"),
    ({"environment": "breakfast"}, 422, "tool_id"),
    ({"ended_at": "2026-12-13T08:00:00Z"}, 422, "ended_at"),
    ({"started_at": "yesterday"}, 422, "started_at"),
    ({"effects": {"x": float("nan")}}, None, None),
    ({"external_id": "toy-demo-01"}, 409, "external_id"),
    ({"success": "maybe"}, 422, "success"),
])
def test_bad_actions_are_refused_and_write_nothing(client, change, status, field):
    affordances, toy, pr2 = _ids(client)
    envs = {e["name"]: e["id"] for e in client.get("/environments").json()["items"]}
    body = {"affordance_id": affordances["insert"], "actor_id": pr2, "tool_id": toy["Red Cube"],
            "affected_id": toy["Stacking Cup"], "source": "experiment",
            "started_at": "2026-12-13T09:00:00Z"}
    change = dict(change)
    if "affordance" in change:
        body["affordance_id"] = affordances[change.pop("affordance")]
    if "tool" in change:
        body["tool_id"] = toy[change.pop("tool")]
    if "affected" in change:
        name = change.pop("affected")
        body["affected_id"] = toy[name] if name else None
    if "environment" in change:
        body["environment_id"] = envs[change.pop("environment")]
    body.update(change)
    before = counts(client)
    if status is None:
        # NaN is not JSON; a client library that sends it anyway must still get a 4xx.
        import json
        response = client.post("/actions", content=json.dumps(body),
                               headers={"content-type": "application/json"})
        assert_problem(response, 422, "effects")
    else:
        assert_problem(client.post("/actions", json=body), status, field)
    assert counts(client) == before


def test_patch_is_checked_as_a_whole(client):
    affordances, toy, pr2 = _ids(client)
    made = created(client.post("/actions", json={
        "affordance_id": affordances["insert"], "actor_id": pr2, "tool_id": toy["Red Cube"],
        "affected_id": toy["Stacking Cup"], "source": "experiment"}))
    assert_problem(client.patch(f"/actions/{made['id']}", json={"affected_id": None}),
                   422, "affected_id")
    assert_problem(client.patch(f"/actions/{made['id']}", json={"source": None}), 422, "source")
    assert_problem(client.patch(f"/actions/{made['id']}",
                                json={"external_id": "toy-demo-02"}), 409, "external_id")
    carried = client.patch(f"/actions/{made['id']}", json={
        "affordance_id": affordances["carry"], "affected_id": None})
    assert carried.status_code == 200, carried.text
    assert carried.json()["affected"] is None and carried.json()["affordance"] == "carry"


def test_filters(client):
    affordances, toy, pr2 = _ids(client)
    demos = client.get("/actions", params={"source": "demonstration", "limit": 1000}).json()
    assert demos["total"] == 27
    by_affordance = {}
    for name, affordance_id in affordances.items():
        page = client.get("/actions", params={"affordance_id": affordance_id}).json()
        assert {a["affordance"] for a in page["items"]} <= {name}
        by_affordance[name] = page["total"]
    assert all(by_affordance[name] > 0 for name in ("carry", "place", "stack", "insert"))

    created(client.post("/actions", json={
        "affordance_id": affordances["carry"], "actor_id": pr2, "tool_id": toy["Metal Block"],
        "source": "experiment", "success": False}))
    failed = client.get("/actions", params={"success": False}).json()
    assert failed["total"] == 1 and failed["items"][0]["tool"] == "Metal Block"
    by_actor = client.get("/actions", params={"actor_id": pr2}).json()
    assert by_actor["total"] == 1
    mixed = client.get("/actions", params={"source": "experiment", "success": True}).json()
    assert mixed["total"] == 0
    with_cube = client.get("/actions", params={"object_id": toy["Red Cube"],
                                               "limit": 1000}).json()["items"]
    assert with_cube and all(toy["Red Cube"] in (a["tool_id"], a["affected_id"])
                             for a in with_cube)
    assert_problem(client.get("/actions", params={"success": "perhaps"}), 422, "success")
    assert_problem(client.get("/actions", params={"source": "dream"}), 422, "source")


def test_action_in_a_new_environment(client):
    env = environment(client)
    a, b = obj(client, env["id"]), obj(client, env["id"])
    person = actor(client, "human", embodiment="human-hand")
    stack = client.get("/affordances", params={"name": "stack"}).json()["items"][0]["id"]
    made = created(client.post("/actions", json={
        "affordance_id": stack, "actor_id": person["id"], "tool_id": a["id"],
        "affected_id": b["id"], "source": "demonstration"}))
    assert made["environment_id"] == env["id"]
    assert client.get("/actions", params={"environment_id": env["id"]}).json()["total"] == 1
