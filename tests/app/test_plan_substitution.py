"""Substitution in planning: with the PR2's right arm unavailable, the tray plan gives its
steps to an equivalent actor for the same effect, and says which equivalence it used.

The other actor's record is made here (a person who carried and placed the butter and the
bowl, and failed to carry the honey-wheat drum); the planner and the network are real."""

from __future__ import annotations

import pytest

from graph import beliefs
from tests.factories import actor, assert_problem, created

FORCED = ("Butter", "Cereal Bowl", "Honey Wheat")


@pytest.fixture(autouse=True)
def _fresh_beliefs():
    beliefs._CACHE.clear()


def _ids(client):
    affordances = {a["name"]: a["id"] for a in client.get("/affordances").json()["items"]}
    objects = {o["name"]: o["id"] for o in client.get("/objects", params={
        "environment": "breakfast", "limit": 100}).json()["items"]}
    return affordances, objects


def _overrides(objects):
    """The robot's own beliefs, forced: it would carry and place the three, nothing else
    (so that the plan is small and what changes is only who acts)."""
    singles = [{"affordance": a, "tool": n, "certainty": 1.0 if n in FORCED else 0.0}
               for n in objects if n != "Tray" for a in ("carry", "place")]
    return singles + [{"affordance": a, "tool": t, "affected": b, "certainty": 0.0}
                      for a in ("stack", "insert") for t in FORCED for b in FORCED if t != b]


@pytest.fixture
def person(client):
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    affordances, objects = _ids(client)
    who = actor(client, kind="human", embodiment="human-hand")
    for tool, affordance, success, times in [
            ("Butter", "carry", True, 4), ("Butter", "place", True, 4),
            ("Cereal Bowl", "carry", True, 4), ("Cereal Bowl", "place", True, 4),
            ("Honey Wheat", "carry", False, 4)]:
        for _ in range(times):
            created(client.post("/actions", json={
                "affordance_id": affordances[affordance], "actor_id": who["id"],
                "tool_id": objects[tool], "source": "experiment", "success": success}))
    return who, objects


def test_with_the_right_arm_unavailable_an_equivalent_actor_takes_the_steps(client, person):
    who, objects = person
    request = {"environment": "breakfast", "overrides": _overrides(objects), "slots": 3}
    usual = client.post("/plans", json=request)
    assert usual.status_code == 201, usual.text
    assert {s["actor"] for s in usual.json()["steps"]} == {"pr2"}
    assert not any("substitute" in s for s in usual.json()["steps"])
    assert set(usual.json()["handled"]) == set(FORCED)

    answer = client.post("/plans", json={**request,
                                         "unavailable": {"embodiment": ["pr2-right-arm"]}})
    assert answer.status_code == 201, answer.text
    plan = answer.json()
    assert plan["status"] == "solved" and plan["validated"]
    # the person carries and places the butter and the bowl ...
    assert set(plan["handled"]) == {"Butter", "Cereal Bowl"}
    for step in plan["steps"]:
        assert step["actor"] == who["name"]
        sub = step["substitute"]
        assert sub["instead_of"] == "pr2" and sub["probability"] > 0.85
        # a person's carry is another joint-space action than the PR2's: Table 1 row 6;
        # in the object's task space it is the same action (Table 2 row 8)
        assert (sub["table_1_row"], sub["equivalence"]) == (6, "(actor, action) equivalence")
        assert sub["table_2_row"] == 8
    # ... and nobody available carries the drum: left out, saying why
    [drum] = [o for o in plan["left_out"] if o["object"] == "Honey Wheat"]
    assert drum["cause"] == "carry" and "pr2 is unavailable" in drum["reason"]


def test_an_unavailable_object_or_action_is_not_used(client, person):
    _, objects = person
    request = {"environment": "breakfast", "overrides": _overrides(objects), "slots": 3}
    plan = client.post("/plans", json={**request, "unavailable": {"object": ["Butter"]}}
                       ).json()
    assert "Butter" not in plan["handled"] and "Cereal Bowl" in plan["handled"]
    [butter] = [o for o in plan["left_out"] if o["object"] == "Butter"]
    assert "unavailable" in butter["reason"]
    plan = client.post("/plans", json={**request, "unavailable": {"action": ["place"]}}
                       ).json()
    # nothing can stand on the tray without a place: everything is left out
    assert not plan["steps"] and not plan["handled"]


def test_an_unavailable_stack_is_replaced_by_an_equivalent_action(client, person):
    _, objects = person
    # the butter may go onto the bowl (a prediction the plan could use)
    overrides = [o for o in _overrides(objects)
                 if (o["affordance"], o["tool"], o.get("affected")) !=
                 ("stack", "Butter", "Cereal Bowl")]
    overrides.append({"affordance": "stack", "tool": "Butter", "affected": "Cereal Bowl",
                      "certainty": 1.0})
    request = {"environment": "breakfast", "overrides": overrides, "slots": 3}
    plan = client.post("/plans", json={**request, "unavailable": {"action": ["stack"]}}
                       ).json()
    assert plan["status"] == "solved" and not any(s["action"] == "stack"
                                                  for s in plan["steps"])
    [butter] = [s for s in plan["steps"] if s["action"] == "place" and s["tool"] == "Butter"]
    sub = butter["action_substitute"]
    assert sub["instead_of"] == ["stack"]
    assert (sub["table_1_row"], sub["equivalence"]) == (14, "action equivalence")
    assert (sub["table_2_row"], sub["object_perspective"]) == (6, "action equivalence")
    # the bowl's own place needed nothing instead
    assert all("action_substitute" not in s for s in plan["steps"] if s["tool"] != "Butter")


@pytest.mark.parametrize(("unavailable", "field"), [
    ({"actor": ["nobody"]}, "unavailable.actor.0"),
    ({"embodiment": ["tentacle"]}, "unavailable.embodiment.0"),
    ({"object": ["Unicorn"]}, "unavailable.object.0"),
    ({"action": ["juggle"]}, "unavailable.action.0"),
    ({"arm": ["left"]}, "unavailable.arm"),
])
def test_unknown_unavailable_names_are_refused(client, unavailable, field):
    status = 422 if field in ("unavailable.embodiment.0", "unavailable.object.0",
                              "unavailable.arm") else 404
    assert_problem(client.post("/plans", json={"environment": "breakfast",
                                               "unavailable": unavailable}), status, field)
