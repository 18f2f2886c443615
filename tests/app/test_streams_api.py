"""POST /demonstrations/stream: a recorded stream is segmented by the perception pipeline
and its actions recorded as demonstrations (or only returned with dry_run)."""

from __future__ import annotations

from pathlib import Path

import pytest

from graph.errors import InvalidReference
from tests.factories import assert_problem, counts

STREAM = (Path(__file__).parents[1] / "learning" / "streams"
          / "stack_red_cube_on_blue_cube.jsonl").read_text()
PARAMS = {"environment": "toy", "actor": "human-teleop"}


def _post(client, text, **params):
    return client.post("/demonstrations/stream", params={**PARAMS, **params},
                       content=text.encode(), headers={"Content-Type": "application/x-ndjson"})


def test_a_stream_becomes_a_demonstration(client):
    before = counts(client)
    dry = _post(client, STREAM, dry_run="true")
    assert dry.status_code == 201, dry.text
    [segment] = dry.json()["segments"]
    assert (segment["action"], segment["tool"], segment["affected"]) == (
        "stack", "Red Cube", "Blue Cube")
    assert dry.json()["recorded"] == [] and counts(client) == before
    recorded = _post(client, STREAM)
    [action_id] = recorded.json()["recorded"]
    action = client.get(f"/actions/{action_id}").json()
    assert action["source"] == "demonstration" and action["success"] is True
    assert action["effects"]["source"] == "stream"


def test_csv_streams_and_bad_streams(client):
    lines = ["t,gripper,force,Red Cube.x,Red Cube.y,Red Cube.z"]
    lines += [f"{k / 10},0.09,0,0.6,{-0.2 + 0.01 * k},0.65" for k in range(30)]
    moved = client.post("/demonstrations/stream", params={**PARAMS, "format": "csv",
                                                          "dry_run": "true"},
                        content="\n".join(lines).encode(), headers={"Content-Type": "text/csv"})
    assert moved.status_code == 201, moved.text
    before = counts(client)
    assert_problem(_post(client, '{"t": 0, "poses": {"Ghost": [0, 0, 0]}}'), 422,
                   "body.poses.Ghost")
    assert_problem(_post(client, '{"t": "soon", "poses": {}}'), 422, "line 1.t")
    assert_problem(_post(client, STREAM, environment="mars"), 404, "environment")
    bad = client.post("/demonstrations/stream", params=PARAMS, content=b"\xff\xfe",
                      headers={"Content-Type": "application/x-ndjson"})
    assert_problem(bad, 422, "body")
    assert counts(client) == before


def test_a_stream_with_its_id_is_counted_once(client):
    first = _post(client, STREAM, external_id="stack-demo-7")
    assert first.status_code == 201, first.text
    assert first.json()["external_ids"] == ["stack-demo-7"]
    [action_id] = first.json()["recorded"]
    assert client.get("/actions", params={"external_id": "stack-demo-7"}).json()["items"][0][
        "id"] == action_id
    before = counts(client)
    again = assert_problem(_post(client, STREAM, external_id="stack-demo-7"), 409,
                           "external_id")
    assert again["existing_id"] == action_id and counts(client) == before
    # a dry run says which ids the actions would get, and records nothing
    dry = _post(client, STREAM, external_id="stack-demo-8", dry_run="true").json()
    assert dry["external_ids"] == ["stack-demo-8"] and dry["recorded"] == []
    assert client.get("/actions", params={"external_id": "stack-demo-8"}).json()["total"] == 0


def test_a_stream_recorded_under_numbered_ids_is_refused_under_its_plain_id(client):
    # Recorded as a demonstration whose stream was then segmented into two actions.
    client.post("/demonstrations", json={"affordance": "stack", "tool": "Red Cube",
                                         "affected": "Blue Cube", "environment": "toy",
                                         "actor": "human-teleop", "external_id": "two-part#1"})
    before = counts(client)
    assert_problem(_post(client, STREAM, external_id="two-part"), 409, "external_id")
    assert counts(client) == before


def test_several_actions_of_one_stream_get_numbered_ids():
    from app.services.streams import external_ids

    assert external_ids("s", 1) == ["s"]
    assert external_ids("s", 3) == ["s#1", "s#2", "s#3"]
    assert external_ids(None, 2) == [None, None]
    # ids the actions could not be stored under are refused, naming the field
    assert external_ids("x" * 128, 1) == ["x" * 128]
    with pytest.raises(InvalidReference) as refused:
        external_ids("x" * 127, 2)
    assert refused.value.field == "external_id"
