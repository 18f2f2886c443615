"""POST /equivalences over stored actions: the learned network, the configurations above
θ with their equivalence types, and refusals that name the field.

The actions are made here from a rule written in this test (which actor-action moves
which object how far), not from the simulator: the route's job is the network and the
tables; the simulator's experiments are in bench/equivalence.py and tests/sim."""

from __future__ import annotations

import numpy as np
import pytest

from tests.factories import RED_CUBE, actor, affordance, assert_problem, created, environment, obj

#: (actor, action) -> P(the object is moved far enough to uncover the mark)
RULE = {("arm", "move_aside"): 0.97, ("bare", "poke"): 0.95, ("arm", "push"): 0.3,
        ("person", "side_push"): 0.93}


def store(client, per_object: int):
    """An environment with two colours of box, three actors and RULE's actions, each
    (actor, action, object) tried ``per_object`` times."""
    env = environment(client)
    objects = {c: obj(client, env["id"], properties={**RED_CUBE, "color": c})
               for c in ("blue", "orange")}
    actors = {"arm": actor(client, embodiment="pr2-right-arm"),
              "bare": actor(client, embodiment="pr2-left-arm-no-gripper"),
              "person": actor(client, kind="human", embodiment="pr2-right-arm")}
    actions = {a: affordance(client, ["tool"], name=f"{a}-{env['id']}")
               for a in ("move_aside", "poke", "push", "side_push")}
    rng = np.random.default_rng(3)
    for (who, what), p in RULE.items():
        for colour, thing in objects.items():
            for _ in range(per_object):
                visible = bool(rng.random() < p)
                created(client.post("/actions", json={
                    "affordance_id": actions[what]["id"], "actor_id": actors[who]["id"],
                    "tool_id": thing["id"], "source": "experiment", "success": True,
                    "effects": {"mark_visible": visible,
                                "displacement_m": float(rng.normal(0.12 if visible else 0.02,
                                                                   0.01)),
                                "note": "strings are not variables"}}))
    return env, objects, actors, actions


@pytest.fixture
def interactions(client):
    return store(client, 20)


@pytest.fixture
def few(client):
    return store(client, 2)


def test_the_configurations_that_uncover_the_mark_and_how_they_are_equivalent(
        client, interactions):
    env, objects, actors, actions = interactions
    answer = client.post("/equivalences", json={
        "effect": {"variable": "mark_visible", "equals": True},
        "environment": env["name"], "theta": 0.85})
    assert answer.status_code == 200, answer.text
    body = answer.json()
    assert body["records"] == 160
    # the rule: mark_visible depends on the actor-action; colour does not matter
    assert "mark_visible" in body["variables"] and "displacement_m" in body["variables"]
    assert any("mark_visible" in edge for edge in body["edges"])
    assert not any("color" in edge for edge in body["edges"])
    above = {(c["actor"], c["action"], c["features"]["color"])
             for c in body["configurations"] if c["above"]}
    names = {k: v["name"] for k, v in actors.items()}
    act = {k: v["name"] for k, v in actions.items()}
    assert above == {(names[w], act[a], c) for (w, a), p in RULE.items() if p > 0.85
                     for c in ("blue", "orange")}
    for c in body["configurations"]:
        assert c["trials"] == 20 and 0 <= c["probability"] <= 1
    conclusions = {(body["configurations"][p["a"]]["actor"],
                    body["configurations"][p["b"]]["actor"],
                    p["actor_perspective"]["conclusion"]) for p in body["pairs"]}
    assert (names["arm"], names["bare"], "(actor, action) equivalence") in conclusions
    assert (names["arm"], names["arm"], "object equivalence") in conclusions
    assert any(p["object_perspective"]["conclusion"] == "(object, action) equivalence"
               for p in body["pairs"])


def test_an_unavailable_actor_leaves_its_configurations_out(client, interactions):
    env, _, actors, _ = interactions
    answer = client.post("/equivalences", json={
        "effect": {"variable": "displacement_m", "lower": 0.08, "upper": 0.2},
        "environment": env["name"], "unavailable": {"actor": [actors["arm"]["name"]]}})
    assert answer.status_code == 200, answer.text
    listed = {c["actor"] for c in answer.json()["configurations"]}
    assert actors["arm"]["name"] not in listed and listed


def test_an_affordances_success(client, interactions):
    env, _, _, actions = interactions
    answer = client.post("/equivalences", json={
        "effect": {"affordance": actions["poke"]["name"]}, "environment": env["name"],
        "variables": ["color"]})
    assert answer.status_code == 200, answer.text
    body = answer.json()
    assert {c["action"] for c in body["configurations"]} == {actions["poke"]["name"]}
    # every poke succeeded: success is constant and certain
    assert all(c["probability"] == 1.0 for c in body["configurations"])


@pytest.mark.parametrize(("body", "field"), [
    ({"effect": {"variable": "nowhere", "equals": True}}, "effect.variable"),
    ({"effect": {"variable": "mark_visible", "equals": True}, "variables": ["nowhere"]},
     "variables.0"),
    ({"effect": {"variable": "displacement_m", "lower": 0.2, "upper": 0.1}}, "effect.lower"),
    ({"effect": {"variable": "displacement_m"}}, "effect"),
    ({"effect": {"variable": "mark_visible", "equals": True}, "theta": 1.0}, "theta"),
    ({"effect": {"variable": "mark_visible", "equals": True}, "theta": 0}, "theta"),
    ({"effect": {"variable": "mark_visible", "equals": True}, "theta": 1.5}, "theta"),
    ({"effect": {"variable": "mark_visible", "affordance": "carry"}}, "effect"),
    ({"effect": {"variable": "mark_visible", "equals": True}, "actors": ["nobody"]},
     "actors.0"),
    ({"effect": {"variable": "mark_visible", "equals": True}, "environment": "nowhere"},
     "environment"),
    ({"effect": {"variable": "mark_visible", "equals": True}, "colour": "red"}, "colour"),
])
def test_bad_input_is_a_problem_naming_the_field(client, few, body, field):
    env = few[0]
    body = {"environment": env["name"], **body}
    assert_problem(client.post("/equivalences", json=body), 422 if field not in (
        "actors.0", "environment") else 404, field)


def test_too_few_actions_is_named(client):
    env = environment(client)
    assert_problem(client.post("/equivalences", json={
        "effect": {"variable": "success", "equals": True}, "environment": env["name"]}),
        422, "actions")


def test_a_stored_network_is_a_graph_the_cypher_endpoint_shows(client, interactions):
    env = interactions[0]
    body = {"name": "uncover", "effect": {"variable": "mark_visible", "equals": True},
            "environment": env["name"]}
    made = client.post("/networks", json=body)
    assert made.status_code == 201, made.text
    network = made.json()
    assert network["equivalences"]["records"] == 160
    edges = {tuple(e) for e in network["edges"]}
    assert edges == {tuple(e) for e in network["equivalences"]["edges"]} and edges
    kinds = {v["name"]: v["kind"] for v in network["variables"]}
    assert kinds["actor"] == "actor" and kinds["action"] == "action"
    assert kinds["color"] == "feature" and kinds["mark_visible"] == "effect"
    assert_problem(client.post("/networks", json=body), 409, "name")

    read = client.get(f"/networks/{network['id']}").json()
    assert read["equivalences"] is None and {tuple(e) for e in read["edges"]} == edges
    assert client.get("/networks").json()["total"] == 1
    answer = client.post("/cypher", json={"query": (
        "MATCH (n:Network {name: 'uncover'})-[:HAS_VARIABLE]->(a:Variable)"
        "-[:PARENT_OF]->(b:Variable) RETURN a.name AS parent, b.name AS child")})
    assert answer.status_code == 200, answer.text
    rows = {tuple(r) for r in answer.json()["rows"]}
    assert answer.json()["columns"] == ["parent", "child"]
    assert rows == edges
    assert client.delete(f"/networks/{network['id']}").status_code == 204
    answer = client.post("/cypher", json={"query": "MATCH (n:Network) RETURN count(n) AS n"})
    assert answer.json()["rows"] == [[0]]
