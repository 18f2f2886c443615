"""The tray task over HTTP: learned in toy with the table executor (the ``learned`` store),
planned on breakfast with the real planners; bad requests answer 4xx and write nothing."""

from __future__ import annotations

import pytest
from sqlalchemy import func, select

from graph import beliefs
from graph.models import Plan
from planner.engines import parse_pddl, solve
from tests.factories import assert_problem

#: The paper's trust. After toy learning it leaves out of breakfast the bread, the honey
#: wheat drum and the marmalade glass, as the paper's robot did, and the spoon (too thin
#: to pinch); the rest is placed, stacked or inserted. The tests check what the planner
#: does with the beliefs, not the beliefs.
TRUST = 0.33


@pytest.fixture(autouse=True)
def _fresh_beliefs():
    beliefs._CACHE.clear()


def _plans(session) -> int:
    return session.scalar(select(func.count()).select_from(Plan))


def _rests(plan):
    return [s for s in plan["steps"] if s["action"] in ("place", "stack", "insert")]


@pytest.mark.learned
@pytest.mark.parametrize("planner", ["fast-downward", "pyperplan"])
def test_tray_task_on_breakfast_after_learning_in_toy(client, sessions, planner):
    answer = client.post("/plans", json={"environment": "breakfast", "trust": TRUST,
                                         "planner": planner})
    assert answer.status_code == 201, answer.text
    plan = answer.json()
    assert plan["status"] == "solved" and plan["validated"] and plan["planner"] == planner
    assert plan["tray"] == {"object": "Tray", "size_m": [0.45, 0.32]}
    rests = _rests(plan)
    # Every handled object ends on the tray exactly once, each by a trusted prediction.
    assert sorted(s["tool"] for s in rests) == sorted(plan["handled"])
    for step in plan["steps"]:
        [relied] = step["relies_on"]
        assert relied["tool"] == step["tool"] and relied["certainty"] >= TRUST
        if step["action"] in ("stack", "insert"):
            assert relied["affected"] == step["affected"] and relied["explanation"]
    # The tray has fewer slots than objects to put there: stacking or inserting is used.
    places = [s for s in rests if s["action"] == "place"]
    assert len(places) <= len(plan["slots"]) < len(plan["handled"])
    assert any(s["action"] in ("stack", "insert") for s in rests)
    # What cannot be carried is left out with the causal reason.
    left = {o["object"]: o["reason"] for o in plan["left_out"]}
    for name in ("Honey Wheat", "Bread", "Marmalade Glass"):
        assert "cannot carry" in left[name] and "size=large is rejected" in left[name]
    assert not set(left) & set(plan["handled"]) and "Tray" not in left
    stored = client.get(f"/plans/{plan['id']}").json()
    assert stored["steps"] == plan["steps"] and stored["left_out"] == plan["left_out"]


@pytest.mark.learned
def test_pddl_is_served_and_solves_outside_the_service(client, sessions):
    plan = client.post("/plans", json={"environment": "breakfast", "trust": TRUST}).json()
    pddl = client.get(f"/plans/{plan['id']}/pddl").json()
    domain = client.get(f"/plans/{plan['id']}/pddl", params={"part": "domain"})
    assert domain.headers["content-type"].startswith("text/plain")
    assert domain.text == pddl["domain"] and "(:action stack" in domain.text
    problem = parse_pddl(pddl["domain"], pddl["problem"])
    for engine in ("fast-downward", "pyperplan"):
        solution = solve(problem, engine=engine)
        assert solution.status == "solved" and solution.validated
        assert len(solution.actions) == len(plan["steps"]) or solution.actions


@pytest.mark.learned
def test_unsolvable_and_timeout_are_answers_not_errors(client, sessions):
    strict = client.post("/plans", json={"environment": "breakfast", "trust": TRUST,
                                         "slots": 1, "partial": False})
    assert strict.status_code == 201
    assert strict.json()["status"] == "unsolvable" and strict.json()["reasons"]
    late = client.post("/plans", json={"environment": "breakfast", "trust": TRUST,
                                       "timeout_seconds": 0.001})
    assert late.status_code == 201 and late.json()["status"] == "timeout"
    assert "within 0.001 s" in late.json()["reasons"][0]


@pytest.mark.learned
def test_a_trust_override_forces_a_predicate(client, sessions):
    names = [o["name"] for o in client.get("/objects", params={
        "environment": "breakfast", "limit": 100}).json()["items"] if o["name"] != "Tray"]
    # Only the butter may be placed, and the apple may go on it: one tower of two.
    overrides = [{"affordance": a, "tool": n, "certainty": 1.0 if n == "Butter" else 0.0}
                 for n in names for a in ("place",)]
    overrides += [{"affordance": a, "tool": t, "affected": b, "certainty": 0.0}
                  for a in ("stack", "insert") for t in names for b in names if t != b]
    overrides[-1] = {"affordance": "stack", "tool": "apple", "affected": "BUTTER",
                     "certainty": 1.0}
    forced = client.post("/plans", json={"environment": "breakfast", "trust": TRUST,
                                         "overrides": overrides})
    assert forced.status_code == 422   # at most 200 overrides
    overrides = [o for o in overrides if o["affordance"] == "place"] + [overrides[-1]]
    # nothing else goes on the butter, and the apple goes nowhere else
    overrides += [{"affordance": a, "tool": t, "affected": b, "certainty": 0.0}
                  for a in ("stack", "insert") for t in names for b in names
                  if t != b and (b == "Butter") != (t == "Apple")]
    overrides += [{"affordance": "insert", "tool": "Apple", "affected": "Butter",
                   "certainty": 0.0}]
    assert len(overrides) <= 200
    plan = client.post("/plans", json={"environment": "breakfast", "trust": TRUST,
                                       "overrides": overrides}).json()
    rests = [(s["action"], s["tool"], s["affected"]) for s in _rests(plan)]
    placed = [r for r in rests if r[0] == "place"]
    assert placed == [("place", "Butter", None)]
    assert ("stack", "Apple", "Butter") in rests
    step = next(s for s in plan["steps"] if s["action"] == "stack" and s["tool"] == "Apple")
    assert step["relies_on"][0]["forced"] and step["relies_on"][0]["certainty"] == 1.0
    assert "trust override" in step["relies_on"][0]["explanation"]


@pytest.mark.parametrize(("body", "status", "field"), [
    ({"environment": "nowhere"}, 404, "environment"),
    ({"environment": "breakfast", "planner": "lama"}, 422, "planner"),
    ({"environment": "breakfast", "trust": 0}, 422, "trust"),
    ({"environment": "breakfast", "slots": -1}, 422, "slots"),
    ({"environment": "breakfast", "room": "heap"}, 422, "room"),
    ({"environment": "breakfast", "tray": "Saucer"}, 422, "tray"),
    ({"environment": "breakfast", "timeout_seconds": 1e6}, 422, "timeout_seconds"),
    ({"environment": "breakfast", "overrides": [
        {"affordance": "stack", "tool": "Apple", "certainty": 1}]}, 422, "overrides.0.affected"),
    ({"environment": "breakfast", "overrides": [
        {"affordance": "carry", "tool": "Teapot", "certainty": 1}]}, 422, "overrides.0.tool"),
])
def test_bad_plan_requests_write_nothing(client, session, body, status, field):
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    before = _plans(session)
    answer = client.post("/plans", json=body)
    assert_problem(answer, status, field=field)
    assert _plans(session) == before


def test_planning_needs_hypotheses(client):
    answer = client.post("/plans", json={"environment": "breakfast"})
    assert answer.status_code == 409
    assert client.get("/plans/999").status_code == 404
