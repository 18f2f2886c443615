"""The event stream's resume header is bounded before the stream starts."""

from __future__ import annotations

import pytest

from app.schemas.common import MAX_ID
from tests.factories import assert_problem

pytestmark = pytest.mark.dialect


# 2**31 overflowed PostgreSQL's integer id and 2**63 SQLite's: both answered 200, then the
# stream aborted with a traceback.
@pytest.mark.parametrize("value", [str(MAX_ID + 1), str(2**63), "9" * 20])
def test_last_event_id_beyond_the_id_range_is_422(client, value):
    response = client.get("/events", params={"wait": 0.1}, headers={"Last-Event-ID": value})
    body = assert_problem(response, 422, "Last-Event-ID")
    assert str(MAX_ID) in body["detail"]


@pytest.mark.parametrize("value", ["x1", "-1", "9" * 21])
def test_malformed_last_event_id_is_422(client, value):
    assert_problem(client.get("/events", headers={"Last-Event-ID": value}), 422, "Last-Event-ID")


def test_last_event_id_at_the_bound_streams(client):
    response = client.get("/events", params={"wait": 0.1}, headers={"Last-Event-ID": str(MAX_ID)})
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("text/event-stream")
