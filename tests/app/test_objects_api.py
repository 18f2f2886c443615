"""Objects over HTTP: round trips, bulk all-or-nothing, filtering, paging and every refusal."""

from __future__ import annotations

import pytest

from tests.factories import RED_CUBE, assert_problem, counts, created, environment, obj


@pytest.fixture
def env(client):
    return environment(client, description="bench")


def test_object_round_trip(client, env):
    made = obj(client, env["id"], name="Cup",
               attributes={"dimensions_m": [0.05, 0.05, 0.06], "mass_kg": 0.1, "colour_hex": "#fff"})
    # base and top, left out, are derived from the shape (a cube: steady, level)
    assert made["properties"] == {**RED_CUBE, "base": "steady", "top": "level"}
    assert made["environment"] == env["name"]
    assert made["attributes"] == {"dimensions_m": [0.05, 0.05, 0.06], "mass_kg": 0.1,
                                  "colour_hex": "#fff"}
    assert made["overrides"] == []
    assert client.get(f"/objects/{made['id']}").json() == made

    other = environment(client)
    patched = client.patch(f"/objects/{made['id']}", json={
        "name": "Mug", "environment_id": other["id"],
        "properties": {"size": "medium", "concavity": "high"},
        "attributes": {"mass_kg": 0.35}})
    assert patched.status_code == 200, patched.text
    patched = patched.json()
    assert patched["name"] == "Mug" and patched["environment_id"] == other["id"]
    # the new attributes give no dimensions (size and height stay as given) and 0.35 kg:
    # weight is derived again
    assert patched["properties"] == {**RED_CUBE, "size": "medium", "concavity": "high",
                                     "weight": "medium", "base": "steady", "top": "level"}
    assert patched["attributes"] == {"mass_kg": 0.35}
    assert client.get(f"/objects/{made['id']}").json() == patched

    assert client.delete(f"/objects/{made['id']}").status_code == 204
    assert_problem(client.get(f"/objects/{made['id']}"), 404, "object_id")
    assert_problem(client.delete(f"/objects/{made['id']}"), 404, "object_id")


def test_unknown_value_is_422_and_lists_the_allowed_values(client, env):
    before = counts(client)
    body = assert_problem(client.post("/objects", json={
        "name": "X", "environment_id": env["id"], "properties": {**RED_CUBE, "size": "huge"}}),
        422, "properties.size")
    assert body["allowed"] == ["small", "medium", "large"]
    assert "huge" in body["detail"]
    assert counts(client) == before


def test_unknown_category_is_422(client, env):
    body = assert_problem(client.post("/objects", json={
        "name": "X", "environment_id": env["id"], "properties": {**RED_CUBE, "smell": "none"}}),
        422, "properties.smell")
    assert "size" in body["allowed"]


def test_missing_category_is_422(client, env):
    properties = dict(RED_CUBE)
    del properties["shape"]
    body = assert_problem(client.post("/objects", json={
        "name": "X", "environment_id": env["id"], "properties": properties}),
        422, "properties.shape")
    # base and top would follow from the shape; without it they are missing too
    assert body["missing"] == ["shape", "base", "top"]


@pytest.mark.dialect
def test_duplicate_name_in_one_environment_is_409_but_other_environments_may_reuse_it(client, env):
    obj(client, env["id"], name="Cube")
    before = counts(client)
    assert_problem(client.post("/objects", json={
        "name": "Cube", "environment_id": env["id"], "properties": RED_CUBE}), 409, "name")
    assert counts(client) == before
    other = environment(client)
    obj(client, other["id"], name="Cube")


@pytest.mark.dialect
def test_rename_onto_an_existing_name_is_409(client, env):
    obj(client, env["id"], name="A")
    b = obj(client, env["id"], name="B")
    assert_problem(client.patch(f"/objects/{b['id']}", json={"name": "A"}), 409, "name")
    assert client.get(f"/objects/{b['id']}").json()["name"] == "B"


def test_unknown_environment_is_404(client):
    before = counts(client)
    assert_problem(client.post("/objects", json={
        "name": "X", "environment_id": 999999, "properties": RED_CUBE}), 404, "environment_id")
    assert counts(client) == before


def test_patch_with_unknown_value_changes_nothing(client, env):
    made = obj(client, env["id"])
    assert_problem(client.patch(f"/objects/{made['id']}", json={
        "name": "Renamed", "properties": {"weight": "weightless"}}), 422, "properties.weight")
    assert client.get(f"/objects/{made['id']}").json() == made


@pytest.mark.parametrize("attributes, field", [
    ({"dimensions_m": [0.1, 0.1]}, "attributes.dimensions_m"),
    ({"dimensions_m": [0.1, -0.1, 0.1]}, "attributes.dimensions_m.1"),
    ({"mass_kg": 0}, "attributes.mass_kg"),
    ({"mass_kg": "heavy"}, "attributes.mass_kg"),
    ({"note": "a\u0000b"}, "attributes"),
    ({"filled": "yes"}, "attributes.filled"),
    ({"filled": 1}, "attributes.filled"),
])
def test_bad_attributes_are_422(client, env, attributes, field):
    before = counts(client)
    assert_problem(client.post("/objects", json={
        "name": "X", "environment_id": env["id"], "properties": RED_CUBE,
        "attributes": attributes}), 422, field)
    assert counts(client) == before


def test_bulk_creates_all(client, env):
    items = [{"name": f"Item {i}", "environment_id": env["id"], "properties": RED_CUBE}
             for i in range(5)]
    response = client.post("/objects/bulk", json={"items": items})
    made = created(response)
    assert [o["name"] for o in made] == [f"Item {i}" for i in range(5)]
    assert client.get("/objects", params={"environment_id": env["id"]}).json()["total"] == 5


@pytest.mark.parametrize("bad, status, field", [
    ({"properties": {**RED_CUBE, "size": "huge"}}, 422, "items.3.properties.size"),
    ({"properties": {k: v for k, v in RED_CUBE.items() if k != "size"}}, 422,
     "items.3.properties.size"),
    ({"environment_id": 999999}, 404, "items.3.environment_id"),
    ({"name": "Item 0"}, 409, "items.3.name"),
    ({"name": ""}, 422, "items.3.name"),
    ({"colour": "red"}, 422, "items.3.colour"),
])
def test_bulk_with_one_bad_item_writes_nothing(client, env, bad, status, field):
    items = [{"name": f"Item {i}", "environment_id": env["id"], "properties": RED_CUBE}
             for i in range(5)]
    items[3] = {**items[3], **bad}
    before = counts(client)
    assert_problem(client.post("/objects/bulk", json={"items": items}), status, field)
    assert counts(client) == before


@pytest.mark.dialect
def test_bulk_name_taken_by_a_stored_object_writes_nothing(client, env):
    obj(client, env["id"], name="Taken")
    items = [{"name": n, "environment_id": env["id"], "properties": RED_CUBE}
             for n in ("Free 1", "Free 2", "Taken")]
    before = counts(client)
    assert_problem(client.post("/objects/bulk", json={"items": items}), 409, "items.2.name")
    assert counts(client) == before


def test_filter_by_environment_and_property_values(client):
    def names(**params):
        page = client.get("/objects", params={"limit": 1000, **params})
        assert page.status_code == 200, page.text
        return {o["name"] for o in page.json()["items"]}

    toy = names(environment="toy")
    assert len(toy) == 15 and "Red Cube" in toy
    toy_id = client.get("/environments", params={"name": "toy"}).json()["items"][0]["id"]
    assert names(environment_id=toy_id) == toy

    small_light = names(environment="toy", property=["size:small", "weight:light"])
    assert small_light == {"Red Cube", "Blue Cube", "Stacking Cup", "Tennis Ball", "Plush Toy"}
    # Values of one category are OR-ed, categories AND-ed.
    small_or_medium_light = names(environment="toy",
                                  property=["size:small", "size:medium", "weight:light"])
    assert small_or_medium_light == small_light | {"Toy Bowl", "Toy Cone", "Drumstick",
                                                   "Toy Ruler"}
    spheres = names(property=["shape:sphere"])
    assert {"Tennis Ball", "Beach Ball", "Apple"} <= spheres
    assert names(environment="toy", property=["shape:sphere", "size:large"]) == {"Beach Ball"}
    assert names(environment="nowhere") == set()


def test_bad_property_filter_is_422(client):
    body = assert_problem(client.get("/objects", params={"property": "size:huge"}), 422,
                          "property.size")
    assert body["allowed"] == ["small", "medium", "large"]
    assert_problem(client.get("/objects", params={"property": "size"}), 422, "property")


def test_paging(client, env):
    for i in range(7):
        obj(client, env["id"], name=f"P{i}")
    seen = []
    for offset in range(0, 7, 3):
        page = client.get("/objects", params={"environment_id": env["id"], "limit": 3,
                                              "offset": offset}).json()
        assert page["total"] == 7 and page["limit"] == 3 and page["offset"] == offset
        seen += [o["name"] for o in page["items"]]
    assert seen == [f"P{i}" for i in range(7)]
    assert_problem(client.get("/objects", params={"limit": 0}), 422, "limit")
    assert_problem(client.get("/objects", params={"limit": 1001}), 422, "limit")
    assert_problem(client.get("/objects", params={"offset": -1}), 422, "offset")


@pytest.mark.dialect
def test_object_referenced_by_an_action_cannot_be_deleted(client):
    cube = client.get("/objects", params={"name": "Red Cube"}).json()["items"][0]
    before = counts(client)
    body = assert_problem(client.delete(f"/objects/{cube['id']}"), 409, "id")
    assert body["references"]["actions"] > 0
    assert counts(client) == before


def test_base_and_top_follow_the_shape_and_attributes_unless_given(client, env):
    """A client written for the 9-category schema still creates objects: base and top are
    derived from shape, concavity and dimensions (sim/embodiment.py); what it gives is kept,
    and an update of what they follow from derives them again."""
    tube = {**RED_CUBE, "shape": "cylinder", "size": "medium"}
    lying = obj(client, env["id"], name="Tube", properties=tube,
                attributes={"dimensions_m": [0.2, 0.04, 0.04]})
    assert (lying["properties"]["base"], lying["properties"]["top"]) == ("rolls", "uneven")
    standing = obj(client, env["id"], name="Glass", properties=tube,
                   attributes={"dimensions_m": [0.04, 0.04, 0.2]})
    assert (standing["properties"]["base"], standing["properties"]["top"]) == (
        "steady", "level")
    # a value the dimensions contradict is kept only when the client says it overrides them
    assert_problem(client.post("/objects", json={
        "name": "Wheel", "environment_id": env["id"],
        "properties": {**tube, "base": "steady", "top": "level"},
        "attributes": {"dimensions_m": [0.2, 0.04, 0.04]}}), 422, "properties.base")
    given = obj(client, env["id"], name="Wheel",
                properties={**tube, "base": "steady", "top": "level"},
                attributes={"dimensions_m": [0.2, 0.04, 0.04]}, overrides=["base", "top"])
    assert (given["properties"]["base"], given["properties"]["top"]) == ("steady", "level")
    # without dimensions, the shape's value is a default that a given one corrects
    lies = obj(client, env["id"], name="Log", properties={**tube, "base": "rolls"})
    assert lies["properties"]["base"] == "rolls"
    # the tube stood up: it no longer rolls
    moved = client.patch(f"/objects/{lying['id']}", json={
        "attributes": {"dimensions_m": [0.04, 0.04, 0.2]}})
    assert moved.status_code == 200, moved.text
    assert moved.json()["properties"]["base"] == "steady"
    # made a ball, it rolls; an explicit value in the same update wins
    ball = client.patch(f"/objects/{lying['id']}", json={"properties": {"shape": "sphere"}})
    assert ball.json()["properties"]["base"] == "rolls"
    kept = client.patch(f"/objects/{lying['id']}", json={
        "properties": {"shape": "pole", "base": "steady"}})
    assert kept.json()["properties"]["base"] == "steady"
    assert kept.json()["properties"]["top"] == "level"   # a pole standing on its end
    # other edits leave them alone
    renamed = client.patch(f"/objects/{given['id']}", json={"name": "Wheel 2"})
    assert renamed.json()["properties"]["base"] == "steady"
    # a bad explicit value is refused by name
    assert_problem(client.post("/objects", json={
        "name": "Bad", "environment_id": env["id"],
        "properties": {**tube, "base": "wobbly"}}), 422, "properties.base")
