"""API keys and scopes (issue 16, point 1 and test 5): who may do what, answered 401 / 403
as problems; robot keys act only as their actor; idempotency keys are each caller's own.

The authorisation matrix is generated from the OpenAPI document, so a new route cannot
be forgotten: it must appear in ``EXPECTED`` below, with the scope it should need.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from app.auth import KeyCache
from app.services.keys import create_key, ensure_local_key, find_key, revoke_key
from graph.models import Actor
from tests.factories import assert_problem

#: Every operation and the scope it must need (app.auth). Written by hand, on purpose:
#: the test compares it with what the app says and does.
EXPECTED = {
    ("GET", "/health"): "public", ("GET", "/ready"): "public",
    ("POST", "/predictions"): "read", ("POST", "/cypher"): "read",
    ("POST", "/evaluations"): "read", ("GET", "/auth/me"): "read",
    ("POST", "/equivalences"): "read",
    ("POST", "/experiments/next"): "robot",
    ("POST", "/experiments/{experiment_id}/claim"): "robot",
    ("POST", "/experiments/{experiment_id}/outcome"): "robot",
    ("POST", "/experiments/select"): "write",
    ("POST", "/object-requests/{experiment_id}/fulfil"): "write",
    ("POST", "/import"): "admin",
    **{("DELETE", path): "admin" for path in (
        "/property-categories/{category_id}", "/environments/{environment_id}",
        "/objects/{object_id}", "/affordances/{affordance_id}", "/actors/{actor_id}",
        "/actions/{action_id}", "/networks/{network_id}")},
    **{("GET", path): "read" for path in (
        "/experiments", "/experiments/{experiment_id}", "/experiments/{experiment_id}/snapshots",
        "/experiments/{experiment_id}/snapshots/{kind}", "/property-categories",
        "/property-categories/{category_id}", "/environments", "/environments/{environment_id}",
        "/objects", "/objects/{object_id}", "/affordances", "/affordances/{affordance_id}",
        "/actors", "/actors/{actor_id}", "/actions", "/actions/{action_id}", "/pools",
        "/pools/{affordance}/{role}/models", "/pools/{affordance}/{role}/history",
        "/ground-truth", "/runs", "/runs/{run_id}", "/plans", "/plans/{plan_id}",
        "/plans/{plan_id}/pddl", "/cypher", "/export", "/reports", "/reports/{name}/{file}",
        "/events", "/metrics", "/networks", "/networks/{network_id}",
        "/environments/{environment_id}/surfaces", "/surfaces/{surface_id}/place-density",
        "/objects/{object_id}/grasp-density", "/object-requests",
        "/object-requests/{experiment_id}")},
    **{(method, path): "write" for method, path in (
        ("POST", "/property-categories"), ("PATCH", "/property-categories/{category_id}"),
        ("POST", "/environments"), ("PATCH", "/environments/{environment_id}"),
        ("POST", "/objects"), ("POST", "/objects/bulk"), ("PATCH", "/objects/{object_id}"),
        ("POST", "/affordances"), ("PATCH", "/affordances/{affordance_id}"),
        ("POST", "/actors"), ("PATCH", "/actors/{actor_id}"), ("POST", "/actions"),
        ("PATCH", "/actions/{action_id}"), ("POST", "/demonstrations"),
        ("POST", "/demonstrations/stream"), ("POST", "/hypotheses/generate"),
        ("PUT", "/ground-truth"), ("POST", "/runs"), ("POST", "/runs/{run_id}/cancel"),
        ("POST", "/runs/{run_id}/resume"), ("POST", "/plans"), ("POST", "/plans/{plan_id}/execute"),
        ("POST", "/plans/{plan_id}/cancel"), ("POST", "/networks"))},
}
#: What each kind of caller may do, by scope.
MAY = {
    "anonymous": {"public", "read"},          # read_access = open, the default
    "read": {"public", "read"},
    "robot A": {"public", "read", "robot"},
    "robot B": {"public", "read", "robot"},
    "write": {"public", "read", "robot", "write"},
    "admin": {"public", "read", "robot", "write", "admin"},
}
#: Path parameters that name something that exists in the bundled store.
PARAMS = {"affordance": "carry", "role": "tool", "kind": "before", "name": "none",
          "file": "report.md", "surface_id": "breakfast.tray"}


@pytest.fixture
def keys(session) -> dict[str, str]:
    """A key of each kind (rolled back with the test); robot B acts as a second robot."""
    session.add(Actor(name="pr2-b", kind="robot", embodiment="pr2-right-arm"))
    session.commit()
    made = {"read": create_key(session=session, name="t-read", scopes=["read"]),
            "robot A": create_key(session=session, name="t-robot-a", scopes=["robot"],
                                  actor="pr2"),
            "robot B": create_key(session=session, name="t-robot-b", scopes=["robot"],
                                  actor="pr2-b"),
            "write": create_key(session=session, name="t-write", scopes=["write"]),
            "admin": create_key(session=session, name="t-admin", scopes=["admin"])}
    return {who: issued.secret for who, issued in made.items()}


def _as(client: TestClient, secret: str | None) -> dict[str, str]:
    return {"Authorization": f"Bearer {secret}"} if secret else {}


def _operations(client: TestClient) -> Iterator[tuple[str, str, str]]:
    for path, operations in client.get("/openapi.json").json()["paths"].items():
        for method, operation in operations.items():
            yield method.upper(), path, operation["x-akg-scope"]


def test_every_operation_declares_the_scope_the_table_expects(anonymous):
    declared = {(m, p): scope for m, p, scope in _operations(anonymous)}
    missing = sorted(set(declared) - set(EXPECTED))
    assert not missing, f"operations without an expected scope in this test: {missing}"
    assert sorted(set(EXPECTED) - set(declared)) == []
    differ = {op: (declared[op], EXPECTED[op]) for op in declared if declared[op] != EXPECTED[op]}
    assert differ == {}


@pytest.mark.sim
def test_the_authorisation_matrix_has_no_cell_that_differs(anonymous, keys, capsys):
    """Every operation x (anonymous, read, robot A, robot B, write, admin): refused with
    401 (no key) or 403 (a key without the scope) exactly where the table says, and let
    through (any other answer) everywhere else."""
    callers = {"anonymous": None, **keys}
    # the callers that may not act go first: what the others change cannot hide a refusal
    order = sorted(callers, key=lambda who: len(MAY[who]))
    cells, differ = 0, []
    for method, path, scope in sorted(_operations(anonymous), key=lambda o: o[0] == "DELETE"):
        url = re.sub(r"\{(\w+)\}", lambda m: PARAMS.get(m.group(1), "1"), path)
        if path == "/events":
            continue  # an endless stream: tests/app/test_auth.py::test_the_event_stream...
        for who in order:
            answer = anonymous.request(method, url, headers=_as(anonymous, callers[who]),
                                       json=None if method in ("GET", "DELETE") else {})
            allowed = scope in MAY[who]
            expected = None if allowed else (401 if who == "anonymous" else 403)
            got = answer.status_code if answer.status_code in (401, 403) else None
            cells += 1
            if got != expected:
                differ.append((method, path, who, answer.status_code, answer.text[:120]))
            elif expected is not None:
                assert_problem(answer, expected, field="Authorization")
    with capsys.disabled():
        print(f"\nauthorisation matrix: {cells} cells, {len(differ)} differ")
    assert differ == []


def test_the_event_stream_needs_read(app, keys):
    app.state.settings = app.state.settings.model_copy(update={"read_access": "key"})
    with TestClient(app) as anonymous:
        assert_problem(anonymous.get("/events"), 401, field="Authorization")
        assert anonymous.get("/health").status_code == 200


def test_closed_reads_need_a_key_and_open_ones_do_not(app, keys):
    with TestClient(app) as anonymous:
        assert anonymous.get("/environments").status_code == 200
        me = anonymous.get("/auth/me").json()
        assert me == {"name": "anonymous", "authenticated": False, "scopes": ["read"],
                      "actor": None, "read_access": "open"}
        app.state.settings = app.state.settings.model_copy(update={"read_access": "key"})
        refused = assert_problem(anonymous.get("/environments"), 401, field="Authorization")
        assert "read" in refused["detail"]
        assert anonymous.get("/environments", headers=_as(anonymous, keys["read"])).status_code == 200
        assert anonymous.post("/predictions", json={"environment": "toy"}).status_code == 401


def test_a_bad_key_is_401_even_where_none_is_needed(anonymous, keys):
    """A client that sends a key wants it checked: an unknown or revoked one is 401 with
    WWW-Authenticate, also on reads that are open."""
    for secret in ("akg_unknown", "not-even-a-key"):
        answer = anonymous.get("/environments", headers=_as(anonymous, secret))
        assert_problem(answer, 401, field="Authorization")
        assert answer.headers["www-authenticate"].startswith("Bearer")
    assert anonymous.get("/environments", headers={"X-API-Key": keys["read"]}).status_code == 200


def test_a_revoked_key_is_refused_once_the_cache_forgets_it(app, anonymous, keys, session):
    """Each process trusts a look-up for key_cache_seconds (here 0.3 s), no longer."""
    app.state.key_cache = KeyCache(0.3)
    headers = _as(anonymous, keys["write"])
    assert anonymous.post("/environments", json={"name": "kept"}, headers=headers).status_code == 201
    revoke_key(session=session, name="t-write")
    assert find_key(session, keys["write"]) is None
    time.sleep(0.4)
    assert_problem(anonymous.post("/environments", json={"name": "not-kept"}, headers=headers),
                   401, field="Authorization")
    assert anonymous.get("/environments", params={"name": "not-kept"}).json()["total"] == 0


def test_a_refused_write_changes_nothing(anonymous, keys):
    """401/403 come before the body is looked at: a bad body from the wrong caller is not
    validated (422) and nothing is stored."""
    before = anonymous.get("/environments").json()["total"]
    assert_problem(anonymous.post("/environments", json={"name": "x"}), 401)
    assert_problem(anonymous.post("/environments", json={"bogus": 1},
                                  headers=_as(anonymous, keys["read"])), 403)
    assert_problem(anonymous.delete("/environments/1", headers=_as(anonymous, keys["write"])),
                   403, field="Authorization")
    assert anonymous.get("/environments").json()["total"] == before


def _claimed(anonymous, keys, who: str) -> dict:
    admin = _as(anonymous, keys["admin"])
    assert anonymous.post("/hypotheses/generate", json={"affordances": ["carry"]},
                          headers=admin).status_code == 200
    [experiment] = anonymous.post("/experiments/select", json={
        "environment": "toy", "affordances": ["carry"], "strategy": "random"},
        headers=admin).json()
    actor = {"robot A": "pr2", "robot B": "pr2-b"}[who]
    claimed = anonymous.post(f"/experiments/{experiment['id']}/claim", json={"actor": actor},
                             headers=_as(anonymous, keys[who]))
    assert claimed.status_code == 200, claimed.text
    return claimed.json()


def test_a_robot_key_acts_only_as_its_actor_on_what_it_claimed(anonymous, keys):
    experiment = _claimed(anonymous, keys, "robot A")
    a, b = _as(anonymous, keys["robot A"]), _as(anonymous, keys["robot B"])
    outcome = f"/experiments/{experiment['id']}/outcome"
    # B may not speak for A, nor claim in A's name
    body = assert_problem(anonymous.post(outcome, json={"actor": "pr2", "success": True},
                                         headers=b), 403, field="actor")
    assert "pr2-b" in body["detail"]
    assert_problem(anonymous.post("/experiments/next", json={"actor": "pr2"}, headers=b),
                   403, field="actor")
    # as itself, B may not post for an experiment A claimed
    assert_problem(anonymous.post(outcome, json={"actor": "pr2-b", "success": True},
                                  headers=b), 409, field="actor")
    # mass assignment: fields the outcome does not take are refused, not ignored
    for extra in ({"weight": 1.0}, {"status": "done"}, {"claimed_by": "pr2-b"}):
        assert_problem(anonymous.post(outcome, json={"actor": "pr2", "success": True, **extra},
                                      headers=a), 422)
    done = anonymous.post(outcome, json={"actor": "pr2", "success": True}, headers=a)
    assert done.status_code == 200, done.text
    assert done.json()["experiment"]["status"] == "done"
    # a write key speaks for any actor (the lab's scripts, the run worker's equal)
    assert anonymous.post("/experiments/next", json={"actor": "pr2-b"},
                          headers=_as(anonymous, keys["write"])).status_code in (200, 204)


def test_mass_assignment_on_runs_and_objects_is_refused(anonymous, keys):
    admin = _as(anonymous, keys["admin"])
    for path, body in (("/runs", {"environment": "toy", "status": "done"}),
                       ("/runs", {"environment": "toy", "experiments_done": 50}),
                       ("/environments", {"name": "e", "id": 7}),
                       ("/actors", {"name": "x", "kind": "robot", "api_key_id": 1})):
        assert_problem(anonymous.post(path, json=body, headers=admin), 422)


def test_idempotency_keys_are_each_callers_own(anonymous, keys, session):
    """The same Idempotency-Key from two robots names two requests: B's use neither
    replays A's answer nor is refused because A used it."""
    session.add(Actor(name="pr2-c", kind="robot", embodiment="pr2-right-arm"))
    session.commit()
    admin = _as(anonymous, keys["admin"])
    assert anonymous.post("/hypotheses/generate", json={"affordances": ["carry"]},
                          headers=admin).status_code == 200
    assert anonymous.post("/experiments/select", json={
        "environment": "toy", "affordances": ["carry"], "k": 2}, headers=admin).status_code == 201
    same = {"Idempotency-Key": "claim-1"}
    a = anonymous.post("/experiments/next", json={"actor": "pr2"},
                       headers={**_as(anonymous, keys["robot A"]), **same})
    again = anonymous.post("/experiments/next", json={"actor": "pr2"},
                           headers={**_as(anonymous, keys["robot A"]), **same})
    b = anonymous.post("/experiments/next", json={"actor": "pr2-b"},
                       headers={**_as(anonymous, keys["robot B"]), **same})
    assert a.status_code == b.status_code == 200, (a.text, b.text)
    assert again.content == a.content                       # A's retry: A's answer
    assert b.json()["id"] != a.json()["id"]                 # B: a claim of its own
    assert b.json()["claimed_by"] == "pr2-b"


def test_keys_are_stored_hashed_and_names_are_never_reused(session, keys):
    from graph.errors import DuplicateNode
    from graph.models import ApiKey

    stored = session.query(ApiKey).filter_by(name="t-admin").one()
    assert keys["admin"] not in (stored.secret_hash, stored.prefix)
    assert stored.prefix == keys["admin"][:12] and len(stored.secret_hash) == 64
    revoke_key(session=session, name="t-admin")
    with pytest.raises(DuplicateNode):
        create_key(session=session, name="T-Admin", scopes=["read"])


@pytest.mark.parametrize("scopes, actor, field", [
    ([], None, "scopes"), (["root"], None, "scopes"), (["robot"], None, "actor"),
    (["write"], "pr2", "actor")])
def test_bad_key_settings_name_their_field(session, scopes, actor, field):
    from app.exceptions import InvalidSetting

    with pytest.raises(InvalidSetting) as raised:
        create_key(session=session, name="bad", scopes=scopes, actor=actor)
    assert raised.value.field == field


def test_the_local_key_is_made_once_and_remade_for_another_store(session, tmp_path):
    path = tmp_path / "var" / "local-admin.key"
    secret, made = ensure_local_key(session=session, path=path)
    assert made and path.stat().st_mode & 0o777 == 0o600
    assert ensure_local_key(session=session, path=path) == (secret, False)
    path.write_text("akg_from-another-store\n")
    other, made = ensure_local_key(session=session, path=path)
    assert made and other != secret and find_key(session, secret) is None
    assert "admin" in find_key(session, other).scopes
