"""JSON bodies nested deeper than the bound answer 422 before anything parses them
(issue 38, part 5): Python's parser recursed and ``POST /import`` with 1,000 levels
answered 500. The depth is found without parsing: checked here against a parse."""

from __future__ import annotations

import json
import random

import pytest

from app.bounds import MAX_JSON_DEPTH
from app.json_depth import json_depth
from tests.factories import RED_CUBE, assert_problem, counts, environment

DEEP = "[" * 1000 + "]" * 1000


def _depth(value) -> int:
    if isinstance(value, list):
        return 1 + max(map(_depth, value), default=0)
    if isinstance(value, dict):
        return 1 + max(map(_depth, value.values()), default=0)
    return 0


def _document(rng: random.Random, depth: int):
    if depth == 0 or rng.random() < 0.2:
        return rng.choice([1, -2.5, None, True, "plain", '[{"quoted', 'a\\"]}[', "\u00e9[", ""])
    if rng.random() < 0.5:
        return [_document(rng, depth - 1) for _ in range(rng.randint(0, 3))]
    return {rng.choice(["k", "[", '"}', "\\"]) + str(i): _document(rng, depth - 1)
            for i in range(rng.randint(0, 3))}


def test_the_depth_without_parsing_is_the_depth_of_the_parse():
    rng = random.Random(5)
    for _ in range(500):
        document = _document(rng, rng.randint(0, 12))
        for text in (json.dumps(document), json.dumps(document, ensure_ascii=False, indent=1)):
            assert json_depth(text.encode()) == _depth(document), text


@pytest.mark.parametrize("path, body, content_type", [
    ("/import", DEEP, "application/json"),
    ("/objects", '{"name": "X", "environment_id": 1, "properties": {}, "attributes": {"a": '
     + DEEP + "}}", "application/json"),
    ("/cypher", '{"query": "RETURN $a", "parameters": {"a": ' + DEEP + "}}", "application/json"),
    ("/demonstrations", '{"a": 1}\n' + DEEP + "\n", "application/x-ndjson"),
    ("/predictions", '{"environment": "toy", "objects": ' + DEEP + "}", "application/json"),
])
def test_a_body_nested_past_the_bound_is_422_and_changes_nothing(client, path, body,
                                                                  content_type):
    before = counts(client)
    problem = assert_problem(client.post(path, content=body,
                                         headers={"content-type": content_type}), 422, "body")
    assert str(MAX_JSON_DEPTH) in problem["detail"]
    assert counts(client) == before


def test_a_body_within_the_bound_reaches_the_route(client):
    """At the bound the gate lets it through: the route's own check answers (attributes
    nest at most 32 levels), naming its field."""
    env = environment(client)
    nested = json.loads("[" * (MAX_JSON_DEPTH - 2) + "]" * (MAX_JSON_DEPTH - 2))
    assert_problem(client.post("/objects", json={
        "name": "X", "environment_id": env["id"], "properties": RED_CUBE,
        "attributes": {"a": nested}}), 422, "attributes")
    made = client.post("/objects", json={"name": "Y", "environment_id": env["id"],
                                         "properties": RED_CUBE, "attributes": {"a": [[1]]}})
    assert made.status_code == 201, made.text
