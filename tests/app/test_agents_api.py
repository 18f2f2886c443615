"""Affordances and actors over HTTP."""

from __future__ import annotations

import pytest

from tests.factories import actor, affordance, assert_problem, counts, created, unique


def test_bundled_affordances_have_the_papers_roles(client):
    roles = {a["name"]: a["roles"] for a in client.get("/affordances").json()["items"]}
    assert roles == {"carry": ["tool"], "place": ["tool"], "stack": ["tool", "affected"],
                     "insert": ["tool", "affected"]}


def test_affordance_round_trip(client):
    made = affordance(client, ["tool", "affected"], description="pour from tool into affected")
    assert client.get(f"/affordances/{made['id']}").json() == made
    patched = client.patch(f"/affordances/{made['id']}", json={"roles": ["tool"], "name": "push"})
    assert patched.status_code == 200
    assert patched.json()["roles"] == ["tool"] and patched.json()["name"] == "push"
    assert client.get("/affordances", params={"name": "push"}).json()["items"] == [patched.json()]
    assert client.delete(f"/affordances/{made['id']}").status_code == 204
    assert_problem(client.get(f"/affordances/{made['id']}"), 404, "affordance_id")


@pytest.mark.parametrize("roles, field", [
    (["affected"], "roles"),
    (["affected", "tool"], "roles"),
    (["tool", "tool"], "roles"),
    ([], "roles"),
    (["tool", "handle"], "roles.1"),
])
def test_bad_roles_are_422(client, roles, field):
    before = counts(client)
    assert_problem(client.post("/affordances", json={"name": unique("a"), "roles": roles}),
                   422, field)
    assert counts(client) == before


def test_duplicate_affordance_is_409(client):
    assert_problem(client.post("/affordances", json={"name": "carry", "roles": ["tool"]}),
                   409, "name")


def test_roles_of_an_affordance_with_actions_are_fixed(client):
    stack = client.get("/affordances", params={"name": "stack"}).json()["items"][0]
    assert_problem(client.patch(f"/affordances/{stack['id']}", json={"roles": ["tool"]}),
                   409, "roles")
    assert_problem(client.delete(f"/affordances/{stack['id']}"), 409, "id")
    assert client.get(f"/affordances/{stack['id']}").json() == stack


def test_actor_round_trip_and_filters(client):
    made = actor(client, "robot", embodiment="pr2-left-arm")
    assert client.get(f"/actors/{made['id']}").json() == made
    patched = client.patch(f"/actors/{made['id']}", json={"embodiment": "pr2-both-arms"})
    assert patched.json()["embodiment"] == "pr2-both-arms"
    humans = client.get("/actors", params={"kind": "human"}).json()["items"]
    assert {a["kind"] for a in humans} == {"human"}
    assert "human-teleop" in {a["name"] for a in humans}
    assert client.delete(f"/actors/{made['id']}").status_code == 204
    assert_problem(client.get(f"/actors/{made['id']}"), 404, "actor_id")


def test_bad_actor_kind_is_422(client):
    body = assert_problem(client.post("/actors", json={"name": unique("x"), "kind": "cat"}),
                          422, "kind")
    assert "human" in body["errors"][0]["message"]
    assert_problem(client.get("/actors", params={"kind": "cat"}), 422, "kind")


def test_duplicate_actor_is_409_and_actor_with_actions_cannot_be_deleted(client):
    assert_problem(client.post("/actors", json={"name": "pr2", "kind": "robot"}), 409, "name")
    teleop = client.get("/actors", params={"name": "human-teleop"}).json()["items"][0]
    assert_problem(client.delete(f"/actors/{teleop['id']}"), 409, "id")
    created(client.post("/actors", json={"name": unique("pr2"), "kind": "robot"}))
