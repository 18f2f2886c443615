"""The Neo4j idioms the reference documents (docs/reference.md, between the ``idioms``
markers) run as documented on the bundled data: those akg rewrites answer rows, those
Ladybug has no equivalent for answer 422 saying what to write instead."""

from __future__ import annotations

import re

import pytest

from app.config import PROJECT_ROOT

TEXT = (PROJECT_ROOT / "docs" / "reference.md").read_text()
SECTION = TEXT[TEXT.index("<!-- idioms -->"):TEXT.index("<!-- /idioms -->")]
ROWS = [[cell.strip() for cell in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        for line in SECTION.splitlines()[3:] if line.strip().startswith("|")]


def _example(cell: str) -> str:
    return cell.strip("`").replace("\\|", "|")


def test_the_table_covers_the_idioms_users_type():
    names = " ".join(row[0] for row in ROWS)
    for idiom in ("shortestPath", "allShortestPaths", "list comprehension", "map projection",
                  "reduce", "exists", "elementId", "datetime", "pattern comprehension",
                  "CALL { … }"):
        assert idiom in names, idiom


@pytest.mark.parametrize("row", ROWS, ids=[row[0].strip("`") for row in ROWS])
def test_each_documented_idiom_answers_as_documented(client, row):
    idiom, example, outcome = row
    answer = client.post("/cypher", json={"query": _example(example)})
    if outcome.startswith("422"):
        assert answer.status_code == 422, answer.text
        body = answer.json()
        assert body["type"].endswith("unsupported-cypher") and body["field"] == "query"
        assert "write" in body["detail"].lower() or "name the" in body["detail"].lower()
    else:
        assert answer.status_code == 200, (idiom, answer.text)
        assert answer.json()["rows"], idiom


def test_the_rewrites_answer_what_neo4j_would(client):
    def rows(query):
        answer = client.post("/cypher", json={"query": query})
        assert answer.status_code == 200, answer.text
        return answer.json()["rows"]

    assert rows("RETURN [x IN range(1, 5) WHERE x > 2 | x * 10] AS l") == [[[30, 40, 50]]]
    assert rows("RETURN [x IN [1, 2] | [y IN [1, 2, 3] WHERE y > 1 | y * 10]] AS l") == \
        [[[[20, 30], [20, 30]]]]
    assert rows("RETURN reduce(s = 0, x IN [1, 2, 3] | s + x) AS total") == [[6]]
    [[mug]] = rows("MATCH (o:Object {name: 'Bread'}) RETURN o")
    assert rows("MATCH (o:Object {name: 'Bread'}) RETURN elementId(o)") == [[mug["id"]]]
    assert rows("MATCH (o:Object {name: 'Bread'}) RETURN o{.name, kind: 'cup'} AS m") == \
        [[{"name": "Bread", "kind": "cup"}]]
    [[hops]] = rows("MATCH p = shortestPath((a:Object {name: 'Bread'})-[*]-"
                    "(b:Object {name: 'Apple'})) RETURN length(p)")
    assert hops == 2   # through a value both hold
    assert rows("MATCH (o:Object) WHERE exists(o.name) RETURN count(o)") == \
        rows("MATCH (o:Object) RETURN count(o)")
