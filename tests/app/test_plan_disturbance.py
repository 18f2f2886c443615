"""Execution looks at the tray after every step that succeeds: a step that knocks an
earlier object off the tray is replanned for at once.

The robot here is a stand-in (the one true outer boundary of the execution loop: what the
arm does and what the camera then sees). It reports each step as done, and after the
second step the first object is seen back on the table, as when the hand sweeps a tower
off; the loop, the evidence, the replan and the trace are the service's own."""

from __future__ import annotations

from app.services import plan_execution
from sim.tabletop import StepOutcome

PLACEABLE = ("Apple", "Honey")


class _Robot:
    def __init__(self) -> None:
        self.on_tray: list[str] = []
        self.steps: list[tuple[str, str]] = []

    def perform(self, action, tool, affected=None, slot_xy=None) -> StepOutcome:
        self.steps.append((action, tool))
        if len(self.steps) == 2:          # the second step sweeps the first object off
            self.on_tray = [n for n in self.on_tray if n != "Apple"]
        self.on_tray.append(tool)
        return StepOutcome(action, tool, affected, True, "perceived place on the tray", None,
                           {"executor": "stand-in"})

    def observe(self) -> dict:
        return {"on_tray": sorted(self.on_tray), "positions": {}, "stacked": {},
                "inside": {}, "away": []}

    def poses(self) -> dict:
        return {}

    def close(self) -> None:
        pass


def test_an_object_knocked_off_the_tray_by_a_later_step_is_replanned(client, sessions,
                                                                      monkeypatch):
    robot = _Robot()
    monkeypatch.setattr(plan_execution, "tabletop_for_plan", lambda *args: robot)
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    names = [o["name"] for o in client.get("/objects", params={
        "environment": "breakfast", "limit": 100}).json()["items"] if o["name"] != "Tray"]
    overrides = [{"affordance": a, "tool": n, "certainty": 1.0 if n in PLACEABLE else 0.0}
                 for n in names for a in ("carry", "place")]
    # Only the forced predicates reach a trust of 0.99 (nothing is stacked or inserted).
    plan = client.post("/plans", json={"environment": "breakfast", "overrides": overrides,
                                       "trust": 0.99, "room": "cells", "slots": 2})
    assert plan.status_code == 201, plan.text
    plan = plan.json()
    assert sorted(s["tool"] for s in plan["steps"] if s["action"] == "place") == \
        sorted(PLACEABLE)
    assert client.post(f"/plans/{plan['id']}/execute", json={"max_replans": 2}
                       ).status_code == 202
    assert plan_execution.execute_plan(sessions, plan["id"]) == "done"
    trace = client.get(f"/plans/{plan['id']}").json()["trace"]
    first, second = trace["steps"][:2]
    assert second["success"] and second["disturbed"] == [first["tool"]]
    [replan] = trace["replans"]
    assert replan["why"] == f"{first['tool']} left the tray"
    again = client.get(f"/plans/{replan['plan']}").json()
    assert [s["tool"] for s in again["steps"] if s["action"] == "place"] == [first["tool"]]
    assert second["tool"] in again["already_on_tray"]
    # Every attempt is evidence, the disturbing one a success; all is on the tray at the end.
    assert len(trace["steps"]) == 3 and all(s["evidence"]["experiment"] for s in trace["steps"])
    assert trace["on_tray"] == sorted(PLACEABLE)
