"""The learning workflow over HTTP: generate, select, claim, outcome (idempotent), predict,
and the stored posterior against the learning core's replay of the same evidence."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from sqlalchemy import select

from graph.beliefs import current_universe, load
from graph.models import Action, Affordance
from learning.pools import Demonstration, Outcome
from learning.presupposition import carried, informs
from learning.replay import replay
from tests import rules
from tests.factories import assert_problem, copy_of, counts, created

AFFORDANCES = {"carry": ("tool",), "place": ("tool",), "stack": ("tool", "affected"),
               "insert": ("tool", "affected")}


def _objects(client, environment):
    page = client.get("/objects", params={"environment": environment, "limit": 1000}).json()
    return {o["id"]: o for o in page["items"]}


def _run_outcome(client, experiment, objects, key=None):
    tool = objects[experiment["tool_id"]]["properties"]
    affected = objects[experiment["affected_id"]]["properties"] if experiment["affected_id"] else None
    success = rules.outcome(experiment["affordance"], tool, affected)
    headers = {"Idempotency-Key": key} if key else {}
    return client.post(f"/experiments/{experiment['id']}/outcome",
                       json={"actor": "pr2", "success": success}, headers=headers)


def test_generate_reports_counts_per_pool(client):
    response = client.post("/hypotheses/generate", json={})
    assert response.status_code == 200, response.text
    pools = {(p["affordance"], p["role"]): p for p in response.json()["pools"]}
    assert set(pools) == {("carry", "tool"), ("place", "tool"), ("stack", "tool"),
                          ("stack", "affected"), ("stack", "relation"), ("insert", "tool"),
                          ("insert", "affected"), ("insert", "relation")}
    carry = pools[("carry", "tool")]
    assert carry["power_set"] == 2 ** 58 and carry["consistent"] == carry["size"] == 8
    assert carry["salient_super_set"] > carry["consistent"]
    assert client.get("/pools").json() == response.json()["pools"]
    models = client.get("/pools/carry/tool/models").json()
    assert models["total"] == 8
    assert all(m["weight"] == pytest.approx(0.125) for m in models["items"])
    logic = {m["logic"] for m in models["items"]}
    assert ("(size=small ∨ size=medium) ∧ (weight=light ∨ weight=medium) ∧ height=raised ⇒ carry"
            in logic)
    assert client.get("/pools/carry/tool/history").json()[0]["event"] == "generated"


@pytest.mark.dialect
def test_select_claim_outcome_updates_the_posterior(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    toy = _objects(client, "toy")
    [experiment] = client.post("/experiments/select", json={"environment": "toy", "k": 1}).json()
    assert experiment["status"] == "proposed" and experiment["gain"] > 0.5
    assert experiment["informs"] == ["carry/tool"]
    # An outcome before the claim is refused.
    assert_problem(_run_outcome(client, experiment, toy), 409, "experiment_id")
    claimed = client.post(f"/experiments/{experiment['id']}/claim", json={"actor": "pr2"})
    assert claimed.status_code == 200 and claimed.json()["claimed_by"] == "pr2"
    assert_problem(client.post(f"/experiments/{experiment['id']}/claim",
                               json={"actor": "human-teleop"}), 409, "experiment_id")
    before = client.get("/pools").json()[0]
    done = _run_outcome(client, experiment, toy, key="k-1")
    assert done.status_code == 200, done.text
    after = client.get("/pools").json()[0]
    assert after["entropy_bits"] < before["entropy_bits"] and after["evidence"] == 1
    action = client.get(f"/actions/{done.json()['action_id']}").json()
    assert action["source"] == "experiment" and action["actor"] == "pr2"
    assert client.get(f"/experiments/{experiment['id']}").json()["status"] == "done"
    history = client.get("/pools/carry/tool/history").json()
    assert [h["event"] for h in history] == ["generated", "outcome"]
    assert history[1]["experiment_id"] == experiment["id"]
    models = client.get("/pools/carry/tool/models", params={"history": True}).json()["items"]
    for model in models:
        assert model["weight_history"][0] == pytest.approx(0.125)
        assert model["weight_history"][-1] == pytest.approx(model["weight"], abs=1e-12)
    assert models[0]["weight_history"][1] > 0.125 > models[-1]["weight_history"][1]


@pytest.mark.dialect
def test_idempotent_outcome(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    toy = _objects(client, "toy")
    [experiment] = client.post("/experiments/select", json={"environment": "toy"}).json()
    client.post(f"/experiments/{experiment['id']}/claim", json={"actor": "pr2"})
    first = _run_outcome(client, experiment, toy, key="same-key")
    assert first.status_code == 200
    actions = counts(client)["/actions"]
    for _ in range(9):
        again = _run_outcome(client, experiment, toy, key="same-key")
        assert again.status_code == 200 and again.json() == first.json()
    assert counts(client)["/actions"] == actions
    assert client.get("/pools").json()[0]["evidence"] == 1
    different = client.post(f"/experiments/{experiment['id']}/outcome",
                            json={"actor": "pr2", "success": not first.json()["pools"] and True,
                                  "effects": {"note": "other"}},
                            headers={"Idempotency-Key": "same-key"})
    assert_problem(different, 422, "Idempotency-Key")
    # Without the key, a second outcome for a closed experiment is a conflict.
    assert_problem(_run_outcome(client, experiment, toy), 409, "experiment_id")


def _replayed_posterior(session, name):
    """The learning core's replay of the evidence stored in the graph: every action with
    the property values it was observed with (``Action.observed``), in id order."""
    from sqlalchemy import select

    universe = current_universe(session)
    affordance = session.scalars(select(Affordance).where(Affordance.name == name)).one()
    # The affordances presupposing this one: their attempts' first stage is its evidence.
    dependents = set(session.scalars(select(Affordance.id).where(
        Affordance.presupposes_id == affordance.id)))
    demos, outcomes = [], []
    for action in session.scalars(select(Action).where(
            Action.affordance_id.in_({affordance.id} | dependents)).order_by(Action.id)):
        tool = universe.encode(action.observed["tool"])
        affected = (universe.encode(action.observed["affected"]) if action.affected_id
                    else None)
        demo = action.source == "demonstration" and action.success
        if action.affordance_id in dependents:
            stage = None if demo else carried(action.success, action.effects)
            if stage is not None:
                outcomes.append(Outcome(name, tool, None, stage))
        elif demo:
            demos.append(Demonstration(name, tool, affected))
        elif informs(affordance.presupposes_name, action.success, action.effects):
            outcomes.append(Outcome(name, tool, affected, action.success))
    beliefs = replay(universe, {name: AFFORDANCES[name]}, demos, outcomes, epsilon=0.05)
    return beliefs[name], affordance


def test_end_to_end_learning_then_transfer(client, session):
    """Demonstrations → hypotheses → experiments with table lookups until the stopping rule
    → predictions for breakfast; the stored posterior equals the core's replay."""
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    toy = _objects(client, "toy")
    done = 0
    for _ in range(80):
        [experiment] = client.post("/experiments/select", json={"environment": "toy"}).json()
        if experiment["gain"] < 0.01:
            break
        claimed = client.post("/experiments/next", json={"actor": "pr2"})
        assert claimed.status_code == 200
        assert _run_outcome(client, claimed.json(), toy).status_code == 200
        done += 1
    else:
        pytest.fail("the stopping rule was not reached in 80 experiments")
    assert 5 <= done < 80

    for name in AFFORDANCES:
        replayed, affordance = _replayed_posterior(session, name)
        stored = load(session, affordance).belief
        for role in stored.pool_names():
            np.testing.assert_allclose(stored.model_weights(role), replayed.model_weights(role),
                                       atol=1e-12, rtol=0)

    prediction = client.post("/predictions", json={"environment": "breakfast"}).json()
    carry = next(a for a in prediction["affordances"] if a["affordance"] == "carry")
    verdict = {o["name"]: o for o in carry["objects"]}
    assert not verdict["Honey Wheat"]["affords"] and "size=large" in verdict["Honey Wheat"]["explanation"]
    assert not verdict["Marmalade Glass"]["affords"]
    assert "size=large" in verdict["Marmalade Glass"]["explanation"]
    assert verdict["Apple"]["affords"]
    stack = next(a for a in prediction["affordances"] if a["affordance"] == "stack")
    assert stack["pairs"] and stack["pairs"][0]["certainty"] >= stack["pairs"][-1]["certainty"]


def test_predictions_for_ad_hoc_objects_and_bad_input(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    mug = {"size": "medium", "weight": "medium", "color": "white", "material": "ceramic",
           "rigidity": "hard", "concavity": "high", "surface": "smooth", "shape": "cylinder",
           "height": "raised"}
    response = client.post("/predictions", json={"objects": [{"name": "mug", "properties": mug}]})
    assert response.status_code == 200, response.text
    [carry] = response.json()["affordances"]
    assert carry["objects"][0]["name"] == "mug" and carry["objects"][0]["object_id"] is None
    before = counts(client)
    assert_problem(client.post("/predictions", json={
        "objects": [{"name": "mug", "properties": {**mug, "size": "huge"}}]}), 422,
        "objects.0.size")
    assert_problem(client.post("/predictions", json={"environment": "mars"}), 404, "environment")
    assert_problem(client.post("/predictions", json={}), 422)
    assert_problem(client.post("/predictions", json={"environment": "toy", "threshold": 0}),
                   422, "threshold")
    assert_problem(client.post("/predictions", json={"environment": "toy",
                                                     "affordances": ["stack"]}), 409,
                   "affordances.0")
    assert counts(client) == before


@pytest.mark.parametrize("body, status, field", [
    ({"threshold": 0}, 422, "threshold"),
    ({"threshold": 1.5}, 422, "threshold"),
    ({"epsilon": 0.5}, 422, "epsilon"),
    ({"epsilon": -0.1}, 422, "epsilon"),
    ({"affordances": ["fly"]}, 404, "affordances.0"),
])
def test_bad_generation_requests_write_nothing(client, body, status, field):
    before = client.get("/pools").json()
    assert_problem(client.post("/hypotheses/generate", json=body), status, field)
    assert client.get("/pools").json() == before


def test_bad_demonstrations_write_nothing(client):
    before = counts(client)
    good = {"affordance": "carry", "actor": "human-teleop", "environment": "toy",
            "tool": "Red Cube"}
    assert_problem(client.post("/demonstrations", json={**good, "affected": "Toy Box"}), 422,
                   "affected_id")
    assert_problem(client.post("/demonstrations", json={**good, "tool": "Unicorn"}), 404, "tool")
    assert_problem(client.post("/demonstrations", json={**good, "environment": "mars"}), 404,
                   "environment")
    assert_problem(client.post("/demonstrations", json={**good, "affordance": "fly"}), 404,
                   "affordance")
    assert_problem(client.post("/demonstrations", json={"items": [
        good, {**good, "affordance": "stack"}]}), 422, "items.1.affected_id")
    assert counts(client) == before
    made = client.post("/demonstrations", json={"items": [good, good]})
    assert made.status_code == 201 and len(made.json()) == 2
    assert counts(client)["/actions"] == before["/actions"] + 2


def test_select_needs_hypotheses_and_a_known_environment(client):
    assert_problem(client.post("/experiments/select", json={"environment": "toy"}), 409,
                   "affordances")
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    assert_problem(client.post("/experiments/select", json={"environment": "mars"}), 404,
                   "environment")
    assert_problem(client.post("/experiments/select", json={"environment": "toy", "k": 0}), 422,
                   "k")
    ideal = client.post("/experiments/select", json={"environment": "toy", "mode": "ideal"})
    assert ideal.status_code == 201
    [request] = ideal.json()
    assert request["tool_id"] is None and set(request["ideal"]["properties"]["tool"]) >= {"size"}


def test_ground_truth_and_evaluations(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    # A copy of breakfast's objects: an environment with no ground truth of its own.
    env, objects = copy_of(client, "breakfast")
    labels = [{"affordance": "carry", "tool": o["name"], "label": rules.carry(o["properties"])}
              for o in objects]
    assert_problem(client.post("/evaluations", json={"environment": env}), 422, "labels")
    assert client.put("/ground-truth", json={"environment": env,
                                             "labels": labels}).json() == {"written": len(labels)}
    # Writing again replaces rather than duplicates.
    assert client.put("/ground-truth", json={"environment": env,
                                             "labels": labels}).status_code == 200
    stored = client.get("/ground-truth", params={"environment": env}).json()
    assert [(x["tool"], x["label"]) for x in stored] == [(x["tool"], x["label"]) for x in labels]
    [result] = client.post("/evaluations", json={"environment": env}).json()["results"]
    assert result["cases"] == len(labels) and result["environment"] == env
    assert result["correct"] == result["true_positive"] + result["true_negative"]
    # calibration of the certainties against the labels: the reliability bins hold every
    # case, and the Brier score and ECE agree with the predictions' certainties
    bins = result["reliability"]
    assert len(bins) == 10 and sum(b[0] for b in bins) == len(labels)
    answer = client.post("/predictions", json={"environment": env}).json()
    certainty = {o["name"]: o["certainty"] for o in answer["affordances"][0]["objects"]}
    truth = {x["tool"]: x["label"] for x in labels}
    assert result["brier"] == pytest.approx(
        sum((certainty[n] - truth[n]) ** 2 for n in truth) / len(truth))
    assert 0 <= result["ece"] <= 1
    given = client.post("/evaluations", json={"environment": env,
                                              "labels": labels[:3]}).json()["results"]
    assert given[0]["cases"] == 3
    before = counts(client)
    assert_problem(client.put("/ground-truth", json={"environment": env, "labels": [
        labels[0], {**labels[1], "affected": "Tray"}]}), 422, "labels.1.affected")
    assert_problem(client.put("/ground-truth", json={"environment": env, "labels": [
        {**labels[0], "tool": "Unicorn"}]}), 404, "labels.0.tool")
    assert counts(client) == before
    assert len(client.get("/ground-truth", params={"environment": env}).json()) == len(labels)
    # Every bundled environment's labels come from its committed calibration
    # (data/ground_truth/): one carry case per object.
    for bundled in ("toy", "breakfast", "bathroom", "chemistry"):
        [result] = client.post("/evaluations", json={"environment": bundled}).json()["results"]
        assert result["cases"] == len(client.get("/objects", params={
            "environment": bundled, "limit": 100}).json()["items"]), bundled


def test_runs_are_validated_and_recorded(client, app):
    assert_problem(client.post("/runs", json={"environment": "mars"}), 404, "environment")
    assert_problem(client.post("/runs", json={"environment": "toy", "noise": 0.7}), 422, "noise")
    assert_problem(client.post("/runs", json={"environment": "toy", "executor": "telepathy"}),
                   422, "executor")
    assert_problem(client.post("/runs", json={"environment": "toy", "executor": "sim",
                                              "noise": 0.2}), 422, "noise")
    started = client.post("/runs", json={"environment": "toy", "max_experiments": 5})
    assert started.status_code == 202 and started.json()["status"] == "queued"
    assert app.state.launched == [started.json()["id"]]
    cancelled = client.post(f"/runs/{started.json()['id']}/cancel").json()
    assert cancelled["status"] == "cancelled"
    assert_problem(client.get("/runs/999999"), 404, "run_id")


def test_continual_learning_in_a_transfer_environment(client):
    """Experiments and demonstrations in breakfast update the pools learned in toy."""
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    before = client.get("/pools").json()[0]
    breakfast = _objects(client, "breakfast")
    [e] = client.post("/experiments/select", json={"environment": "breakfast"}).json()
    assert breakfast[e["tool_id"]]["environment"] == "breakfast"
    client.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"})
    assert _run_outcome(client, e, breakfast).status_code == 200
    after = client.get("/pools").json()[0]
    assert after["evidence"] == before["evidence"] + 1
    assert after["entropy_bits"] < before["entropy_bits"]
    demo = client.post("/demonstrations", json={"affordance": "carry", "actor": "human-teleop",
                                                 "environment": "breakfast", "tool": "Apple"})
    assert demo.status_code == 201
    regenerated = client.post("/hypotheses/generate", json={"affordances": ["carry"]}).json()
    assert regenerated["replayed_outcomes"] == {"carry": 1}


def _sse(text: str) -> list[dict]:
    import json as _json

    events = []
    for block in text.strip().split("\r\n\r\n" if "\r\n" in text else "\n\n"):
        fields = {}
        for line in block.splitlines():
            if line.startswith(":") or ":" not in line:
                continue
            name, _, value = line.partition(":")
            fields[name] = value.strip()
        if "event" in fields:
            events.append({"id": int(fields["id"]), "event": fields["event"],
                           "data": _json.loads(fields["data"])})
    return events


@pytest.mark.dialect
def test_events_report_the_loop_in_order(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    toy = _objects(client, "toy")
    [e] = client.post("/experiments/select", json={"environment": "toy"}).json()
    client.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"})
    _run_outcome(client, e, toy)
    response = client.get("/events", params={"limit": 5, "wait": 2})
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("text/event-stream")
    events = _sse(response.text)
    assert [x["event"] for x in events] == ["pool.changed", "experiment.proposed",
                                            "experiment.claimed", "experiment.outcome",
                                            "pool.changed"]
    assert events[1]["data"]["experiment"] == e["id"] and events[2]["data"]["actor"] == "pr2"
    ids = [x["id"] for x in events]
    assert ids == sorted(ids)
    # Resuming after an id, and filtering by kind.
    later = _sse(client.get("/events", params={"wait": 1},
                            headers={"Last-Event-ID": str(ids[2])}).text)
    assert [x["event"] for x in later] == ["experiment.outcome", "pool.changed"]
    outcomes = _sse(client.get("/events", params={"kind": "experiment.outcome", "wait": 1}).text)
    assert [x["event"] for x in outcomes] == ["experiment.outcome"]
    assert_problem(client.get("/events", params={"kind": "gossip"}), 422, "kind.0")


def test_cached_predictions_follow_every_outcome(client):
    """The per-process prediction cache is keyed by the beliefs' versions: an outcome, or
    a change to an object, is seen by the next prediction."""
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})

    def certainty(name):
        body = client.post("/predictions", json={"environment": "toy"}).json()
        return next(o for o in body["affordances"][0]["objects"] if o["name"] == name)["certainty"]

    first = certainty("Beach Ball")
    assert certainty("Beach Ball") == first
    toy = _objects(client, "toy")
    beach = next(i for i, o in toy.items() if o["name"] == "Beach Ball")
    [e] = client.post("/experiments/select", json={"environment": "toy"}).json()
    client.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"})
    client.post(f"/experiments/{e['id']}/outcome", json={"actor": "pr2", "success": False})
    assert certainty("Beach Ball") != first
    before = certainty("Beach Ball")
    # its 0.3 m give it large: small is kept only as an override
    edited = client.patch(f"/objects/{beach}", json={"properties": {"size": "small"},
                                                    "overrides": ["size"]})
    assert edited.status_code == 200, edited.text
    assert certainty("Beach Ball") != before


def test_cached_predictions_follow_the_schema_and_keep_their_shape(client):
    """A repeated body is answered from the cache only while the schema, the beliefs and
    the environment are unchanged; answers have the documented PredictRead shape."""
    from app.schemas.predictions import PredictRead

    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    first = client.post("/predictions", json={"environment": "toy"})
    again = client.post("/predictions", json={"environment": "toy"})
    assert first.content == again.content
    PredictRead.model_validate_json(first.content)
    size = next(c for c in client.get("/property-categories").json() if c["name"] == "size")
    changed = client.patch(f"/property-categories/{size['id']}", json={
        "values": [v["name"] for v in size["values"]] + ["gigantic"]})
    assert changed.status_code == 200, changed.text
    # The hypotheses were generated for the old schema: the same body now says so.
    assert_problem(client.post("/predictions", json={"environment": "toy"}), 409)


def test_predictions_request_body_is_documented(client):
    operation = client.get("/openapi.json").json()["paths"]["/predictions"]["post"]
    assert operation["requestBody"]["content"]["application/json"]["schema"] == {
        "$ref": "#/components/schemas/PredictIn"}
    schemas = client.get("/openapi.json").json()["components"]["schemas"]
    assert {"PredictIn", "AdHocObject"} <= set(schemas)
    assert schemas["PredictIn"]["properties"]["objects"]["anyOf"][0]["items"] == {
        "$ref": "#/components/schemas/AdHocObject"}


@pytest.mark.dialect
def test_claiming_the_next_experiment_is_a_post_that_a_retry_repeats(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    client.post("/experiments/select", json={"environment": "toy", "k": 2})
    key = {"Idempotency-Key": "claim-once"}
    first = client.post("/experiments/next", json={"actor": "pr2"}, headers=key)
    assert first.status_code == 200, first.text
    # The response was lost; the retry gets the same claim, and the other experiment
    # stays open.
    retry = client.post("/experiments/next", json={"actor": "pr2"}, headers=key)
    assert retry.status_code == 200 and retry.content == first.content
    other = client.post("/experiments/next", json={"actor": "pr2"})
    assert other.status_code == 200 and other.json()["id"] != first.json()["id"]
    assert client.post("/experiments/next", json={"actor": "pr2"}).status_code == 204
    assert_problem(client.post("/experiments/next", json={"actor": "human-teleop"},
                               headers=key), 422, "Idempotency-Key")
    assert_problem(client.post("/experiments/next", json={"actor": "nobody"}), 404, "actor")
    # A GET must not write: it says where claiming went.
    body = assert_problem(client.get("/experiments/next", params={"actor": "pr2"}), 405)
    assert "POST /experiments/next" in body["detail"]


def test_cached_environment_predictions_follow_every_change_to_its_objects(client):
    """An environment's answers are cached by its revision: adding, renaming, moving and
    deleting objects are each seen by the next prediction."""
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    env = client.post("/environments", json={"name": "shelf"}).json()
    other = client.post("/environments", json={"name": "bin"}).json()
    mug = {"size": "medium", "weight": "medium", "color": "white", "material": "ceramic",
           "rigidity": "hard", "concavity": "high", "surface": "smooth", "shape": "cylinder",
           "height": "raised"}

    def names():
        body = client.post("/predictions", json={"environment": "shelf"}).json()
        return [o["name"] for o in body["affordances"][0]["objects"]]

    assert names() == []
    made = client.post("/objects", json={"name": "Mug", "environment_id": env["id"],
                                         "properties": mug}).json()
    assert names() == ["Mug"]
    client.patch(f"/objects/{made['id']}", json={"name": "Cup"})
    assert names() == ["Cup"]
    client.patch(f"/objects/{made['id']}", json={"environment_id": other["id"]})
    assert names() == []
    client.patch(f"/objects/{made['id']}", json={"environment_id": env["id"]})
    assert names() == ["Cup"]
    assert client.delete(f"/objects/{made['id']}").status_code == 204
    assert names() == []


def test_schema_changes_count_a_revision(client, session):
    """Every change to the property schema counts one revision, which the predictions
    cache checks."""
    from sqlalchemy import select

    from graph.models import SchemaRevision

    def revision():
        session.expire_all()
        return session.scalars(select(SchemaRevision.revision)).one()

    start = revision()
    made = client.post("/property-categories", json={
        "name": "texture", "values": ["rough", "fine"], "default_value": "rough"})
    assert made.status_code == 201, made.text
    assert revision() == start + 1
    assert client.patch(f"/property-categories/{made.json()['id']}",
                        json={"values": ["rough", "fine", "grainy"]}).status_code == 200
    assert revision() == start + 2


def test_learning_progress_selects_from_the_recorded_experiments(client):
    """The fourth strategy reads its history from the finished experiments: after one
    outcome per affordance, the next choice names an object and an affordance."""
    client.post("/hypotheses/generate", json={"affordances": ["carry", "place"]})
    toy = _objects(client, "toy")
    for seed in range(3):
        [e] = client.post("/experiments/select", json={
            "environment": "toy", "strategy": "learning_progress", "seed": seed}).json()
        assert e["strategy"] == "learning_progress" and e["tool_id"] in toy
        client.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"})
        assert _run_outcome(client, e, toy).status_code == 200
    assert_problem(client.post("/experiments/select", json={
        "environment": "toy", "strategy": "curiosity"}), 422, "strategy")


def test_selection_leaves_out_cases_tried_max_trials_times(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    toy = _objects(client, "toy")
    [first] = client.post("/experiments/select", json={"environment": "toy",
                                                        "max_trials": 1}).json()
    assert client.post(f"/experiments/{first['id']}/claim",
                       json={"actor": "pr2"}).status_code == 200
    assert _run_outcome(client, first, toy).status_code == 200
    ranked = client.post("/experiments/select", json={"environment": "toy", "k": 15,
                                                       "max_trials": 1}).json()
    assert first["tool_id"] not in {e["tool_id"] for e in ranked}
    uncapped = client.post("/experiments/select", json={"environment": "toy", "k": 15,
                                                         "max_trials": None}).json()
    assert first["tool_id"] in {e["tool_id"] for e in uncapped}
    before = counts(client)
    for bad in (0, -1, "three"):
        assert_problem(client.post("/experiments/select", json={
            "environment": "toy", "max_trials": bad}), 422, "max_trials")
        assert_problem(client.post("/runs", json={"environment": "toy", "max_trials": bad}),
                       422, "max_trials")
    assert counts(client) == before


def test_a_run_tries_no_case_more_often_than_its_max_trials(client, sessions):
    """The worker's loop, in this process with the table executor: every case at most
    once, and the run stops by the rule (or the budget) instead of repeating one."""
    from app.schemas.runs import RunIn
    from app.services import runs as run_service
    from app.worker import execute_run

    client.post("/hypotheses/generate", json={})
    with sessions() as session:
        run_id = run_service.create_run(
            session=session, admission=run_service.Admission(max_active=1), data=RunIn(
            environment="toy", max_trials=1, max_experiments=40)).id
    assert execute_run(sessions, run_id) == "done"
    run = client.get(f"/runs/{run_id}").json()
    assert run["max_trials"] == 1 and run["experiments_done"] > 0
    page = client.get("/actions", params={"source": "experiment", "limit": 1000}).json()
    cases = Counter((a["affordance"], a["tool_id"], a["affected_id"]) for a in page["items"])
    assert sum(cases.values()) == run["experiments_done"]
    assert max(cases.values()) == 1


def test_a_table_run_tries_only_the_cases_its_labels_cover(client, sessions):
    """An environment calibrated on a sample of its pairs (as `akg generate-room` does)
    has labels for those only: a table run chooses among them and never asks the table
    for a case it cannot answer (which failed the run)."""
    from app.schemas.runs import RunIn
    from app.services import runs as run_service
    from app.worker import execute_run
    from graph.models import Affordance, Environment, GroundTruth, Object

    client.post("/hypotheses/generate", json={})
    with sessions() as session:
        toy = session.scalar(select(Environment).where(Environment.name == "toy"))
        rows = session.scalars(select(GroundTruth).join(Object, GroundTruth.tool_id == Object.id)
                               .where(Object.environment_id == toy.id,
                                      GroundTruth.affected_id.is_not(None))
                               .order_by(GroundTruth.id)).all()
        for row in rows[::3] + rows[1::3]:  # a third of the pairs keep their label
            session.delete(row)
        session.commit()
        labelled = {(session.get(Affordance, r.affordance_id).name, r.tool_id, r.affected_id)
                    for r in session.scalars(select(GroundTruth))}
        run_id = run_service.create_run(
            session=session, admission=run_service.Admission(max_active=1), data=RunIn(
            environment="toy", min_gain=0, max_experiments=30)).id
    assert execute_run(sessions, run_id) == "done"
    run = client.get(f"/runs/{run_id}").json()
    assert run["experiments_done"] == 30, run
    page = client.get("/actions", params={"source": "experiment", "limit": 1000}).json()
    tried = {(a["affordance"], a["tool_id"], a["affected_id"]) for a in page["items"]}
    assert any(affected is not None for _, _, affected in tried)
    assert tried <= labelled


@pytest.mark.dialect
def test_pool_counts_past_64_bits_are_stored_exactly(client):
    """Three more binary categories take the schema to 64 values: the power set (2^64)
    no longer fits a 64-bit integer, and generation still answers with it exactly."""
    for k in range(3):
        created(client.post("/property-categories", json={
            "name": f"extra{k}", "values": ["a", "b"], "default_value": "a"}))
    response = client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    assert response.status_code == 200, response.text
    [pool] = response.json()["pools"]
    assert pool["power_set"] == 2 ** 64
    assert client.get("/pools").json()[0]["power_set"] == 2 ** 64


def _weak_carry(tool) -> bool:
    return tool["weight"] == "light" and tool["size"] in ("small", "medium")


def test_outcomes_no_model_explains_grow_the_pool_online_as_a_replay_would(client, session):
    """A weaker robot: it carries only light objects (small or medium), where the toy
    demonstrations showed light and medium ones. No model of the demonstrations' pool says
    so, its best model soon makes more mistakes than ε allows, so the service grows the
    pool from demonstrations and outcomes (a "grown" point on the learning curve), the
    stored posterior still equals the learning core's replay of the evidence
    (learning.growth), and the grown pool's best model is the robot's."""
    assert client.post("/hypotheses/generate", json={"affordances": ["carry"]}).status_code == 200
    before = client.get("/pools").json()
    toy = _objects(client, "toy")
    # 3 of toy's 15 objects tell the robots apart: 5 mistakes in 40 outcomes are still
    # noise at ε = 0.05 (P = 0.14); 100 outcomes are not.
    for i in range(100):
        client.post("/experiments/select", json={"environment": "toy", "affordances": ["carry"],
                                                 "strategy": "random", "seed": i})
        claimed = client.post("/experiments/next", json={"actor": "pr2"})
        if claimed.status_code != 200:
            continue
        experiment = claimed.json()
        tool = toy[experiment["tool_id"]]["properties"]
        response = client.post(f"/experiments/{experiment['id']}/outcome", json={
            "actor": "pr2", "success": _weak_carry(tool)})
        assert response.status_code == 200, response.text
    curve = client.get("/pools/carry/tool/history").json()
    events = [point["event"] for point in (curve["items"] if "items" in curve else curve)]
    assert "grown" in events, events
    grown = next(p for p in client.get("/pools").json() if p["affordance"] == "carry")
    first = next(p for p in before if p["affordance"] == "carry")
    assert grown["consistent"] > first["consistent"]
    replayed, affordance = _replayed_posterior(session, "carry")
    stored = load(session, affordance).belief
    assert stored.space("tool").options == replayed.space("tool").options
    np.testing.assert_array_equal(stored.single.mistakes, replayed.single.mistakes)
    assert stored.grown_at == replayed.grown_at > 0
    best = stored.space("tool").model(int(np.argmax(stored.single.posterior())))
    assert best.constraints.get("weight") == ("light",), best.logic("carry")
