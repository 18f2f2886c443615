"""Names over HTTP: stored in NFC as given, unique and found regardless of case and
normalisation (``toy`` = ``TOY``, ``Café`` = ``Cafe`` + combining acute)."""

from __future__ import annotations

import pytest

from tests.factories import RED_CUBE, assert_problem, counts, created, environment, obj, unique

pytestmark = pytest.mark.dialect

COMBINING_ACUTE = "\u0301"


def _one(client, path: str, **params) -> dict:
    page = client.get(path, params=params).json()
    assert page["total"] == 1, page
    return page["items"][0]


def _duplicate(response, existing_id: int, field: str = "name") -> dict:
    body = assert_problem(response, 409, field)
    assert body["existing_id"] == existing_id
    return body


# --- environments, affordances, actors, property categories: unique globally --------------

NODES = {
    "/environments": {},
    "/affordances": {"roles": ["tool"]},
    "/actors": {"kind": "robot"},
}


@pytest.mark.parametrize("path", NODES)
def test_a_name_in_another_case_is_a_duplicate(client, path):
    name = unique("Kitchen")
    made = created(client.post(path, json={"name": name, **NODES[path]}))
    before = counts(client)
    for other in (name.upper(), name.lower(), f"  {name.swapcase()} "):
        body = _duplicate(client.post(path, json={"name": other, **NODES[path]}), made["id"])
        assert repr(name) in body["detail"]
    assert counts(client) == before


@pytest.mark.parametrize("path", NODES)
def test_a_name_is_stored_in_nfc_and_its_other_forms_are_duplicates(client, path):
    decomposed = unique("Cafe" + COMBINING_ACUTE)
    composed = decomposed.replace("e" + COMBINING_ACUTE, "\u00e9")
    made = created(client.post(path, json={"name": decomposed, **NODES[path]}))
    assert made["name"] == composed  # NFC, and its capital C kept
    before = counts(client)
    for other in (decomposed, composed, composed.upper(), decomposed.upper()):
        _duplicate(client.post(path, json={"name": other, **NODES[path]}), made["id"])
    assert counts(client) == before
    for other in (decomposed, composed.upper()):
        assert _one(client, path, name=other)["id"] == made["id"]


@pytest.mark.parametrize("path", NODES)
def test_renaming_to_another_case_of_its_own_name_is_allowed(client, path):
    name = unique("pantry")
    made = created(client.post(path, json={"name": name, **NODES[path]}))
    other = created(client.post(path, json={"name": unique("cellar"), **NODES[path]}))
    renamed = client.patch(f"{path}/{made['id']}", json={"name": name.title()})
    assert renamed.status_code == 200, renamed.text
    assert renamed.json()["name"] == name.title()
    _duplicate(client.patch(f"{path}/{other['id']}", json={"name": name.upper()}), made["id"])
    assert client.get(f"{path}/{other['id']}").json()["name"] == other["name"]


def test_bundled_names_in_another_case_are_taken_and_found(client):
    toy = _one(client, "/environments", name="toy")
    carry = _one(client, "/affordances", name="carry")
    pr2 = _one(client, "/actors", name="pr2")
    before = counts(client)
    _duplicate(client.post("/environments", json={"name": "TOY"}), toy["id"])
    _duplicate(client.post("/affordances", json={"name": "Carry", "roles": ["tool"]}),
               carry["id"])
    _duplicate(client.post("/actors", json={"name": "PR2", "kind": "robot"}), pr2["id"])
    assert counts(client) == before
    assert _one(client, "/environments", name="Toy") == toy
    assert _one(client, "/affordances", name="CARRY") == carry
    assert _one(client, "/actors", name="Pr2", kind="robot") == pr2


def test_property_category_names_are_unique_in_any_case(client):
    size = next(c for c in client.get("/property-categories").json() if c["name"] == "size")
    before = counts(client)
    body = {"name": "SIZE", "values": ["a", "b"], "default_value": "a"}
    _duplicate(client.post("/property-categories", json=body), size["id"])
    decomposed = {"name": "Gro" + COMBINING_ACUTE + "sse", "values": ["kle" + COMBINING_ACUTE],
                  "default_value": "kle" + COMBINING_ACUTE}
    made = created(client.post("/property-categories", json=decomposed))
    assert made["name"] == "Gr\u00f3sse" and made["values"][0]["name"] == "kl\u00e9"
    _duplicate(client.post("/property-categories",
                           json={**decomposed, "name": "GR\u00d3SSE"}), made["id"])
    renamed = client.patch(f"/property-categories/{made['id']}", json={"name": "gr\u00f3sse"})
    assert renamed.status_code == 200 and renamed.json()["name"] == "gr\u00f3sse"
    _duplicate(client.patch(f"/property-categories/{made['id']}", json={"name": "Size"}),
               size["id"])
    assert counts(client)["categories"] == before["categories"] + 1


# --- objects: unique within their environment --------------------------------------------

def test_object_names_are_unique_in_any_case_within_an_environment(client):
    home, away = environment(client), environment(client)
    mug = obj(client, home["id"], name="Mug")
    before = counts(client)
    for other in ("MUG", "mug", " mUg "):
        _duplicate(client.post("/objects", json={
            "name": other, "environment_id": home["id"], "properties": RED_CUBE}), mug["id"])
    assert counts(client) == before
    # The same name in another environment is another object.
    other_mug = obj(client, away["id"], name="mug")
    assert other_mug["name"] == "mug"
    # Moving it next to "Mug" would make two; renaming "Mug" to "MUG" keeps one.
    _duplicate(client.patch(f"/objects/{other_mug['id']}",
                            json={"environment_id": home["id"]}), mug["id"])
    renamed = client.patch(f"/objects/{mug['id']}", json={"name": "MUG"})
    assert renamed.status_code == 200 and renamed.json()["name"] == "MUG"


def test_object_names_are_stored_in_nfc(client):
    home = environment(client)
    made = obj(client, home["id"], name="Cre" + COMBINING_ACUTE + "me Jar")
    assert made["name"] == "Cr\u00e9me Jar"
    _duplicate(client.post("/objects", json={
        "name": "CR\u00c9ME JAR", "environment_id": home["id"], "properties": RED_CUBE}),
        made["id"])


def test_objects_are_found_by_names_in_another_case(client):
    toy = _one(client, "/environments", name="toy")
    by_name = client.get("/objects", params={"environment": "toy", "limit": 100}).json()
    for other in ("TOY", "Toy"):
        assert client.get("/objects", params={"environment": other, "limit": 100}).json() \
            == by_name
    red = _one(client, "/objects", environment="TOY", name="RED CUBE")
    assert red["name"] == "Red Cube" and red["environment_id"] == toy["id"]
    assert _one(client, "/objects", environment_id=toy["id"], name="red cube") == red


def test_bulk_items_differing_only_in_case_are_refused(client):
    home = environment(client)
    obj(client, home["id"], name="Bowl")
    before = counts(client)
    items = [{"name": name, "environment_id": home["id"], "properties": RED_CUBE}
             for name in ("Cup", "CUP")]
    body = assert_problem(client.post("/objects/bulk", json={"items": items}), 409,
                          "items.1.name")
    assert "'Cup'" in body["detail"] and "'CUP'" in body["detail"]
    decomposed = [{"name": name, "environment_id": home["id"], "properties": RED_CUBE}
                  for name in ("Cafe\u0301 Cup", "CAF\u00c9 CUP")]
    assert_problem(client.post("/objects/bulk", json={"items": decomposed}), 409,
                   "items.1.name")
    taken = [{"name": "Plate", "environment_id": home["id"], "properties": RED_CUBE},
             {"name": "bowl", "environment_id": home["id"], "properties": RED_CUBE}]
    assert_problem(client.post("/objects/bulk", json={"items": taken}), 409, "items.1.name")
    assert counts(client) == before


# --- lookups by name in bodies --------------------------------------------------------------

def test_ground_truth_names_its_environment_and_objects_in_any_case(client):
    labels = client.get("/ground-truth", params={"environment": "toy"}).json()
    assert labels and client.get("/ground-truth", params={"environment": "TOY"}).json() == labels
    first = next(label for label in labels if label["affected"] is None)
    stored = client.put("/ground-truth", json={"environment": "Toy", "source": first["source"],
                                               "labels": [{
        "affordance": first["affordance"].upper(), "tool": first["tool"].upper(),
        "label": not first["label"], "rate": first["rate"]}]})
    assert stored.status_code == 200, stored.text
    again = client.get("/ground-truth", params={"environment": "toy"}).json()
    assert len(again) == len(labels)
    assert [label for label in again if label["tool"] == first["tool"]
            and label["affordance"] == first["affordance"] and label["affected"] is None] \
        == [{**first, "label": not first["label"]}]
