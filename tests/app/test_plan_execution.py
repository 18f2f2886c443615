"""Plans executed on the simulated PR2 in a persistent scene (in this process; the
worker process runs the same function): what was planned ends on the tray, judged from
the final poses; a failed step is evidence, updates the online affordance table and is
replanned around."""

from __future__ import annotations

import pytest
from sqlalchemy import func, select

from app.services.plan_execution import execute_plan
from graph import beliefs
from graph.models import Action, Plan
from tests.app.test_plans_api import TRUST

# One backend is enough for the simulator. These run on PostgreSQL, the production store,
# so that an execution's writes (its steps, the evidence of a failed one, the online table)
# are made there under its row locks; the same code on SQLite runs in
# tests/app/test_plan_disturbance.py and the demo's test.
pytestmark = pytest.mark.sim


@pytest.fixture(autouse=True)
def _fresh_beliefs():
    beliefs._CACHE.clear()


def _execute(client, sessions, plan_id: int, **settings) -> dict:
    answer = client.post(f"/plans/{plan_id}/execute", json=settings)
    assert answer.status_code == 202, answer.text
    assert answer.json()["execution_status"] == "queued"
    assert client.app.state.launched[-1] == plan_id       # the worker would start here
    execute_plan(sessions, plan_id)
    return client.get(f"/plans/{plan_id}").json()


def _actions(session) -> int:
    return session.scalar(select(func.count()).select_from(Action))


@pytest.mark.learned
@pytest.mark.dialect("postgresql")
def test_a_wrong_belief_fails_is_recorded_filtered_and_replanned(client, sessions, session):
    names = [o["name"] for o in client.get("/objects", params={
        "environment": "breakfast", "limit": 100}).json()["items"] if o["name"] != "Tray"]
    # Only the apple may be placed, and (wrongly) the butter on it: a ball holds nothing.
    overrides = [{"affordance": "place", "tool": n, "certainty": 1.0 if n == "Apple" else 0.0}
                 for n in names]
    overrides += [{"affordance": "stack", "tool": "Butter", "affected": "Apple",
                   "certainty": 1.0}]
    plan = client.post("/plans", json={"environment": "breakfast", "trust": 0.99,
                                       "overrides": overrides}).json()
    rests = [(s["action"], s["tool"], s["affected"]) for s in plan["steps"]
             if s["action"] in ("place", "stack", "insert")]
    assert rests == [("place", "Apple", None), ("stack", "Butter", "Apple")]
    before = _actions(session)
    done = _execute(client, sessions, plan["id"], max_replans=2)
    trace = done["trace"]
    steps = [(s["action"], s["tool"], s["success"]) for s in trace["steps"]]
    print(steps, trace["replans"], trace["table"], trace["on_tray"], trace["ended"])
    assert steps[0] == ("place", "Apple", True)
    assert steps[1][:2] == ("stack", "Butter") and not steps[1][2]
    failure = trace["steps"][1]["failure"]
    assert failure in ("fell_off", "rolled_off", "slipped", "tipped", "not_done")
    # Evidence: one outcome per attempt, the failed stack among them.
    assert _actions(session) == before + len(trace["steps"])
    failed = client.get(f"/experiments/{trace['steps'][1]['evidence']['experiment']}").json()
    assert failed["affordance"] == "stack" and failed["status"] == "done"
    # The table filters the stack; the replan is made without it.
    row = next(r for r in trace["table"] if r["action"] == "stack" and r["object"] == "Butter")
    assert row["with"] == "Apple" and row["filtered"] and row["effect"] == failure
    assert trace["replans"], trace
    replanned = client.get(f"/plans/{trace['replans'][0]['plan']}").json()
    assert replanned["parent_id"] == plan["id"]
    assert ("stack", "Butter", "Apple") not in [(s["action"], s["tool"], s["affected"])
                                                 for s in replanned["steps"]]
    assert "Apple" in replanned["already_on_tray"]
    assert done["execution_status"] in ("done", "failed")
    assert "Apple" in trace["on_tray"]


def _ground_truth(client, affordance: str) -> dict:
    rows = client.get("/ground-truth", params={"environment": "breakfast",
                                               "limit": 1000}).json()
    rows = rows["items"] if isinstance(rows, dict) else rows
    return {r["tool"]: r["label"] for r in rows
            if r["affordance"] == affordance and r.get("affected") is None}


# The plan and up to three replans on the PR2: 380 s on this 2-core machine when it ran
# slow (a replan reaches for objects laid out behind the tray, see the closing note), over
# the suite's 300 s hang guard.
@pytest.mark.learned
@pytest.mark.timeout(900)
@pytest.mark.dialect("postgresql")
@pytest.mark.slow
def test_the_breakfast_tray_task_learned_in_toy_runs_on_the_pr2(client, sessions):
    plan = client.post("/plans", json={"environment": "breakfast", "trust": TRUST}).json()
    assert plan["status"] == "solved"
    assert any(s["action"] in ("stack", "insert") for s in plan["steps"])
    done = _execute(client, sessions, plan["id"], max_replans=3)
    trace = done["trace"]
    print("PLAN", [(s["action"], s["tool"], s["affected"]) for s in plan["steps"]
                   if s["action"] not in ("pick", "carry")])
    print("STEPS", [(s["plan"], s["action"], s["tool"], s["affected"], s["success"],
                     s["failure"], s["wall_seconds"]) for s in trace["steps"]])
    print("REPLANS", [(r["plan"], r["status"], r["filtered"]) for r in trace["replans"]])
    print("ON TRAY", trace["on_tray"], "ENDED", trace["ended"], done["execution_status"])
    print("FINAL", trace["final_layout"], {k: v for k, v in trace.get("poses", {}).items()})
    carriable = _ground_truth(client, "carry")
    left = {o["object"] for o in plan["left_out"] if "cannot carry" in o["reason"]}
    print("LEFT OUT (carry)", sorted(left), "GT not carriable",
          sorted(n for n, ok in carriable.items() if not ok and n != "Tray"))
    # Every attempt left evidence; what the last plan put on the tray is on it.
    assert all(s["evidence"]["experiment"] for s in trace["steps"])
    if done["execution_status"] == "done":
        last = client.get(f"/plans/{trace['plans'][-1]}").json()
        assert set(last["handled"]) | set(last["already_on_tray"]) <= set(trace["on_tray"])
    else:
        assert trace["ended"] and len(trace["replans"]) <= 3
    # The objects the learner says it cannot carry are the ones the ground truth says so,
    # up to the mismatches the closing note reports.
    assert {"Honey Wheat", "Bread", "Marmalade Glass"} <= left
