"""The gate before the body (issue 38, parts 2 and 3; D3, D4): the key is checked before
anything reads or parses the body, bodies without a key have a smaller cap, and made-up
keys are limited by address like requests without a key, while a robot whose key is
valid keeps working from the same address."""

from __future__ import annotations

import time

from app.auth import KeyCache, RateLimiter
from app.services.keys import create_key
from tests.factories import RED_CUBE, assert_problem, counts


def _limited(app, **limits) -> None:
    app.state.settings = app.state.settings.model_copy(update=limits)


def test_without_a_key_a_write_is_401_whatever_its_body_holds(client, anonymous):
    before = counts(client)
    for body in (b"{not json", b"[" * 5000, b'{"name": "fine"}'):
        assert_problem(anonymous.post("/environments", content=body,
                                      headers={"content-type": "application/json"}),
                       401, "Authorization")
    assert_problem(anonymous.post("/import", content=b"{" * 100),
                   401, "Authorization")
    assert counts(client) == before
    # with the key, the same malformed body is the body's fault
    assert_problem(client.post("/environments", content=b"{not json",
                               headers={"content-type": "application/json"}), 422, "body")


def test_bodies_without_a_key_have_a_smaller_cap(app, client, anonymous):
    _limited(app, max_anonymous_body_bytes=2048)
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    objects = [{"name": f"object {i}", "properties": RED_CUBE} for i in range(40)]
    refused = assert_problem(anonymous.post("/predictions", json={
        "objects": objects, "affordances": ["carry"]}), 413, "body")
    assert "AKG_MAX_ANONYMOUS_BODY_BYTES" in refused["detail"]
    small = anonymous.post("/predictions", json={"objects": objects[:2],
                                                 "affordances": ["carry"]})
    assert small.status_code == 200, small.text
    keyed = client.post("/predictions", json={"objects": objects, "affordances": ["carry"]})
    assert keyed.status_code == 200, keyed.text


def test_made_up_keys_are_limited_by_address_and_a_valid_key_goes_on(app, anonymous,
                                                                      session):
    robot = create_key(session=session, name="busy-robot", scopes=["read"]).secret
    as_robot = {"Authorization": f"Bearer {robot}"}
    app.state.key_cache = KeyCache(0.2)
    assert anonymous.get("/environments", headers=as_robot).status_code == 200
    app.state.rate_limiter = RateLimiter("5/minute")
    codes = [anonymous.get("/environments",
                           headers={"Authorization": f"Bearer made-up-{i}"}).status_code
             for i in range(8)]
    assert codes == [401] * 5 + [429] * 3, codes
    refused = anonymous.get("/environments", headers={"Authorization": "Bearer made-up-x"})
    assert_problem(refused, 429, "Authorization")
    assert int(refused.headers["retry-after"]) > 0
    # the robot's key was valid when last looked up: once the cache has let it go, it is
    # looked up again although its address is over the limit, and counted as itself
    time.sleep(0.3)
    assert anonymous.get("/environments", headers=as_robot).status_code == 200
