"""Values relative to the PR2's embodiment follow the attributes they are derived from
(sim/embodiment.py): left out, they are derived; given against the attributes, they are
refused by name with the derived value and the rule, unless the client overrides them;
and every way into the store (create, update, bulk, environment files, ad-hoc
predictions) holds to it."""

from __future__ import annotations

import json

import pytest

from app.config import PROJECT_ROOT
from app.services.bundled_data import BundledDataError, load_bundled_data
from tests.factories import RED_CUBE, assert_problem, counts, environment, obj


#: A 0.9 kg jar 8 cm wide, described as a person might: "large" and "heavy".
JAR = {"dimensions_m": [0.08, 0.08, 0.16], "mass_kg": 0.9}
AS_A_PERSON_WRITES = {**RED_CUBE, "shape": "cylinder", "size": "large", "weight": "heavy"}


@pytest.fixture
def env(client):
    return environment(client)


def _without(properties, *names):
    return {c: v for c, v in properties.items() if c not in names}


def test_a_value_that_contradicts_the_attributes_is_refused_naming_both(client, env):
    before = counts(client)
    body = assert_problem(client.post("/objects", json={
        "name": "Jar", "environment_id": env["id"], "properties": AS_A_PERSON_WRITES,
        "attributes": JAR}), 422, "properties.size")
    assert body["type"] == "urn:akg:problem:value-contradicts-attributes"
    assert (body["value"], body["derived"]) == ("large", "medium")
    assert "0.085" in body["rule"] and "overrides" in body["detail"]
    # the size made right, the weight is next: 0.9 kg is within the 1.8 kg payload
    body = assert_problem(client.post("/objects", json={
        "name": "Jar", "environment_id": env["id"],
        "properties": {**AS_A_PERSON_WRITES, "size": "medium"}, "attributes": JAR}),
        422, "properties.weight")
    assert (body["value"], body["derived"]) == ("heavy", "medium") and "1.8" in body["rule"]
    assert counts(client) == before


def test_values_left_out_are_derived_and_overrides_are_kept_through_changes(client, env):
    derived = obj(client, env["id"], name="Jar", attributes=JAR,
                  properties=_without(AS_A_PERSON_WRITES, "size", "weight", "height"))
    assert {c: derived["properties"][c] for c in ("size", "weight", "height", "base", "top")} \
        == {"size": "medium", "weight": "medium", "height": "raised", "base": "steady",
            "top": "level"}
    # a slippery jar the PR2 cannot hold: the client says its "large" overrides the rule
    kept = obj(client, env["id"], name="Oily Jar", attributes=JAR,
               properties={**AS_A_PERSON_WRITES, "weight": "medium"}, overrides=["size"])
    assert kept["properties"]["size"] == "large" and kept["overrides"] == ["size"]
    # new attributes: the weight follows them, the overridden size stays
    moved = client.patch(f"/objects/{kept['id']}", json={
        "attributes": {**JAR, "mass_kg": 2.4}})
    assert moved.status_code == 200, moved.text
    assert (moved.json()["properties"]["size"], moved.json()["properties"]["weight"]) == (
        "large", "heavy")
    assert moved.json()["overrides"] == ["size"]
    # an update that gives a contradicting value is refused and changes nothing
    stored = client.get(f"/objects/{kept['id']}").json()
    assert_problem(client.patch(f"/objects/{kept['id']}", json={
        "properties": {"weight": "light"}}), 422, "properties.weight")
    assert client.get(f"/objects/{kept['id']}").json() == stored
    # clearing the overrides, with the derived value given back, is accepted
    cleared = client.patch(f"/objects/{kept['id']}", json={
        "properties": {"size": "medium"}, "overrides": []})
    assert cleared.status_code == 200, cleared.text
    assert cleared.json()["overrides"] == []
    # ... and clearing them while the value still contradicts is refused
    assert_problem(client.patch(f"/objects/{derived['id']}", json={
        "properties": {"size": "large"}, "overrides": []}), 422, "properties.size")


def test_overrides_must_name_a_derived_category_the_object_gives(client, env):
    before = counts(client)
    assert_problem(client.post("/objects", json={
        "name": "X", "environment_id": env["id"], "properties": RED_CUBE,
        "overrides": ["color"]}), 422, "overrides.0")
    assert_problem(client.post("/objects", json={
        "name": "X", "environment_id": env["id"],
        "properties": _without(RED_CUBE, "size"), "attributes": JAR,
        "overrides": ["size"]}), 422, "overrides.0")
    assert counts(client) == before


def test_a_bulk_write_with_one_contradiction_writes_nothing(client, env):
    before = counts(client)
    good = {"name": "Cube", "environment_id": env["id"], "properties": RED_CUBE,
            "attributes": {"dimensions_m": [0.05, 0.05, 0.05], "mass_kg": 0.06}}
    bad = {"name": "Jar", "environment_id": env["id"],
           "properties": {**AS_A_PERSON_WRITES, "size": "medium"}, "attributes": JAR}
    assert_problem(client.post("/objects/bulk", json={"items": [good, bad]}), 422,
                   "items.1.properties.weight")
    assert counts(client) == before


def test_ad_hoc_predictions_check_and_derive_from_attributes(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    assert_problem(client.post("/predictions", json={"objects": [
        {"name": "Cube", "properties": RED_CUBE},
        {"name": "Jar", "properties": AS_A_PERSON_WRITES, "attributes": JAR}]}),
        422, "objects.1.properties.size")

    def answer(objects):
        response = client.post("/predictions", json={"objects": objects})
        assert response.status_code == 200, response.text
        return response.json()["affordances"][0]["objects"][0]

    given = answer([{"name": "Jar", "properties": {**AS_A_PERSON_WRITES, "size": "medium",
                                                   "weight": "medium"}}])
    derived = answer([{"name": "Jar", "attributes": JAR,
                       "properties": _without(AS_A_PERSON_WRITES, "size", "weight")}])
    assert derived["certainty"] == given["certainty"]
    kept = answer([{"name": "Jar", "attributes": JAR, "overrides": ["size", "weight"],
                    "properties": AS_A_PERSON_WRITES}])
    assert kept["certainty"] != given["certainty"]


def test_an_environment_file_with_a_contradiction_is_refused_by_object_and_value(
        session, tmp_path):
    data = tmp_path / "data"
    for name in ("property_schema.json", "affordances.json", "actors.json"):
        (data / name).parent.mkdir(parents=True, exist_ok=True)
        (data / name).write_text((PROJECT_ROOT / "data" / name).read_text())
    room = {"name": "pantry", "objects": [
        {"name": "Cube", "properties": {**RED_CUBE, "base": "steady", "top": "level"},
         "attributes": {"dimensions_m": [0.05, 0.05, 0.05], "mass_kg": 0.06}},
        {"name": "Jar", "properties": {**AS_A_PERSON_WRITES, "base": "steady",
                                       "top": "level"}, "attributes": JAR}]}
    (data / "environments").mkdir()
    (data / "environments" / "pantry.json").write_text(json.dumps(room))
    with pytest.raises(BundledDataError, match=r"pantry\.json: objects\.1\.properties\.size: "
                                               r"size 'large' contradicts"):
        load_bundled_data(session=session, data_dir=data)
    room["objects"][1]["overrides"] = ["size", "weight"]
    (data / "environments" / "pantry.json").write_text(json.dumps(room))
    report = load_bundled_data(session=session, data_dir=data)
    assert report["objects"]["created"] == 2


def test_the_schema_says_each_derived_categorys_rule_with_its_thresholds(client):
    rules = {c["name"]: c["derived_from_attributes"]
             for c in client.get("/property-categories").json()}
    assert rules["color"] is None
    for name, thresholds in {"size": ("0.08", "0.085", "dimensions_m"),
                             "weight": ("0.15", "1.8", "mass_kg"),
                             "height": ("0.022", "dimensions_m"),
                             "base": ("rolls", "shape"), "top": ("level", "shape")}.items():
        assert all(t in rules[name] for t in thresholds), (name, rules[name])
