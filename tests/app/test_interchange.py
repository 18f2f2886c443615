"""Export and import: akg JSON round-trips through an empty store unchanged on both
backends; the Cypher script rebuilds the projection's counts in a fresh Ladybug database;
GraphML and the Neo4j CSV hold the same graph; bad imports change nothing."""

from __future__ import annotations

import csv
import io
import json
import zipfile

import ladybug
import networkx as nx
import pytest
from fastapi.testclient import TestClient
from sqlalchemy.orm import sessionmaker

from app.config import Settings
from app.main import create_app
from app.migrate import upgrade
from app.services.bundled_data import load_bundled_data
from app.worker import execute_run
from graph import beliefs
from graph.errors import ImportRejected
from graph.interchange.store_json import export_store, import_store
from tests.backends import BACKENDS, fresh_database
from tests.conftest import DATA_DIR
from tests.factories import admin_headers, assert_problem

pytestmark = pytest.mark.dialect


def _client(engine, tmp_path, name):
    app = create_app(Settings(database_url=str(engine.url)), engine=engine)
    app.state.cypher_root = tmp_path / f"{name}.cypher"
    app.state.launch_worker = lambda url, run_id: 0
    return TestClient(app)


def _learned(engine, client):
    """The bundled data, hypotheses, and a short learning run (committed)."""
    upgrade(engine)
    with sessionmaker(bind=engine)() as session:
        load_bundled_data(session=session, data_dir=DATA_DIR)
    client.headers.update(admin_headers(sessionmaker(bind=engine)))
    beliefs._CACHE.clear()
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    run = client.post("/runs", json={"environment": "toy", "max_experiments": 8}).json()
    assert execute_run(client.app.state.sessionmaker, run["id"]) == "done"


def _export(engine) -> str:
    with sessionmaker(bind=engine)() as session:
        return "".join(export_store(session))


@pytest.mark.parametrize("backend", BACKENDS)
def test_json_round_trip_through_an_empty_store(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (source, _), \
            fresh_database(backend, tmp_path) as (target, _):
        with _client(source, tmp_path, "source") as client:
            _learned(source, client)
            exported = client.get("/export", params={"format": "json"})
            assert exported.status_code == 200
            assert exported.headers["content-type"].startswith("application/json")
            document = exported.json()
        text = exported.text
        assert text == _export(source)
        tables = {t["table"]: len(t["rows"]) for t in document["tables"]}
        assert tables["action"] > 0 and tables["belief"] == 4 and tables["model"] > 0

        upgrade(target)
        with _client(target, tmp_path, "target") as client:
            client.headers.update(admin_headers(sessionmaker(bind=target)))
            imported = client.post("/import", content=text,
                                   headers={"content-type": "application/json"})
            assert imported.status_code == 201, imported.text
            assert imported.json()["action"] == tables["action"]
            assert _export(target) == text
            # The restored store works: predictions, and new rows get new ids.
            beliefs._CACHE.clear()
            votes = client.post("/predictions", json={"environment": "breakfast"})
            assert votes.status_code == 200
            created = client.post("/environments", json={"name": "after-import"})
            assert created.status_code == 201, created.text
            # A second import into the now full store is refused and changes nothing.
            again = client.post("/import", content=text,
                                headers={"content-type": "application/json"})
            assert_problem(again, 409, field="store")
        assert json.loads(_export(target))["tables"] != document["tables"]


def test_bad_imports_change_nothing(client, session):
    before = "".join(export_store(session))
    for body, status, field in [
        ("not json", 422, "body"),
        (json.dumps({"format": "other"}), 422, "format"),
        (json.dumps({"format": "akg", "version": 99}), 422, "version"),
        (json.dumps({"format": "akg", "version": 1, "schema": "0001", "tables": []}), 422,
         "schema"),
    ]:
        answer = client.post("/import", content=body,
                             headers={"content-type": "application/json"})
        assert_problem(answer, status, field=field)
    document = json.loads(before)  # the bundled data is loaded: the store is not empty
    answer = client.post("/import", content=before, headers={"content-type": "application/json"})
    assert_problem(answer, 409, field="store")
    assert document["tables"]
    assert "".join(export_store(session)) == before


def test_graph_formats_hold_the_projection(client, tmp_path):
    assert client.post("/hypotheses/generate", json={"affordances": ["carry", "stack"]}
                       ).status_code == 200
    status = client.get("/cypher").json()
    counts = status["counts"]
    nodes = sum(v for k, v in counts.items() if not k.isupper())
    rels = sum(v for k, v in counts.items() if k.isupper())
    assert nodes > 0 and rels > 0

    script = client.get("/export", params={"format": "cypher", "dialect": "ladybug"})
    assert script.status_code == 200
    database = ladybug.Database(str(tmp_path / "replay.lbug"))
    conn = ladybug.Connection(database)
    for statement in script.text.splitlines():
        conn.execute(statement)
    for label, count in counts.items():
        query = (f"MATCH ()-[r:`{label}`]->() RETURN count(r)" if label.isupper()
                 else f"MATCH (n:`{label}`) RETURN count(n)")
        assert conn.execute(query).get_next()[0] == count, label
    conn.close()
    database.close()
    neo4j = client.get("/export", params={"format": "cypher"}).text
    assert "CREATE (:`Object` {" in neo4j and "localdatetime(" in neo4j
    assert "CREATE NODE TABLE" not in neo4j

    graphml = client.get("/export", params={"format": "graphml"})
    graph = nx.read_graphml(io.StringIO(graphml.text), force_multigraph=True)
    assert graph.number_of_nodes() == nodes and graph.number_of_edges() == rels
    cube = next(n for n, d in graph.nodes(data=True) if d.get("name") == "Red Cube")
    assert cube.startswith("Object:") and graph.nodes[cube]["label"] == "Object"

    archive = zipfile.ZipFile(io.BytesIO(client.get("/export",
                                                     params={"format": "neo4j-csv"}).content))
    names = archive.namelist()
    assert "import.sh" in names
    seen_nodes = seen_rels = 0
    for name in names:
        if not name.endswith(".csv"):
            continue
        rows = list(csv.reader(io.TextIOWrapper(archive.open(name), "utf-8")))
        header, body = rows[0], rows[1:]
        if name.startswith("nodes_"):
            assert header[0] == ":ID" and header[-1] == ":LABEL"
            seen_nodes += len(body)
        else:
            assert header[:2] == [":START_ID", ":END_ID"] and header[-1] == ":TYPE"
            seen_rels += len(body)
    assert (seen_nodes, seen_rels) == (nodes, rels)
    assert_problem(client.get("/export", params={"format": "xml"}), 422, field="format")


def test_an_export_imports_as_exported_or_as_plain_json(tmp_path):
    """The export's own layout is read as it streams; the same document pretty-printed
    is parsed whole and restores the same store; a bad row is refused by name."""
    with fresh_database("sqlite", tmp_path) as (source, _):
        upgrade(source)
        with sessionmaker(bind=source)() as session:
            load_bundled_data(session=session, data_dir=DATA_DIR)
        text = _export(source)
    pretty = json.dumps(json.loads(text), indent=2)
    for name, body in (("as-exported", text), ("pretty", pretty)):
        with fresh_database("sqlite", tmp_path) as (target, _):
            upgrade(target)
            with sessionmaker(bind=target)() as session:
                handle = io.BytesIO(body.encode())
                counts = import_store(session, handle)
                session.commit()
            assert counts["object"] == 53, name
            assert _export(target) == text, name
    document = json.loads(text)
    objects = next(t for t in document["tables"] if t["table"] == "object")
    objects["rows"][3][objects["columns"].index("created_at")] = "not a time"
    with fresh_database("sqlite", tmp_path) as (target, _):
        upgrade(target)
        with sessionmaker(bind=target)() as session:
            with pytest.raises(ImportRejected) as refused:
                import_store(session, json.dumps(document))
            session.rollback()
            assert refused.value.field.endswith(".rows.3")
            assert _export(target).count("\n") < text.count("\n") // 2
