"""Over HTTP, place, stack and insert presuppose carry: an outcome that failed before the
tool was let go is recorded but leaves their posterior alone (and a replay agrees), their
certainty is the product of both stages' votes in every answer that gives one, and
changing what an affordance presupposes reinterprets its evidence."""

from __future__ import annotations

import numpy as np
import pytest
from sqlalchemy import select, text

from app.services.evidence import rebuild_stale
from graph.beliefs import current_universe, load
from graph.learning_store import object_codes
from graph.models import Affordance, Belief, Object
from tests.app.test_evidence import _assert_replayed
from tests.factories import assert_problem


def _affordance(client, name):
    [row] = client.get("/affordances", params={"name": name}).json()["items"]
    return row


def _place_outcome(client, seed, effects, success=False):
    [e] = client.post("/experiments/select", json={
        "environment": "toy", "affordances": ["place"], "strategy": "random",
        "seed": seed}).json()
    assert client.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"}).status_code == 200
    done = client.post(f"/experiments/{e['id']}/outcome",
                       json={"actor": "pr2", "success": success, "effects": effects})
    assert done.status_code == 200, done.text
    return e, done.json()


def _row(session, name):
    session.expire_all()
    affordance = session.scalars(select(Affordance).where(Affordance.name == name)).one()
    return session.scalars(select(Belief).where(Belief.affordance_id == affordance.id)).one()


def _place_row(session):
    return _row(session, "place")


def test_the_bundled_affordances_presuppose_carry(client):
    assert _affordance(client, "carry")["presupposes"] is None
    for name in ("place", "stack", "insert"):
        assert _affordance(client, name)["presupposes"] == "carry"


def test_a_failure_before_the_release_is_recorded_but_leaves_the_posterior(client, session):
    client.post("/hypotheses/generate", json={})
    before = _place_row(session)
    version, weights = before.version, load(session, before.affordance).belief.model_weights()
    e, done = _place_outcome(client, 0, {"failure": "too_wide"})
    assert client.get(f"/experiments/{e['id']}").json()["status"] == "done"
    assert client.get(f"/actions/{done['action_id']}").json()["effects"] == {"failure": "too_wide"}
    after = _place_row(session)
    assert (after.version, after.evidence) == (version, 0)
    np.testing.assert_array_equal(load(session, after.affordance).belief.model_weights(), weights)
    # ... but it is a carry outcome: the tool was not carried.
    assert _row(session, "carry").evidence == 1
    assert {p["pool"] for p in done["pools"]} >= {"place/tool", "carry/tool"}
    assert [p["event"] for p in client.get("/pools/carry/tool/history").json()][-1] == "outcome"
    _assert_replayed(session, "place")
    _assert_replayed(session, "carry")
    # A failure after the release is evidence about place's models (and the tool was carried).
    _place_outcome(client, 1, {"failure": "rolled_off"})
    moved = _place_row(session)
    assert (moved.version, moved.evidence) == (version + 1, 1)
    assert _row(session, "carry").evidence == 2
    assert not np.array_equal(load(session, moved.affordance).belief.model_weights(), weights)
    # A failure that does not say when it happened tells carry nothing.
    _place_outcome(client, 2, {"failure": "not_done"})
    assert (_place_row(session).evidence, _row(session, "carry").evidence) == (2, 2)
    _assert_replayed(session, "place")
    _assert_replayed(session, "carry")
    # Regenerating replays the same evidence, counted once.
    again = client.post("/hypotheses/generate", json={"affordances": ["place", "carry"]}).json()
    assert again["replayed_outcomes"] == {"place": 2, "carry": 2}
    _assert_replayed(session, "carry")


def test_an_attempt_never_made_is_recorded_and_moves_no_posterior(client, session):
    client.post("/hypotheses/generate", json={})
    before = {name: (_row(session, name).version, _row(session, name).evidence)
              for name in ("place", "carry")}
    e, done = _place_outcome(client, 0, {"failure": "not_attempted",
                                         "reason": "no room on the tray"})
    assert client.get(f"/experiments/{e['id']}").json()["status"] == "done"
    assert client.get(f"/actions/{done['action_id']}").json()["success"] is False
    assert {name: (_row(session, name).version, _row(session, name).evidence)
            for name in ("place", "carry")} == before
    _assert_replayed(session, "place")
    _assert_replayed(session, "carry")
    # A carry experiment never made moves carry's posterior no more than place's.
    [c] = client.post("/experiments/select", json={
        "environment": "toy", "affordances": ["carry"], "strategy": "random"}).json()
    client.post(f"/experiments/{c['id']}/claim", json={"actor": "pr2"})
    assert client.post(f"/experiments/{c['id']}/outcome", json={
        "actor": "pr2", "success": False,
        "effects": {"failure": "not_attempted"}}).status_code == 200
    assert (_row(session, "carry").version, _row(session, "carry").evidence) == before["carry"]
    _assert_replayed(session, "carry")


def test_certainty_is_carry_times_the_stage_after_it_everywhere(client, session):
    client.post("/hypotheses/generate", json={})
    for i in range(3):  # move carry's posterior off its prior
        [e] = client.post("/experiments/select", json={
            "environment": "toy", "affordances": ["carry"], "strategy": "random",
            "seed": i}).json()
        client.post(f"/experiments/{e['id']}/claim", json={"actor": "pr2"})
        client.post(f"/experiments/{e['id']}/outcome", json={"actor": "pr2", "success": i == 0})
    objects = session.scalars(select(Object).join(Object.environment)
                              .where(Object.environment.has(name="toy")).order_by(Object.id)).all()
    codes = object_codes(current_universe(session), objects)
    carry = load(session, _place_row(session).affordance.presupposes).belief.vote(codes)
    place = load(session, _place_row(session).affordance).belief.vote(codes)
    assert np.ptp(carry) > 0
    expected = dict(zip((o.name for o in objects), (carry * place).tolist()))
    answer = client.post("/predictions", json={"environment": "toy",
                                               "affordances": ["place"]}).json()
    [only] = answer["affordances"]
    for item in only["objects"]:
        assert item["certainty"] == pytest.approx(expected[item["name"]], abs=1e-12)
    # The evaluation scores the same certainty.
    labels = [{"affordance": "place", "tool": o.name, "label": True} for o in objects]
    scored = client.post("/evaluations", json={"environment": "toy", "labels": labels,
                                               "threshold": 0.33}).json()
    [result] = scored["results"]
    assert result["true_positive"] == sum(v >= 0.33 for v in expected.values())


def test_presupposing_nothing_reinterprets_the_evidence(client, session):
    client.post("/hypotheses/generate", json={})
    _place_outcome(client, 0, {"failure": "too_wide"})
    assert _place_row(session).evidence == 0
    place = _affordance(client, "place")
    changed = client.patch(f"/affordances/{place['id']}", json={"presupposes": None})
    assert changed.status_code == 200, changed.text
    assert changed.json()["presupposes"] is None
    assert _place_row(session).evidence == 1  # the too-wide failure now counts
    assert _row(session, "carry").evidence == 0  # and is no longer carry's
    assert [p["event"] for p in client.get("/pools/place/tool/history").json()][-1] == "corrected"
    _assert_replayed(session, "place")
    _assert_replayed(session, "carry")
    back = client.patch(f"/affordances/{place['id']}", json={"presupposes": "carry"})
    assert back.json()["presupposes"] == "carry" and _place_row(session).evidence == 0
    assert _row(session, "carry").evidence == 1


def test_bad_presuppositions_are_refused_and_change_nothing(client):
    place, carry, stack = (_affordance(client, n) for n in ("place", "carry", "stack"))
    assert_problem(client.patch(f"/affordances/{place['id']}", json={"presupposes": "fly"}),
                   404, "presupposes")
    assert_problem(client.patch(f"/affordances/{place['id']}", json={"presupposes": "stack"}),
                   422, "presupposes")  # two roles
    assert_problem(client.patch(f"/affordances/{carry['id']}", json={"presupposes": "carry"}),
                   422, "presupposes")  # itself
    assert_problem(client.patch(f"/affordances/{carry['id']}", json={"presupposes": "place"}),
                   422, "presupposes")  # place presupposes carry: one level deep
    assert_problem(client.patch(f"/affordances/{carry['id']}", json={"roles": ["tool", "affected"]}),
                   409, "roles")
    assert_problem(client.post("/affordances", json={"name": "pour", "roles": ["tool"],
                                                     "presupposes": "insert"}), 422, "presupposes")
    assert client.get("/affordances", params={"name": "pour"}).json()["total"] == 0
    assert _affordance(client, "carry")["presupposes"] is None
    assert _affordance(client, "stack")["presupposes"] == "carry"
    made = client.post("/affordances", json={"name": "pour", "roles": ["tool"],
                                             "presupposes": "carry"})
    assert made.status_code == 201, made.text
    assert made.json()["presupposes"] == "carry"
    assert_problem(client.delete(f"/affordances/{stack['id']}"), 409)


def test_migrating_a_store_rebuilds_beliefs_that_counted_failures_before_the_release(
        client, session):
    """A store from before presuppositions replayed every failure: `akg migrate` rebuilds
    the beliefs whose outcome count differs from what the evidence gives now."""
    client.post("/hypotheses/generate", json={})
    session.execute(text("UPDATE affordance SET presupposes_id = NULL"))
    session.commit()
    _place_outcome(client, 0, {"failure": "slipped"})
    assert _place_row(session).evidence == 1  # counted, as an earlier release did
    session.execute(text("UPDATE affordance SET presupposes_id = "
                         "(SELECT id FROM affordance WHERE name_key = 'carry') "
                         "WHERE name_key IN ('place', 'stack', 'insert')"))
    session.commit()
    session.expire_all()
    # place no longer counts the slip; carry now does (the tool was not carried).
    assert rebuild_stale(session=session) == ["carry", "place"]
    assert (_place_row(session).evidence, _row(session, "carry").evidence) == (0, 1)
    _assert_replayed(session, "place")
    _assert_replayed(session, "carry")
    assert rebuild_stale(session=session) == []
