"""The reference docs stay true: every label and relationship type of the projection is
documented and each example query runs on the bundled data; the stream format's
examples are read by the perception pipeline."""

from __future__ import annotations

import re

import pytest

from app.config import PROJECT_ROOT
from graph.cypher.schema import NODE_TABLES, REL_TABLES
from learning.perception import read_csv, read_jsonl, segment

DOCS = PROJECT_ROOT / "docs"


def _blocks(name: str, language: str) -> list[str]:
    text = (DOCS / name).read_text()
    return [b.strip() for b in re.findall(rf"^```{language}\n(.*?)^```", text, re.M | re.S)]


def test_every_label_property_and_relationship_type_is_documented():
    text = (DOCS / "graph-schema.md").read_text()
    for label, columns in NODE_TABLES.items():
        row = next((line for line in text.splitlines() if line.startswith(f"| `{label}` |")),
                   None)
        assert row is not None, label
        for name, _ in columns:
            assert f"`{name}`" in row, (label, name)
    for kind in REL_TABLES:
        assert re.search(rf"^### .*`{kind}", text, re.M), kind


def test_each_example_query_answers_on_the_bundled_data(client):
    queries = _blocks("graph-schema.md", "cypher")
    assert len(queries) >= len(REL_TABLES) - 1     # TOOL and AFFECTED share one
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    for query in queries:
        answer = client.post("/cypher", json={"query": query})
        assert answer.status_code == 200, (query, answer.text)
        assert set(answer.json()) >= {"columns", "rows"}


def test_the_stream_examples_are_read_and_segmented():
    [jsonl] = _blocks("streams.md", "jsonl")
    stream = read_jsonl(jsonl.splitlines())
    assert len(stream.samples) == 3 and stream.dimensions["Red Cube"] == (0.05, 0.05, 0.05)
    assert stream.has_gripper
    [csv] = _blocks("streams.md", "csv")
    tracked = read_csv(csv)
    assert len(tracked.samples) == 4 and tracked.samples[2].poses == {}
    segment(stream)   # too short to be an action, but a stream the pipeline reads


@pytest.mark.parametrize("name", ["streams.md", "graph-schema.md", "model-semantics.md"])
def test_the_files_and_routes_the_docs_name_exist(name, client):
    text = (DOCS / name).read_text()
    for path in re.findall(r"`((?:learning|graph|app|sim|planner|data|tests)/[\w/.-]+)`", text):
        assert (PROJECT_ROOT / path).exists(), path
    templates = [re.compile(re.sub(r"\{[^}]+\}", "[^/]+", p) + "$")
                 for p in client.get("/openapi.json").json()["paths"]]
    for route in re.findall(r"`(?:GET|POST) (/[\w/{}.-]+)", text):
        assert any(t.match(route) for t in templates), route
