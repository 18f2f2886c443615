"""Environments over HTTP."""

from __future__ import annotations

from tests.factories import assert_problem, counts, created, environment, obj


def test_environment_round_trip(client):
    made = created(client.post("/environments", json={"name": "kitchen", "description": "sink"}))
    assert client.get(f"/environments/{made['id']}").json() == made
    patched = client.patch(f"/environments/{made['id']}", json={"description": "sink, stove"})
    assert patched.status_code == 200
    assert patched.json()["description"] == "sink, stove"
    assert patched.json()["name"] == "kitchen"
    listed = client.get("/environments", params={"name": "kitchen"}).json()
    assert listed["total"] == 1 and listed["items"][0] == patched.json()
    assert client.delete(f"/environments/{made['id']}").status_code == 204
    assert_problem(client.get(f"/environments/{made['id']}"), 404, "environment_id")


def test_bundled_environments_are_listed(client):
    page = client.get("/environments").json()
    assert {"toy", "breakfast", "bathroom", "chemistry"} <= {e["name"] for e in page["items"]}


def test_duplicate_environment_is_409(client):
    before = counts(client)
    assert_problem(client.post("/environments", json={"name": "toy"}), 409, "name")
    made = environment(client)
    assert_problem(client.patch(f"/environments/{made['id']}", json={"name": "toy"}), 409, "name")
    assert client.get(f"/environments/{made['id']}").json() == made
    assert counts(client)["/environments"] == before["/environments"] + 1


def test_environment_with_objects_cannot_be_deleted(client):
    made = environment(client)
    obj(client, made["id"])
    before = counts(client)
    body = assert_problem(client.delete(f"/environments/{made['id']}"), 409, "id")
    assert body["references"] == {"objects": 1}
    assert counts(client) == before


def test_environment_paging(client):
    for _ in range(3):
        environment(client)
    total = client.get("/environments").json()["total"]
    first = client.get("/environments", params={"limit": 2}).json()
    rest = client.get("/environments", params={"limit": 50, "offset": 2}).json()
    assert first["total"] == total and len(first["items"]) == 2
    assert len(rest["items"]) == total - 2
    ids = [e["id"] for e in first["items"] + rest["items"]]
    assert ids == sorted(ids) and len(set(ids)) == total
