"""Cypher abuse (issue 16, test 6), against a real server process: obfuscated write
clauses, unbounded paths and calls are refused (400, nothing changes); cartesian products
and long paths are cut at their timeout + 10 %; ``/health`` answers all along (its p99
during the attack is printed)."""

from __future__ import annotations

import statistics
import threading
import time

import httpx2 as httpx
import pytest

from tests.app.servers import akg, headers_for, servers

pytestmark = pytest.mark.process

#: Writes in disguise: case, spacing, comments, subqueries, and the engine's own
#: statements that touch files, extensions, transactions or the catalog.
WRITES = [
    "MATCH (n:Object) SET n.name = 'x' RETURN n",
    "match (n)\tdetach\n\rdelete n",
    "MATCH (n) /**/DeLeTe/**/ n",
    "MATCH (n)-[r]->() DELETE r",
    "CREATE (n:Object {name: 'intruder'})",
    "MERGE (n:Environment {name: 'elsewhere'}) RETURN n",
    "UNWIND range(1, 10) AS i CREATE (:Object {name: 'o' + i})",
    "MATCH (n:Object) REMOVE n.name",
    "MATCH (n) CALL { WITH n DETACH DELETE n } RETURN 1",
    "MATCH (n) FOREACH (x IN [1] | SET n.x = x)",
    "COPY Object FROM '/etc/passwd'",
    "LOAD CSV FROM 'file:///etc/passwd' AS row RETURN row",
    "LOAD FROM '/etc/passwd' RETURN *",
    "INSTALL httpfs", "LOAD EXTENSION httpfs", "ATTACH '/tmp/other.lbdb' AS other",
    "EXPORT DATABASE '/tmp/stolen'", "IMPORT DATABASE '/tmp/stolen'",
    "DROP TABLE Object", "ALTER TABLE Object ADD evil STRING", "BEGIN TRANSACTION",
    "CHECKPOINT", "CALL force_checkpoint_on_close=false", "CALL threads=64",
    "CALL read_csv('/etc/passwd') RETURN *", "USE other MATCH (n) RETURN n",
    "RETURN 1; MATCH (n) DETACH DELETE n",
]
#: Unbounded or over-long variable-length patterns.
UNBOUNDED = [
    "MATCH p=(a)-[*]->(b) RETURN count(p)", "MATCH (a)-[r*]-(b) RETURN count(*)",
    "MATCH (a)-[*2..]->(b) RETURN count(*)", "MATCH (a)-[*1..1000]-(b) RETURN count(*)",
    "MATCH (a)-[* SHORTEST]-(b) RETURN count(*)", "MATCH (a)-[:HAS_VALUE*0..]-(b) RETURN a",
    # values the engine builds in one step its timeout cannot stop (range(1, 1e9): 8 GB)
    "UNWIND range(1, 1000000000) AS i RETURN count(i)", "RETURN size(range(0, $n))",
    "RETURN size(repeat('x', 2000000000))", "RETURN lpad('', 100000000, 'ab')",
]
#: Queries that parse and could run for a very long time: each answers within its timeout
#: (the engine counts a cartesian product without listing it) or is cut by it.
HEAVY = [
    "MATCH (a), (b), (c), (d) RETURN count(*)",
    "MATCH (a), (b), (c) WHERE a.name + b.name = c.name RETURN count(*)",
    "MATCH (a:Model), (b:Model), (c:PropertyValue) WHERE a.id < b.id + c.id RETURN count(c)",
    "MATCH (a)-[*1..10]-(b) RETURN count(*)",
    "MATCH (a), (b) WHERE a.name < b.name RETURN a.name, b.name ORDER BY a.name, b.name",
    "UNWIND range(1, 1000000) AS i UNWIND range(1, 1000000) AS j RETURN count(*)",
    "UNWIND range(1, 1000000) AS i MATCH (a), (b) WHERE a.name < b.name RETURN count(i)",
]
TIMEOUT_MS = 1000


def _counts(http) -> dict:
    return {label: n for label, n in http.get("/cypher").json()["counts"].items()}


def test_the_abuse_corpus_is_refused_or_cut_while_health_answers(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=1) as [base]:
        with httpx.Client(base_url=base, timeout=60, headers=headers_for(base)) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
            before = _counts(http)
            version = http.get("/cypher").json()["as_of"]["version"]
            health: list[float] = []
            stop = threading.Event()

            def poll() -> None:
                with httpx.Client(base_url=base, timeout=30) as probe:
                    while not stop.is_set():
                        started = time.perf_counter()
                        assert probe.get("/health").status_code == 200
                        health.append((time.perf_counter() - started) * 1000)
                        time.sleep(0.02)

            poller = threading.Thread(target=poll)
            poller.start()
            refused, cut, slowest = 0, 0, 0.0
            try:
                for query in WRITES + UNBOUNDED:
                    answer = http.post("/cypher", json={"query": query,
                                                        "parameters": {"n": 10 ** 9}})
                    assert answer.status_code == 400, (query, answer.text)
                    assert answer.json()["field"] == "query"
                    refused += 1
                for query in HEAVY:
                    started = time.perf_counter()
                    answer = http.post("/cypher", json={"query": query,
                                                        "timeout_ms": TIMEOUT_MS})
                    took = (time.perf_counter() - started) * 1000
                    assert answer.status_code in (200, 422), (query, answer.text[:200])
                    if answer.status_code == 422:
                        assert answer.json()["field"] == "timeout_ms", answer.text
                        cut += 1
                    assert took <= TIMEOUT_MS * 1.1, (query, took)
                    slowest = max(slowest, took)
                # the engine answers the next ordinary query
                rows = http.post("/cypher", json={"query": "MATCH (o:Object) RETURN count(o)"})
                assert rows.status_code == 200
            finally:
                stop.set()
                poller.join()
            assert _counts(http) == before
            assert http.get("/cypher").json()["as_of"]["version"] == version
    p99 = statistics.quantiles(health, n=100)[98]
    with capsys.disabled():
        print(f"\ncypher abuse: {refused} of {len(WRITES + UNBOUNDED)} refused; of "
              f"{len(HEAVY)} heavy queries {cut} cut at the timeout, the others answered "
              f"within it (slowest {slowest:.0f} ms of a {TIMEOUT_MS} ms timeout); "
              f"/health p99 during the attack {p99:.1f} ms over {len(health)} probes")
    assert cut >= 2 and p99 < TIMEOUT_MS
