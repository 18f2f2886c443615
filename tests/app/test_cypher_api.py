"""POST /cypher: a catalog of the paper's kind of questions, answered from the projection
and checked against the REST API's answers; guards that refuse writes however they are
spelled and leave store and projection unchanged; parameters that stay values; timeout,
row cap and bounded patterns; the projection following the store."""

from __future__ import annotations

from collections import Counter

import pytest
from sqlalchemy import func, select

from graph import beliefs
from graph.models import Action, Experiment, Model, Object
from tests.factories import assert_problem

pytestmark = pytest.mark.dialect


@pytest.fixture(autouse=True)
def _fresh_beliefs():
    beliefs._CACHE.clear()


def _cypher(client, query, **body):
    answer = client.post("/cypher", json={"query": query, **body})
    assert answer.status_code == 200, answer.text
    return answer.json()


def _models(client, affordance, role):
    page = client.get(f"/pools/{affordance}/{role}/models", params={"limit": 1000}).json()
    assert page["total"] <= 1000
    floor = client.app.state.settings.cypher_model_floor
    return [m for m in page["items"] if m["weight"] >= floor]


@pytest.mark.learned
def test_catalog_of_questions_answers_as_the_rest_api_does(client, sessions):

    # The carry models that require weight=light, with their weights.
    expected = sorted((m["logic"], m["weight"]) for m in _models(client, "carry", "tool")
                      if "light" in m["requires"].get("weight", []))
    got = _cypher(client, """
        MATCH (m:Model)-[r:MODEL_OF]->(:Affordance {name: 'carry'}),
              (m)-[:REQUIRES]->(:PropertyValue {name: 'light', category: 'weight'})
        RETURN m.logic, r.weight""")
    assert expected, "toy learning leaves carry models that require weight=light"
    assert sorted((l, pytest.approx(w, rel=1e-12)) for l, w in got["rows"]) == expected

    # Breakfast objects whose stack certainty exceeds 0.5.
    votes = client.post("/predictions", json={"environment": "breakfast",
                                               "affordances": ["stack"]}).json()
    expected = sorted(o["name"] for o in votes["affordances"][0]["objects"]
                      if o["certainty"] > 0.5)
    got = _cypher(client, """
        MATCH (o:Object)-[:IN]->(:Environment {name: $env})
        WHERE o.certainty_stack > $at RETURN o.name ORDER BY o.name""",
                  parameters={"env": "breakfast", "at": 0.5})
    assert expected and len(expected) < len(votes["affordances"][0]["objects"])
    assert [r[0] for r in got["rows"]] == expected

    # Failed experiment actions per robot.
    failed = client.get("/actions", params={"source": "experiment", "success": False,
                                            "limit": 1000}).json()
    assert failed["total"] > 0
    expected = sorted(Counter(a["actor"] for a in failed["items"]).items())
    got = _cypher(client, """
        MATCH (a:Action {source: 'experiment', success: false})-[:PERFORMED_BY]->
              (r:Actor {kind: 'robot'})
        RETURN r.name, count(a) ORDER BY r.name""")
    assert [tuple(r) for r in got["rows"]] == expected
    # ... and each is the result of an experiment that tested its affordance.
    got = _cypher(client, """
        MATCH (x:Experiment)-[:RESULTED_IN]->(a:Action {success: false})-[:INSTANCE_OF]->(f),
              (x)-[:TESTS]->(g)
        RETURN count(a), sum(CASE WHEN f = g THEN 1 ELSE 0 END)""")
    assert got["rows"] == [[failed["total"], failed["total"]]]

    # The property values shared by all remaining insert-affected models.
    models = _models(client, "insert", "affected")
    shared = None
    for m in models:
        values = {(c, v) for c, vs in m["requires"].items() for v in vs}
        shared = values if shared is None else shared & values
    got = _cypher(client, """
        MATCH (m:Model)-[:MODEL_OF {role: 'affected'}]->(:Affordance {name: 'insert'})
        WITH count(m) AS n
        MATCH (m:Model)-[:MODEL_OF {role: 'affected'}]->(:Affordance {name: 'insert'}),
              (m)-[:REQUIRES]->(v:PropertyValue)
        WITH n, v, count(m) AS k WHERE k = n
        RETURN v.category, v.name ORDER BY v.category, v.name""")
    assert sorted(tuple(r) for r in got["rows"]) == sorted(shared or ())

    # Every object's values, as GET /objects gives them.
    objects = client.get("/objects", params={"limit": 1000}).json()["items"]
    got = _cypher(client, """
        MATCH (o:Object)-[:HAS_VALUE]->(v:PropertyValue)-[:OF_CATEGORY]->(c:PropertyCategory)
        RETURN o.id, c.name, v.name""")
    assert sorted(tuple(r) for r in got["rows"]) == sorted(
        (o["id"], c, v) for o in objects for c, v in o["properties"].items())


def test_nodes_and_relationships_come_back_as_json(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    got = _cypher(client, """
        MATCH (o:Object {name: 'Red Cube'})-[r:IN]->(e:Environment) RETURN o, r, e""")
    assert got["columns"] == ["o", "r", "e"]
    [[obj, rel, env]] = got["rows"]
    assert obj["labels"] == ["Object"] and obj["id"] == f"Object:{obj['properties']['id']}"
    assert obj["properties"]["name"] == "Red Cube"
    assert 0.0 <= obj["properties"]["certainty_carry"] <= 1.0
    assert "success" not in obj["properties"]  # another label's column
    assert env["labels"] == ["Environment"] and env["properties"]["name"] == "toy"
    assert rel == {"id": f"IN:{obj['id']}>{env['id']}", "type": "IN", "start": obj["id"],
                   "end": env["id"], "properties": {}}
    path = _cypher(client, "MATCH p = (o:Object {name: 'Red Cube'})-[:HAS_VALUE]->"
                           "(:PropertyValue)-[:OF_CATEGORY]->() RETURN p LIMIT 1")
    [[p]] = path["rows"]
    assert [n["labels"][0] for n in p["nodes"]] == ["Object", "PropertyValue",
                                                    "PropertyCategory"]
    assert [r["type"] for r in p["relationships"]] == ["HAS_VALUE", "OF_CATEGORY"]
    assert got["as_of"]["version"] >= 1 and got["truncated"] is False


def test_neo4j_spellings_and_positions_answer_as_in_neo4j(client):
    """Neo4j's Cypher, answered with Neo4j's meaning and column names (Ladybug's own
    spellings and its 1-based positions would answer these differently or not at all)."""
    toy = client.get("/objects", params={"environment_id": client.get(
        "/environments", params={"name": "toy"}).json()["items"][0]["id"],
        "limit": 1000}).json()["items"]
    got = _cypher(client, """
        MATCH (o:Object)-[:IN]->(:Environment {name: 'toy'}) WITH collect(o.name) AS l
        RETURN l, l[0], l[1], l[-1], l[1..3], l[..-1], head(l), last(l), size(tail(l)),
               count(*)""")
    assert got["columns"] == ["l", "l[0]", "l[1]", "l[-1]", "l[1..3]", "l[..-1]", "head(l)",
                              "last(l)", "size(tail(l))", "count(*)"]
    [[names, *rest]] = got["rows"]
    assert sorted(names) == sorted(o["name"] for o in toy)
    assert rest == [names[0], names[1], names[-1], names[1:3], names[:-1], names[0],
                    names[-1], len(names) - 1, 1]
    kinds = _cypher(client, """
        MATCH (o:Object {name: 'Red Cube'})-[r]->(x)
        RETURN type(r), labels(x)[0] AS kind, labels(x), count(*) ORDER BY type(r)""")
    assert kinds["columns"] == ["type(r)", "kind", "labels(x)", "count(*)"]
    categories = len(next(o for o in toy if o["name"] == "Red Cube")["properties"])
    assert kinds["rows"] == [["HAS_VALUE", "PropertyValue", ["PropertyValue"], categories],
                             ["IN", "Environment", ["Environment"], 1]]
    text = _cypher(client, "RETURN substring('hello', 1, 3) AS a, substring('hello', 1) AS b, "
                           "toInteger('42') + 1 AS c, toString(7) AS d, split('a,b', ',') AS e")
    assert text["rows"] == [["ell", "ello", 43, "7", ["a", "b"]]]
    none = _cypher(client, "MATCH (o:Object {name: 'nobody'}) WITH collect(o) AS l "
                           "RETURN head(l), last(l), tail(l)")
    assert none["rows"] == [[None, None, []]]
    # A function Neo4j has and Ladybug lacks says where to find Ladybug's.
    body = assert_problem(client.post("/cypher", json={
        "query": "MATCH (o:Object) RETURN randomUUID()"}), 400, field="query")
    assert "show_functions" in body["detail"]
    # A rewrite that repeats its argument nests only so deep.
    assert_problem(client.post("/cypher", json={
        "query": "WITH [1] AS l RETURN " + "head(" * 6 + "l" + ")" * 6}), 400, field="query")


def _counts(session):
    return [session.scalar(select(func.count()).select_from(t))
            for t in (Object, Action, Experiment, Model)]


WRITES = [
    "CREATE (:Object {id: 999999, name: 'x'})",
    "create (n:Object {id: 999999})",
    "MATCH (n:Object) SET n.name = 'x'",
    "MATCH (n:Object)\n\tset\tn.name='x'",
    "MATCH (n:Object) DELETE n",
    "MATCH (n) DETACH DELETE n",
    "MATCH (n)  detach   delete n",
    "MATCH (n:Object) REMOVE n.name",
    "MERGE (n:Object {id: 1})",
    "COPY Object FROM '/etc/passwd'",
    "LOAD FROM '/etc/passwd' RETURN *",
    "load extension httpfs",
    "INSTALL httpfs",
    "ATTACH '/tmp/x.lbug' AS x (dbtype lbug)",
    "CALL threads = 1",
    "call show_warnings() RETURN *",
    "UNWIND [1, 2] AS i FOREACH (x IN [i] | CREATE (:Object {id: x}))",
    "MATCH (n:Object) RETURN n; MATCH (n) DETACH DELETE n",
    "DROP TABLE Object",
    "EXPORT DATABASE '/tmp/akg-export'",
    "/* hi */ MATCH (n) WITH n CrEaTe (:Object {id: 7})",
]


@pytest.mark.parametrize("query", WRITES)
def test_writes_answer_400_and_change_nothing(client, session, query):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    before = _counts(session)
    projected = _cypher(client, "MATCH (n) RETURN count(n)")
    answer = client.post("/cypher", json={"query": query})
    assert_problem(answer, 400, field="query")
    assert _counts(session) == before
    after = _cypher(client, "MATCH (n) RETURN count(n)")
    assert after["rows"] == projected["rows"] and after["as_of"] == projected["as_of"]


def test_words_of_write_clauses_inside_values_and_names_are_no_clauses(client):
    got = _cypher(client, "MATCH (o:Object) WHERE o.name = 'CREATE (x) DETACH DELETE n' "
                          "RETURN count(o) AS `set`")
    assert got["columns"] == ["set"] and got["rows"] == [[0]]


@pytest.mark.parametrize("value", ['"x" OR 1=1', "x' OR '1'='1", "}) DETACH DELETE n //",
                                   "') RETURN 1 UNION MATCH (n) DETACH DELETE n //"])
def test_parameters_are_values(client, session, value):
    before = _counts(session)
    got = _cypher(client, "MATCH (o:Object) WHERE o.name = $name RETURN count(o)",
                  parameters={"name": value})
    assert got["rows"] == [[0]]
    assert _counts(session) == before
    named = _cypher(client, "MATCH (o:Object) WHERE o.name = $name RETURN o.name",
                    parameters={"name": "Red Cube"})
    assert named["rows"] == [["Red Cube"]]


def test_timeout_row_cap_and_bounded_patterns(client):
    answer = client.post("/cypher", json={
        "query": "MATCH (a)-[*1..10]-(b) RETURN count(*)", "timeout_ms": 50})
    assert_problem(answer, 422, field="timeout_ms")
    # The connection the timeout stopped answers the next query.
    assert _cypher(client, "RETURN 1")["rows"] == [[1]]

    got = _cypher(client, "MATCH (v:PropertyValue) RETURN v.name", limit=5)
    assert len(got["rows"]) == 5 and got["truncated"] is True
    everything = _cypher(client, "MATCH (v:PropertyValue) RETURN v.name")
    assert everything["truncated"] is False and len(everything["rows"]) > 5

    for query in ("MATCH (a)-[*]->(b) RETURN count(*)", "MATCH (a)-[:IN*2..]->(b) RETURN a",
                  "MATCH (a)-[* SHORTEST]-(b) RETURN a", "MATCH (a)-[*1..11]-(b) RETURN a"):
        assert_problem(client.post("/cypher", json={"query": query}), 400, field="query")
    assert _cypher(client, "MATCH (a:Object)-[*1..2]->(b:Environment) RETURN count(*)")
    assert_problem(client.post("/cypher", json={"query": "MATCH (n) RETURN n",
                                                "limit": 10_001}), 422, field="limit")


def test_syntax_errors_name_the_position_and_explain_returns_the_plan(client):
    answer = client.post("/cypher", json={"query": "MATCH (o:Object RETURN o"})
    body = assert_problem(answer, 400, field="query")
    assert body["line"] == 1 and body["offset"] == 16
    assert_problem(client.post("/cypher", json={"query": "MATCH (o:Nothing) RETURN o"}),
                   400, field="query")
    for verb in ("EXPLAIN", "PROFILE"):
        plan = _cypher(client, f"{verb} MATCH (o:Object) RETURN o.name")
        assert len(plan["rows"]) == 1 and "SCAN_NODE_TABLE" in plan["rows"][0][0]


def test_the_projection_follows_the_store(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    first = _cypher(client, "MATCH (m:Model)-[r:MODEL_OF]->(:Affordance {name: 'carry'}) "
                            "RETURN m.id, r.weight ORDER BY m.id")
    again = _cypher(client, "MATCH (n) RETURN count(n)")
    assert again["as_of"] == first["as_of"]  # nothing changed: no rebuild

    [proposal] = client.post("/experiments/select", json={"environment": "toy",
                                                          "affordances": ["carry"]}).json()
    claimed = client.post(f"/experiments/{proposal['id']}/claim", json={"actor": "pr2"})
    assert claimed.status_code == 200, claimed.text
    outcome = client.post(f"/experiments/{proposal['id']}/outcome",
                          json={"actor": "pr2", "success": False})
    assert outcome.status_code in (200, 201), outcome.text

    after = _cypher(client, "MATCH (m:Model)-[r:MODEL_OF]->(:Affordance {name: 'carry'}) "
                            "RETURN m.id, r.weight ORDER BY m.id")
    assert after["as_of"]["version"] > first["as_of"]["version"]
    models = {m["id"]: m["weight"] for m in _models(client, "carry", "tool")}
    assert {i: pytest.approx(w, rel=1e-12) for i, w in after["rows"]} == models
    assert after["rows"] != first["rows"]
    status = client.get("/cypher").json()
    assert status["kind"] == "update" and status["as_of"] == after["as_of"]
    assert status["changes"]["experiments"] == 1 and status["changes"]["actions"] == 1
    assert status["counts"]["RESULTED_IN"] == 1
    # The objects' certainties moved with the posterior, as POST /predictions says.
    votes = client.post("/predictions", json={"environment": "toy",
                                               "affordances": ["carry"]}).json()
    expected = {o["name"]: o["certainty"] for o in votes["affordances"][0]["objects"]}
    got = _cypher(client, "MATCH (o:Object)-[:IN]->(:Environment {name: 'toy'}) "
                          "RETURN o.name, o.certainty_carry")
    assert {n: pytest.approx(c, abs=1e-12) for n, c in got["rows"]} == expected
    assert status["changes"]["certainties"] > 0
    done = _cypher(client, "MATCH (x:Experiment {id: $id})-[:RESULTED_IN]->(a:Action) "
                           "RETURN x.status, a.success", parameters={"id": proposal["id"]})
    assert done["rows"] == [["done", False]]

    # Objects edited, created and deleted through the API: the projection is rebuilt.
    cube = client.get("/objects", params={"name": "Red Cube"}).json()["items"][0]
    edited = client.patch(f"/objects/{cube['id']}", json={"name": "Crimson Cube"})
    assert edited.status_code == 200, edited.text
    names = "MATCH (o:Object)-[:IN]->(:Environment {name: 'toy'}) RETURN o.name ORDER BY o.name"
    seen = [r[0] for r in _cypher(client, names)["rows"]]
    assert "Crimson Cube" in seen and "Red Cube" not in seen
    assert client.get("/cypher").json()["kind"] == "full"
    made = client.post("/objects", json={**{k: cube[k] for k in ("properties", "attributes")},
                                         "name": "Twin Cube", "environment_id":
                                         cube["environment_id"]})
    assert made.status_code == 201, made.text
    assert "Twin Cube" in [r[0] for r in _cypher(client, names)["rows"]]
    assert client.delete(f"/objects/{made.json()['id']}").status_code == 204
    assert "Twin Cube" not in [r[0] for r in _cypher(client, names)["rows"]]
