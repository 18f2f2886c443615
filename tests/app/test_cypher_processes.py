"""The projection across real server processes on one database: one builds, both answer
the same, both follow an outcome posted through either, and a restart serves the last
snapshot without rebuilding; the akg cypher, export and import commands."""

from __future__ import annotations

import httpx2 as httpx
import pytest

from tests.app.servers import akg, child_url, headers_for, servers
from tests.backends import BACKENDS, fresh_database

pytestmark = pytest.mark.process

WEIGHTS = ("MATCH (m:Model)-[r:MODEL_OF]->(:Affordance {name: 'carry'}) "
           "RETURN m.id, r.weight ORDER BY m.id")


def _ask(base, query, **body):
    answer = httpx.post(f"{base}/cypher", headers=headers_for(base), json={"query": query, **body}, timeout=60)
    assert answer.status_code == 200, answer.text
    return answer.json()


@pytest.mark.parametrize("backend", BACKENDS)
def test_two_servers_answer_the_same_and_follow_the_store(backend, tmp_path, monkeypatch):
    monkeypatch.setenv("AKG_CYPHER_DIR", str(tmp_path / "cypher"))
    with fresh_database(backend, tmp_path) as (engine, _):
        url = child_url(engine)
        assert akg("migrate", url=url).returncode == 0
        assert akg("load-data", url=url).returncode == 0
        with servers(url, count=2) as [a, b]:
            assert httpx.post(f"{a}/hypotheses/generate", headers=headers_for(a), json={"affordances": ["carry"]},
                              timeout=60).status_code == 200
            first_a, first_b = _ask(a, WEIGHTS), _ask(b, WEIGHTS)
            assert first_a == {**first_b, "elapsed_ms": first_a["elapsed_ms"]}
            assert first_a["rows"]

            [proposal] = httpx.post(f"{b}/experiments/select", headers=headers_for(b), json={
                "environment": "toy", "affordances": ["carry"]}).json()
            assert httpx.post(f"{b}/experiments/{proposal['id']}/claim", headers=headers_for(b),
                              json={"actor": "pr2"}).status_code == 200
            done = httpx.post(f"{b}/experiments/{proposal['id']}/outcome", headers=headers_for(b),
                              json={"actor": "pr2", "success": False})
            assert done.status_code == 200, done.text

            after_a, after_b = _ask(a, WEIGHTS), _ask(b, WEIGHTS)
            assert after_a["as_of"]["version"] > first_a["as_of"]["version"]
            assert after_a["as_of"] == after_b["as_of"] and after_a["rows"] == after_b["rows"]
            assert after_a["rows"] != first_a["rows"]
            rest = httpx.get(f"{a}/pools/carry/tool/models", params={"limit": 1000}).json()
            weights = {m["id"]: m["weight"] for m in rest["items"] if m["weight"] >= 1e-6}
            assert {i: pytest.approx(w, rel=1e-12) for i, w in after_a["rows"]} == weights

        with servers(url, count=1) as [c]:
            restarted = _ask(c, WEIGHTS)
            assert restarted["as_of"] == after_a["as_of"]  # served without a rebuild
            assert httpx.get(f"{c}/cypher").json()["as_of"] == after_a["as_of"]

            table = akg("cypher", "MATCH (o:Object)-[:IN]->(e:Environment {name: $env}) "
                        "RETURN o.name, o.certainty_carry ORDER BY o.name LIMIT 3",
                        "--param", "env=toy", "--url", c, url=url)
            assert table.returncode == 0, table.stdout + table.stderr
            assert "o.certainty_carry" in table.stdout and "3 rows" in table.stdout
            refused = akg("cypher", "MATCH (n) DETACH DELETE n", "--url", c, url=url)
            assert refused.returncode == 1 and "only reads" in refused.stdout


def test_export_then_import_on_the_command_line(tmp_path):
    source = f"sqlite:///{tmp_path / 'source.db'}"
    target = f"sqlite:///{tmp_path / 'target.db'}"
    assert akg("migrate", url=source).returncode == 0
    assert akg("load-data", url=source).returncode == 0
    out = tmp_path / "akg.json"
    exported = akg("export", "--out", str(out), url=source)
    assert exported.returncode == 0, exported.stderr
    assert "wrote" in exported.stdout and out.stat().st_size > 1000
    assert akg("migrate", url=target).returncode == 0
    imported = akg("import", str(out), url=target)
    assert imported.returncode == 0, imported.stderr
    again = tmp_path / "again.json"
    assert akg("export", "--out", str(again), url=target).returncode == 0
    assert again.read_bytes() == out.read_bytes()
    refused = akg("import", str(out), url=target)
    assert refused.returncode == 1 and "not empty" in refused.stderr
    graphml = tmp_path / "akg.graphml"
    assert akg("export", "--format", "graphml", "--out", str(graphml), url=source).returncode == 0
    assert b"<graphml" in graphml.read_bytes()[:500]


def test_queries_keep_answering_while_outcomes_arrive(tmp_path, monkeypatch):
    """Readers in threads of two servers while a robot posts outcomes: every query
    answers, and each reader's snapshots only move forward."""
    import threading

    monkeypatch.setenv("AKG_CYPHER_DIR", str(tmp_path / "cypher"))
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=2) as bases:
        assert httpx.post(f"{bases[0]}/hypotheses/generate", headers=headers_for(bases[0]), json={},
                          timeout=120).status_code == 200
        errors, versions, done = [], {}, threading.Event()

        def read(index):
            base = bases[index % 2]
            seen = versions.setdefault(index, [])
            while not done.is_set():
                answer = httpx.post(f"{base}/cypher", headers=headers_for(base), json={"query": WEIGHTS}, timeout=60)
                if answer.status_code != 200:
                    errors.append(answer.text)
                    return
                seen.append(answer.json()["as_of"]["version"])

        readers = [threading.Thread(target=read, args=(i,)) for i in range(4)]
        for thread in readers:
            thread.start()
        try:
            for _ in range(5):
                [proposal] = httpx.post(f"{bases[1]}/experiments/select", headers=headers_for(bases[1]), json={
                    "environment": "toy", "affordances": ["carry", "place"]}).json()
                httpx.post(f"{bases[1]}/experiments/{proposal['id']}/claim", headers=headers_for(bases[1]),
                           json={"actor": "pr2"})
                posted = httpx.post(f"{bases[1]}/experiments/{proposal['id']}/outcome", headers=headers_for(bases[1]),
                                    json={"actor": "pr2", "success": True})
                assert posted.status_code == 200, posted.text
        finally:
            done.set()
            for thread in readers:
                thread.join(timeout=120)
        assert not errors, errors[:3]
        for seen in versions.values():
            assert seen and seen == sorted(seen)
        final = _ask(bases[0], WEIGHTS)["as_of"]["version"]
        assert final == _ask(bases[1], WEIGHTS)["as_of"]["version"]
        assert final > min(min(v) for v in versions.values())
