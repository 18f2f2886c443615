"""Placement maps and approach densities over HTTP (paper 004): the surfaces of an
environment's simulated scene, their occupancy and signed distance field, the place
density learned from stored placements, the approach density learned from stored grasps,
and refusals that name the field."""

from __future__ import annotations

import numpy as np
import pytest

from graph.models import Environment, Plan
from tests.factories import assert_problem, created


def _id(client, path: str, name: str) -> int:
    items = client.get(path, params={"name": name}).json()["items"]
    assert items, (path, name)
    return items[0]["id"]


def _object(client, environment: str, name: str) -> dict:
    return client.get("/objects", params={"environment": environment, "name": name}
                      ).json()["items"][0]


def _act(client, affordance: str, tool: dict, effects: dict, success: bool = True) -> None:
    created(client.post("/actions", json={
        "affordance_id": _id(client, "/affordances", affordance),
        "actor_id": _id(client, "/actors", "pr2"), "tool_id": tool["id"],
        "source": "experiment", "success": success, "effects": effects}))


def test_the_environment_lists_its_table_and_tray(client):
    env = client.get("/environments", params={"name": "breakfast"}).json()["items"][0]
    surfaces = client.get(f"/environments/{env['id']}/surfaces").json()
    assert [s["id"] for s in surfaces] == ["breakfast.table", "breakfast.tray"]
    # The tray's inside, less its 2 mm walls: the surface its density is drawn on.
    assert surfaces[1]["object"] == "Tray" and surfaces[1]["size_m"] == [0.446, 0.316]


@pytest.mark.sim
def test_the_empty_tray_is_valid_inside_and_the_full_table_is_not(client):
    tray = client.get("/surfaces/breakfast.tray/place-density").json()
    assert tray["source"] == "laid out" and tray["objects"] == []
    occupancy = np.array(tray["occupancy"])
    sdf = np.array(tray["sdf"], dtype=float)
    assert occupancy.shape == (tray["rows"], tray["columns"]) == (32, 45)
    assert occupancy.all() and (sdf < 0).all()
    assert sdf.min() == pytest.approx(-0.155, abs=0.006)      # the middle: ~16 cm from a wall
    table = client.get("/surfaces/breakfast.table/place-density",
                       params={"resolution": 0.02}).json()
    names = {o["name"] for o in table["objects"]}
    assert {"Tray", "Apple", "Cereal Box"} <= names
    occupancy = np.array(table["occupancy"])
    sdf = np.array(table["sdf"], dtype=float)
    assert 0 < occupancy.sum() < occupancy.size
    assert ((sdf < 0) == (occupancy == 1)).all()


@pytest.mark.sim
def test_with_no_past_placements_the_heuristic_chooses_and_with_some_the_density(client):
    apple = _object(client, "breakfast", "Apple")
    first = client.get("/surfaces/breakfast.tray/place-density",
                       params={"object": "Apple"}).json()
    assert first["method"] == "heuristic" and first["placements"] == 0
    assert first["density"] is None and first["valid_rate"] == 1.0
    fits = np.array(first["fits"])
    cell = (int((first["point"][1] + 0.16) / 0.01), int((first["point"][0] + 0.225) / 0.01))
    assert fits[cell] == 1
    # Balls that stayed put in the tray's far corner (tray frame: +x, +y).
    rng = np.random.default_rng(0)
    for x, y in rng.normal((0.17, 0.11), 0.01, size=(8, 2)):
        _act(client, "place", apple, {"surface": "tray", "placed_at": [float(x), float(y)]})
    _act(client, "place", apple, {"surface": "tray", "placed_at": [-0.2, -0.1]}, success=False)
    learned = client.get("/surfaces/breakfast.tray/place-density",
                         params={"object": str(apple["id"])}).json()
    assert learned["method"] == "learned" and learned["placements"] == 8
    density = np.array(learned["density"], dtype=float)
    fits = np.array(learned["fits"])
    assert density.sum() == pytest.approx(1.0, abs=1e-3) and density[fits == 0].sum() == 0.0
    assert np.hypot(learned["point"][0] - 0.17, learned["point"][1] - 0.11) < 0.03
    assert learned["model"]["components"] >= 1


@pytest.mark.sim
def test_the_layout_of_the_last_execution_is_the_current_scene(client, session):
    env = session.query(Environment).filter_by(name="breakfast").one()
    apple = _object(client, "breakfast", "Apple")
    # A finished execution whose final poses put the apple in the middle of the tray
    # (the tray stands at world (0.64, 0); the apple's centre 4 cm above it).
    session.add(Plan(environment_id=env.id, goal="tray", engine="fast-downward", trust=0.5,
                     status="solved", request={}, result={"handled": ["Apple"], "left_out": []},
                     domain_pddl="", problem_pddl="", execution_status="done",
                     trace={"settings": {"seed": 0}, "poses": {
                         "Apple": [0.64, 0.0, 0.69, 0.0, 0.0, 0.0, 1.0]}}))
    session.commit()
    tray = client.get("/surfaces/breakfast.tray/place-density").json()
    assert tray["source"] == "execution" and tray["plan"] is not None
    assert [o["name"] for o in tray["objects"]] == ["Apple"]
    occupancy = np.array(tray["occupancy"])
    assert occupancy[16, 22] == 0 and occupancy[0, 0] == 1
    # Where the apple itself goes, it is not in its own way.
    own = client.get("/surfaces/breakfast.tray/place-density", params={"object": apple["id"]})
    assert own.json()["objects"] == []


@pytest.mark.sim
def test_a_scene_is_built_once_for_many_questions_and_again_when_it_changes(client):
    """The simulated scene is kept between requests (building and settling it is most of
    an answer's time), and built again when an object it is made of changes."""
    from app.services.surfaces import SCENES

    SCENES.clear()
    built = SCENES.built
    first = client.get("/surfaces/breakfast.tray/place-density", params={"object": "Apple"})
    assert first.status_code == 200, first.text
    again = client.get("/surfaces/breakfast.tray/place-density", params={"object": "Apple"})
    table = client.get("/surfaces/breakfast.table/place-density", params={"object": "Banana"})
    assert again.json() == first.json() and table.status_code == 200
    assert SCENES.built == built + 1          # one scene for both surfaces and both objects
    # A box set on the table is in the next answer's scene.
    env = _id(client, "/environments", "breakfast")
    box = _object(client, "breakfast", "Cereal Box")
    created(client.post("/objects", json={"name": "Big Box", "environment_id": env,
                                          "properties": box["properties"]}))
    moved = client.get("/surfaces/breakfast.table/place-density").json()
    assert SCENES.built == built + 2
    assert "Big Box" in {o["name"] for o in moved["objects"]}


def test_the_grasp_density_is_fitted_to_successful_approaches_of_the_shape(client):
    apple = _object(client, "breakfast", "Apple")
    empty = client.get(f"/objects/{apple['id']}/grasp-density").json()
    assert empty["shape"] == "sphere"
    before = empty["grasps"]
    rng = np.random.default_rng(1)
    mean = np.array([0.3, 0.0, -0.95])
    mean /= np.linalg.norm(mean)
    from scipy.stats import vonmises_fisher
    directions = vonmises_fisher(mean, 40.0).rvs(40, random_state=rng)
    for d in directions:
        _act(client, "carry", apple, {"approach": [float(v) for v in d], "grasped": True})
    _act(client, "carry", apple, {"approach": [-1.0, 0.0, 0.0]}, success=False)
    body = client.get(f"/objects/{apple['id']}/grasp-density",
                      params={"samples": 25, "seed": 3}).json()
    assert body["grasps"] == before + 40
    if before == 0:
        assert np.dot(body["mean_direction"], mean) > 0.99
        assert 20 < body["concentration"] < 80
    assert len(body["samples"]) == 25
    assert np.allclose(np.linalg.norm(body["samples"], axis=1), 1.0, atol=1e-4)
    again = client.get(f"/objects/{apple['id']}/grasp-density",
                       params={"samples": 25, "seed": 3}).json()
    assert again["samples"] == body["samples"]


@pytest.mark.sim
def test_bad_requests_name_their_field(client):
    assert_problem(client.get("/surfaces/breakfast.shelf/place-density"), 404, "surface_id")
    assert_problem(client.get("/surfaces/nowhere.tray/place-density"), 404, "surface_id")
    assert_problem(client.get("/surfaces/tray/place-density"), 404, "surface_id")
    assert_problem(client.get("/surfaces/breakfast.tray/place-density",
                              params={"object": "Unicorn"}), 422, "object")
    assert_problem(client.get("/surfaces/breakfast.tray/place-density",
                              params={"object": "Tray"}), 422, "object")
    assert_problem(client.get("/surfaces/breakfast.tray/place-density",
                              params={"resolution": 0.001}), 422, "resolution")
    assert_problem(client.get("/objects/999999/grasp-density"), 404, "object_id")
    assert_problem(client.get("/objects/1/grasp-density", params={"samples": 5000}), 422,
                   "samples")


@pytest.mark.sim
def test_an_execution_learns_its_placements_and_with_learned_grasps_its_approaches(
        client, session):
    """What POST /plans/{id}/execute hands the simulated PR2: the environment's stored
    placements by (surface, shape), and the approach densities only when asked."""
    from app.services.plan_execution import tabletop_for_plan

    apple = _object(client, "breakfast", "Apple")
    for x in (0.1, 0.11, 0.12):
        _act(client, "place", apple, {"surface": "tray", "placed_at": [x, 0.05]})
    for tilt in (0.0, 0.1, 0.2):
        _act(client, "carry", apple, {"approach": [tilt, 0.0, -1.0]})
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    answer = client.post("/plans", json={"environment": "breakfast"})
    assert answer.status_code == 201, answer.text
    plan = answer.json()
    row = session.get(Plan, plan["id"])
    geometric = tabletop_for_plan(session, row, list(plan["handled"]), 0)
    try:
        assert geometric.placements[("tray", "sphere")][-3:] == [(0.1, 0.05), (0.11, 0.05),
                                                                 (0.12, 0.05)]
        assert geometric.approaches == {}
    finally:
        geometric.close()
    learned = tabletop_for_plan(session, row, list(plan["handled"]), 0, "learned")
    try:
        assert learned.approaches["sphere"].count >= 3
        assert learned.approaches["sphere"].mean[2] < -0.9
    finally:
        learned.close()
    assert_problem(client.post(f"/plans/{plan['id']}/execute", json={"grasps": "sideways"}),
                   422, "grasps")


@pytest.mark.sim
def test_an_environment_without_a_tray_object_has_the_default_tray(client):
    env = client.get("/environments", params={"name": "toy"}).json()["items"][0]
    surfaces = client.get(f"/environments/{env['id']}/surfaces").json()
    assert surfaces[1]["object"] is None and surfaces[1]["size_m"] == [0.446, 0.316]
    tray = client.get(f"/surfaces/{env['id']}.tray/place-density",
                      params={"resolution": 0.05}).json()
    assert tray["id"] == "toy.tray" and (tray["rows"], tray["columns"]) == (7, 9)
    assert all(all(row) for row in tray["occupancy"])


@pytest.mark.sim
def test_effects_that_do_not_say_a_point_or_a_direction_are_not_read_as_one(client):
    """Effects are free-form: a stored action whose placed_at or approach is not a list of
    finite numbers (or a zero direction) is left out, and breaks nothing."""
    apple = _object(client, "breakfast", "Apple")
    for bad in (["a", None], [0.1], [1.0, None]):
        _act(client, "place", apple, {"surface": "tray", "placed_at": bad})
    _act(client, "place", apple, {"surface": "tray", "placed_at": [True, False]})
    for bad in ([0, 0, 0], ["x", 0, -1], [0, -1]):
        _act(client, "carry", apple, {"approach": bad})
    tray = client.get("/surfaces/breakfast.tray/place-density", params={"object": "Apple"})
    assert tray.status_code == 200 and tray.json()["placements"] == 0
    density = client.get(f"/objects/{apple['id']}/grasp-density")
    assert density.status_code == 200 and density.json()["grasps"] == 0
