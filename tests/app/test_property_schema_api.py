"""The property schema over HTTP: list, create, read, update, delete, and their refusals."""

from __future__ import annotations

from tests.factories import assert_problem, counts, created, environment, obj, unique


def test_schema_is_listed_in_order(client):
    schema = client.get("/property-categories").json()
    assert [c["name"] for c in schema] == ["size", "weight", "color", "material", "rigidity",
                                           "concavity", "surface", "shape", "height", "base",
                                           "top"]
    size = schema[0]
    assert size["ordinal"] is True
    assert [v["name"] for v in size["values"]] == ["small", "medium", "large"]
    assert [v["rank"] for v in size["values"]] == [0, 1, 2]


def test_category_round_trip(client):
    body = created(client.post("/property-categories", json={
        "name": "hardness", "ordinal": True, "values": ["soft", "firm", "hard"],
        "description": "Shore scale, coarse", "default_value": "firm"}))
    read = client.get(f"/property-categories/{body['id']}").json()
    assert read == body
    cube = client.get("/objects", params={"name": "Red Cube"}).json()["items"][0]
    assert cube["properties"]["hardness"] == "firm"
    assert [v["name"] for v in read["values"]] == ["soft", "firm", "hard"]

    kept_ids = {v["name"]: v["id"] for v in read["values"]}
    patched = client.patch(f"/property-categories/{body['id']}", json={
        "name": "firmness", "values": ["hard", "firm", "soft", "liquid"]})
    # "firm" is held by every object, so it must stay; the others may go.
    assert patched.status_code == 200, patched.text
    patched = patched.json()
    assert patched["name"] == "firmness"
    assert [v["name"] for v in patched["values"]] == ["hard", "firm", "soft", "liquid"]
    # Kept values keep their ids; only "liquid" is new.
    assert {v["name"]: v["id"] for v in patched["values"] if v["name"] != "liquid"} == kept_ids

    assert_problem(client.patch(f"/property-categories/{body['id']}",
                                json={"values": ["hard", "soft"]}), 409, "values")
    # Deleting is refused while objects hold a value; once none do, it goes.
    assert_problem(client.delete(f"/property-categories/{body['id']}"), 409, "id")


def test_unused_category_can_be_deleted(client, session):
    """On an empty graph (no objects) a category needs no default and deletes cleanly."""
    from graph.models import Action, Object
    session.query(Action).delete()
    session.query(Object).delete()
    session.commit()
    body = created(client.post("/property-categories", json={
        "name": unique("cat"), "values": ["a", "b"]}))
    assert client.delete(f"/property-categories/{body['id']}").status_code == 204
    assert_problem(client.get(f"/property-categories/{body['id']}"), 404, "category_id")
    assert_problem(client.delete(f"/property-categories/{body['id']}"), 404, "category_id")


def test_duplicate_category_name_is_409(client):
    before = counts(client)
    body = assert_problem(client.post("/property-categories", json={
        "name": "size", "values": ["tiny"]}), 409, "name")
    assert "size" in body["detail"]
    assert counts(client) == before


def test_repeated_value_is_422(client):
    assert_problem(client.post("/property-categories", json={
        "name": unique("cat"), "values": ["a", "b", "a"]}), 422, "values.2")


def test_new_category_needs_a_default_when_objects_exist(client):
    before = counts(client)
    assert_problem(client.post("/property-categories", json={
        "name": "elasticity", "values": ["low", "high"]}), 409, "default_value")
    assert_problem(client.post("/property-categories", json={
        "name": "elasticity", "values": ["low", "high"], "default_value": "mid"}),
        422, "default_value")
    assert counts(client) == before

    created(client.post("/property-categories", json={
        "name": "elasticity", "values": ["low", "high"], "default_value": "low"}))
    cube = client.get("/objects", params={"name": "Red Cube"}).json()["items"][0]
    assert cube["properties"]["elasticity"] == "low"


def test_value_in_use_cannot_be_dropped_and_category_in_use_cannot_be_deleted(client):
    size = client.get("/property-categories").json()[0]
    before = counts(client)
    body = assert_problem(client.patch(f"/property-categories/{size['id']}",
                                       json={"values": ["small", "medium"]}), 409, "values")
    assert body["in_use"] == ["large"]
    assert_problem(client.delete(f"/property-categories/{size['id']}"), 409, "id")
    assert counts(client) == before


def test_unused_value_can_be_dropped(client):
    category = created(client.post("/property-categories", json={
        "name": unique("cat"), "values": ["a", "b", "c"], "default_value": "a"}))
    patched = client.patch(f"/property-categories/{category['id']}", json={"values": ["a", "c"]})
    assert patched.status_code == 200
    assert [v["name"] for v in patched.json()["values"]] == ["a", "c"]


def test_patch_null_for_a_required_field_is_422(client):
    size = client.get("/property-categories").json()[0]
    assert_problem(client.patch(f"/property-categories/{size['id']}", json={"name": None}),
                   422, "name")


def test_objects_follow_schema_changes(client):
    """An object created after a new category was added must give a value for it."""
    created(client.post("/property-categories", json={
        "name": "odour", "values": ["none", "strong"], "default_value": "none"}))
    env = environment(client)
    assert_problem(client.post("/objects", json={
        "name": "Cube", "environment_id": env["id"],
        "properties": {"size": "small", "weight": "light", "color": "red",
                       "material": "organic", "rigidity": "hard", "concavity": "none",
                       "surface": "medium", "shape": "cube", "height": "raised"}}), 422,
                   "properties.odour")
    made = obj(client, env["id"], properties={
        "size": "small", "weight": "light", "color": "red", "material": "organic",
        "rigidity": "hard", "concavity": "none", "surface": "medium", "shape": "cube",
        "height": "raised", "odour": "strong"})
    assert made["properties"]["odour"] == "strong"
