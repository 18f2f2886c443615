"""The bundled data: the paper's schema and Fig. 6(e) objects, consistent physical attributes,
and an idempotent load."""

from __future__ import annotations

import json
from collections import Counter

import pytest
from sqlalchemy import func, select
from sqlalchemy.orm import sessionmaker

from app.migrate import upgrade
from app.services.bundled_data import BundledDataError, load_bundled_data
from graph.models import Action, Actor, Affordance, Environment, HasValue, Object, PropertyCategory, PropertyValue
from graph.repositories.objects import create_object, properties_of
from graph.repositories.property_schema import load_schema_index
from tests.backends import BACKENDS, fresh_database
from tests.conftest import DATA_DIR

FIG_6E = {
    ("toy", "Red Cube"): ["small", "light", "red", "organic", "hard", "none", "medium", "cube"],
    ("breakfast", "Honey Wheat"): ["large", "medium", "yellow", "organic", "medium", "none",
                                   "medium", "cylinder"],
    ("bathroom", "Soap Dish"): ["medium", "medium", "orange", "organic", "hard", "medium",
                                "medium", "cube"],
    ("chemistry", "Pipette"): ["medium", "medium", "white", "plastic", "hard", "none", "smooth",
                               "pole"],
}
#: The paper's 8 categories, then akg's three extensions (data/README.md).
PAPER = ["size", "weight", "color", "material", "rigidity", "concavity", "surface", "shape"]
EXTENSIONS = ["height", "base", "top"]
CATEGORIES = [*PAPER, *EXTENSIONS]


def _environments():
    return {p.stem: json.loads(p.read_text()) for p in (DATA_DIR / "environments").glob("*.json")}


def _counts(session) -> dict[str, int]:
    return {model.__tablename__: session.scalar(select(func.count()).select_from(model))
            for model in (PropertyCategory, PropertyValue, Environment, Object, HasValue,
                          Affordance, Actor, Action)}


def test_schema_is_the_papers_8_categories_and_52_values_and_three_extensions(client):
    schema = client.get("/property-categories").json()
    assert [c["name"] for c in schema] == CATEGORIES
    paper = [c for c in schema if c["name"] in PAPER]
    assert sum(len(c["values"]) for c in paper) == 52
    assert 2 ** 52 == pytest.approx(4.5e15, rel=0.01)  # the paper's power-set size
    # akg's documented extensions: height (flat or raised), base (rolls or steady) and top
    # (uneven or level); base and top are nominal, so pairs gain no relation on them
    assert [c["name"] for c in schema][8:] == EXTENSIONS
    assert sum(len(c["values"]) for c in schema) == 58
    ordinal = {c["name"] for c in schema if c["ordinal"]}
    assert ordinal == {"size", "weight", "rigidity", "concavity", "surface", "height"}
    by_name = {c["name"]: [v["name"] for v in c["values"]] for c in schema}
    assert by_name["base"] == ["rolls", "steady"] and by_name["top"] == ["uneven", "level"]
    assert by_name["size"] == ["small", "medium", "large"]
    assert by_name["weight"] == ["light", "medium", "heavy"]


def test_fig_6e_objects_have_exactly_the_papers_values(client):
    for (environment, name), values in FIG_6E.items():
        page = client.get("/objects", params={"environment": environment, "name": name}).json()
        assert page["total"] == 1, (environment, name)
        properties = page["items"][0]["properties"]
        assert {c: properties[c] for c in PAPER} == dict(zip(PAPER, values))
        assert properties["height"] == "raised"


def test_environments_and_their_sizes(client):
    sizes = {name: client.get("/objects", params={"environment": name}).json()["total"]
             for name in ("toy", "breakfast", "bathroom", "chemistry")}
    assert sizes["toy"] == 15   # at most 15 toys (the added ones justified in data/README.md)
    assert all(sizes[name] >= 10 for name in ("breakfast", "bathroom", "chemistry")), sizes
    breakfast = {o["name"] for o in
                 client.get("/objects", params={"environment": "breakfast"}).json()["items"]}
    assert {"Cereal Box", "Bread", "Marmalade Glass", "Apple", "Honey", "Orange Juice Bottle",
            "Coffee Cup", "Tray"} <= breakfast


def test_toy_objects_cover_the_property_variations():
    """The toys vary every ordinal category over all or all but one of its values."""
    toy = _environments()["toy"]["objects"]
    seen = {c: {o["properties"][c] for o in toy} for c in CATEGORIES}
    assert seen["size"] == {"small", "medium", "large"}
    assert seen["weight"] == {"light", "medium", "heavy"}
    assert seen["rigidity"] == {"soft", "medium", "hard"}
    assert seen["surface"] == {"smooth", "medium", "rough"}
    assert seen["concavity"] == {"none", "low", "medium", "high"}
    assert seen["height"] == {"flat", "raised"}
    assert seen["base"] == {"rolls", "steady"} and seen["top"] == {"uneven", "level"}
    assert {"cube", "cuboid", "cylinder", "sphere", "cone", "pole", "disc", "irregular"} <= \
        seen["shape"]
    assert len(seen["shape"]) >= 4 and len(seen["color"]) >= 6 and len(seen["material"]) >= 4


@pytest.mark.parametrize("environment", ["toy", "breakfast", "bathroom", "chemistry"])
def test_physical_attributes_agree_with_the_qualitative_values(environment):
    """size and weight follow from the attributes relative to the PR2 (sim/embodiment.py):
    what the hand makes of the object and the arm's payload; base and top from the shape
    and the pose the simulator builds."""
    from sim.embodiment import base_of, height_of, size_of, top_of, weight_of

    for obj in _environments()[environment]["objects"]:
        dims, mass = obj["attributes"]["dimensions_m"], obj["attributes"]["mass_kg"]
        assert len(dims) == 3 and all(d > 0 for d in dims)
        values = obj["properties"]
        assert values["size"] == size_of(dims, values["concavity"]), (obj["name"], dims)
        assert values["weight"] == weight_of(mass), (obj["name"], mass)
        assert values["height"] == height_of(dims), (obj["name"], dims)
        geometry = (values["shape"], values["concavity"], dims)
        assert values["base"] == base_of(*geometry), (obj["name"], geometry)
        assert values["top"] == top_of(*geometry), (obj["name"], geometry)


def test_demonstrations_cover_all_four_affordances_in_a_small_set(client):
    page = client.get("/actions", params={"source": "demonstration", "limit": 1000}).json()
    demos = page["items"]
    assert {d["actor"] for d in demos} == {"human-teleop"}
    assert {d["environment"] for d in demos} == {"toy"}
    assert all(d["success"] for d in demos)
    per_affordance = Counter(d["affordance"] for d in demos)
    assert set(per_affordance) == {"carry", "place", "stack", "insert"}
    assert len(demos) <= 30
    for d in demos:
        assert (d["affected"] is not None) == (d["affordance"] in ("stack", "insert"))
    teleop = client.get("/actors", params={"name": "human-teleop"}).json()["items"][0]
    assert teleop["kind"] == "human" and teleop["embodiment"] == "pr2-right-arm"


@pytest.mark.parametrize("backend", BACKENDS)
def test_loading_twice_leaves_the_same_counts(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (engine, _):
        upgrade(engine)
        sessions = sessionmaker(bind=engine)
        with sessions() as session:
            first = load_bundled_data(session=session, data_dir=DATA_DIR)
            after_first = _counts(session)
        with sessions() as session:
            second = load_bundled_data(session=session, data_dir=DATA_DIR)
            assert _counts(session) == after_first
        assert all(c["kept"] == 0 for c in first.values())
        assert all(c["created"] == 0 and c["updated"] == 0 for c in second.values())
        assert {k: c["kept"] for k, c in second.items()} == {
            k: c["created"] for k, c in first.items()}
        assert after_first["property_category"] == 11 and after_first["property_value"] == 58
        assert after_first["has_value"] == 11 * after_first["object"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_database_loaded_before_the_extensions_gains_them_with_each_objects_own_value(
        backend, tmp_path):
    """A database loaded with the paper's 8 categories (before akg added height, base and
    top) gets the categories from the next load: bundled objects their own values, an
    object a user added height's default and base and top derived from its own shape;
    nothing else of a kept object changes."""
    import shutil

    old = tmp_path / "old"
    shutil.copytree(DATA_DIR, old)
    schema = json.loads((old / "property_schema.json").read_text())
    schema["categories"] = [c for c in schema["categories"] if c["name"] not in EXTENSIONS]
    (old / "property_schema.json").write_text(json.dumps(schema))
    for path in (old / "environments").glob("*.json"):
        env = json.loads(path.read_text())
        for o in env["objects"]:
            for name in EXTENSIONS:
                o["properties"].pop(name)
        path.write_text(json.dumps(env))
    with fresh_database(backend, tmp_path) as (engine, _):
        upgrade(engine)
        sessions = sessionmaker(bind=engine)
        with sessions() as session:
            load_bundled_data(session=session, data_dir=old)
            toy = session.scalars(select(Environment).filter_by(name="toy")).one()
            index = load_schema_index(session)
            create_object(session, environment=toy, name="User's Ball", values=index.resolve(
                {"size": "small", "weight": "light", "color": "red", "material": "rubber",
                 "rigidity": "medium", "concavity": "none", "surface": "rough",
                 "shape": "sphere"}, complete=True), attributes={})
            session.commit()
        client_objects = {}
        with sessions() as session:
            report = load_bundled_data(session=session, data_dir=DATA_DIR)
            assert report["property categories"]["created"] == 3
            assert _counts(session)["has_value"] == 11 * _counts(session)["object"]
            for obj in session.scalars(select(Object)).all():
                client_objects[obj.name] = properties_of(obj)
        users = client_objects.pop("User's Ball")
        assert (users["height"], users["base"], users["top"]) == ("raised", "rolls", "uneven")
        files = {o["name"]: o["properties"] for p in (DATA_DIR / "environments").glob("*.json")
                 for o in json.loads(p.read_text())["objects"]}
        assert client_objects == files
        assert client_objects["Spoon"]["height"] == "flat"
        assert client_objects["Red Cube"]["height"] == "raised"
        assert (client_objects["Drumstick"]["base"], client_objects["Toy Cone"]["top"]) == (
            "rolls", "uneven")


def test_a_bad_file_writes_nothing(tmp_path, session):
    """An unknown value in one environment file rolls back the whole load, naming the place."""
    import shutil

    data = tmp_path / "data"
    shutil.copytree(DATA_DIR, data)
    for path in (data / "environments").glob("*.json"):
        path.unlink()
    env = _environments()["toy"]
    env["name"] = "broken"
    env["objects"][4]["properties"]["size"] = "gigantic"
    (data / "environments" / "broken.json").write_text(json.dumps(env))
    (data / "demonstrations" / "toy.json").unlink()
    before = _counts(session)
    with pytest.raises(BundledDataError, match=r"broken\.json: objects\.4\.properties\.size"):
        load_bundled_data(session=session, data_dir=data)
    assert _counts(session) == before


def test_a_recalibrated_file_replaces_calibrated_labels_and_keeps_a_users(client, session,
                                                                          tmp_path):
    """Loading a changed ground-truth file updates the labels an earlier file loaded; a label
    a user wrote (another source) stays theirs."""
    import shutil

    data = tmp_path / "data"
    shutil.copytree(DATA_DIR, data)
    path = data / "ground_truth" / "toy.json"
    truth = json.loads(path.read_text())
    calibrated, users = truth["labels"][0], truth["labels"][1]
    mine = {**users, "label": not users["label"], "rate": None}
    assert client.put("/ground-truth", json={"environment": "toy",
                                             "labels": [mine]}).status_code == 200
    for label in (calibrated, users):
        label["label"], label["rate"] = not label["label"], 1.0 - label["rate"]
    path.write_text(json.dumps(truth))
    report = load_bundled_data(session=session, data_dir=data)
    every = sum(len(json.loads(p.read_text())["labels"])
                for p in (data / "ground_truth").glob("*.json"))
    assert report["ground truth"] == Counter(created=0, updated=1, kept=every - 1)
    stored = {(x["affordance"], x["tool"], x["affected"]): x
              for x in client.get("/ground-truth", params={"environment": "toy"}).json()}

    def key(x):
        return x["affordance"], x["tool"], x["affected"]

    assert stored[key(calibrated)]["label"] == calibrated["label"]
    assert stored[key(calibrated)]["rate"] == calibrated["rate"]
    assert stored[key(users)]["source"] == "manual" and stored[key(users)]["rate"] is None
    assert stored[key(users)]["label"] == mine["label"]


def test_loading_keeps_nodes_renamed_to_another_case(client, session):
    """The load matches names as the API does, regardless of case: a node renamed from
    ``toy`` to ``TOY`` is kept, not created again (which the unique keys would refuse)."""
    renamed = {}
    for path, name in (("/environments", "toy"), ("/affordances", "carry"), ("/actors", "pr2")):
        node = client.get(path, params={"name": name}).json()["items"][0]
        renamed[path] = client.patch(f"{path}/{node['id']}", json={"name": name.upper()}).json()
    cube = client.get("/objects", params={"environment": "toy", "name": "Red Cube"}).json()
    assert client.patch(f"/objects/{cube['items'][0]['id']}",
                        json={"name": "RED CUBE"}).status_code == 200
    before = _counts(session)
    report = load_bundled_data(session=session, data_dir=DATA_DIR)
    assert all(c["created"] == 0 for c in report.values())
    assert _counts(session) == before
    for path, node in renamed.items():
        assert client.get(f"{path}/{node['id']}").json()["name"] == node["name"].upper()
