"""Observability: ``GET /metrics`` counts requests by route template and status and reads
the store's gauges at each scrape; every log line names its request, and ``akg serve``
writes them as JSON."""

from __future__ import annotations

import io
import json
import logging
import logging.config
import os
import subprocess
import time

import httpx2 as httpx
import pytest
from prometheus_client.parser import text_string_to_metric_families
from sqlalchemy import func, select

from app.logs import logging_config
from graph.models import Experiment
from tests.app.servers import AKG, free_port, wait_until_answers
from tests.app.test_learning_api import _objects, _run_outcome


def _scrape(client) -> dict[tuple[str, tuple], float]:
    answer = client.get("/metrics")
    assert answer.status_code == 200
    assert answer.headers["content-type"].startswith("text/plain")
    return {(s.name, tuple(sorted(s.labels.items()))): s.value
            for family in text_string_to_metric_families(answer.text) for s in family.samples}


def _value(samples, name, **labels) -> float:
    return samples.get((name, tuple(sorted(labels.items()))), 0.0)


def test_requests_are_counted_by_route_template_and_status(client):
    toy = _objects(client, "toy")
    before = _scrape(client)
    for _ in range(2):
        assert client.get("/objects", params={"environment": "toy"}).status_code == 200
    some = next(iter(toy))
    assert client.get(f"/objects/{some}").status_code == 200
    assert client.get("/objects/424242").status_code == 404
    assert client.get("/no/such/path").status_code == 404
    after = _scrape(client)

    def grew(name, **labels):
        return _value(after, name, **labels) - _value(before, name, **labels)

    assert grew("akg_requests_total", method="GET", route="/objects", status="200") == 2
    assert grew("akg_requests_total", method="GET", route="/objects/{object_id}",
                status="200") == 1
    assert grew("akg_requests_total", method="GET", route="/objects/{object_id}",
                status="404") == 1
    assert grew("akg_requests_total", method="GET", route="unmatched", status="404") == 1
    assert grew("akg_request_duration_seconds_count", method="GET", route="/objects") == 2
    # No raw path becomes a label.
    assert not any(f"/objects/{some}" in str(key) for key in after)


def test_the_store_gauges_follow_the_store(client, session):
    samples = _scrape(client)
    assert _value(samples, "akg_store_up") == 1
    assert _value(samples, "akg_experiments", status="done") == 0
    assert _value(samples, "akg_cypher_projection_version") == 0

    assert client.post("/hypotheses/generate", json={}).status_code == 200
    objects = _objects(client, "toy")
    for i in range(3):
        [experiment] = client.post("/experiments/select", json={
            "environment": "toy", "affordances": ["carry"], "strategy": "random",
            "seed": i}).json()
        if i < 2:
            assert client.post(f"/experiments/{experiment['id']}/claim",
                               json={"actor": "pr2"}).status_code == 200
            assert _run_outcome(client, experiment, objects).status_code == 200
    assert client.post("/cypher", json={"query": "MATCH (n) RETURN count(n)"}).status_code == 200
    samples = _scrape(client)
    counts = dict(session.execute(select(Experiment.status, func.count())
                                  .group_by(Experiment.status)).all())
    assert counts["done"] == 2
    for status in ("proposed", "claimed", "done", "cancelled"):
        assert _value(samples, "akg_experiments", status=status) == counts.get(status, 0)
    outcomes = sum(_value(samples, "akg_actions", source="experiment", success=ok)
                   for ok in ("true", "false"))
    assert outcomes == 2
    assert _value(samples, "akg_actions", source="demonstration", success="true") > 0
    for pool in client.get("/pools").json():
        labels = {"affordance": pool["affordance"], "role": pool["role"]}
        assert _value(samples, "akg_pool_models", **labels) == pool["size"]
    assert _value(samples, "akg_runs", status="running") == 0
    version = _value(samples, "akg_cypher_projection_version")
    assert version >= 1 and _value(samples, "akg_cypher_projection_lag_seconds") == 0

    # An outcome the projection has not caught up with yet: it lags.
    [experiment] = client.post("/experiments/select", json={
        "environment": "toy", "affordances": ["carry"], "strategy": "random",
        "seed": 9}).json()
    client.post(f"/experiments/{experiment['id']}/claim", json={"actor": "pr2"})
    assert _run_outcome(client, experiment, objects).status_code == 200
    samples = _scrape(client)
    assert _value(samples, "akg_cypher_projection_lag_seconds") > 0
    assert _value(samples, "akg_cypher_projection_version") == version


def test_every_log_line_names_its_request(app, client):
    @app.get("/_log_inside")
    def inside() -> dict:  # a sync route: it runs in a worker thread
        logging.getLogger("akg.test").warning("written inside the request")
        return {}

    loggers = [logging.getLogger(n) for n in ("akg", "uvicorn", "uvicorn.error",
                                              "uvicorn.access", "")]
    saved = [(lg, lg.handlers[:], lg.level, lg.propagate, lg.filters[:]) for lg in loggers]
    try:
        logging.config.dictConfig(logging_config(level="info", fmt="json"))
        buffer = io.StringIO()
        handler = logging.getLogger("akg").handlers[0]
        handler.setStream(buffer)
        assert client.get("/_log_inside", headers={"X-Request-ID": "req-123"}).status_code == 200
        assert client.get("/_log_inside").status_code == 200
    finally:
        for lg, handlers, level, propagate, filters in saved:
            lg.handlers, lg.level, lg.propagate, lg.filters = handlers, level, propagate, filters
    lines = [json.loads(line) for line in buffer.getvalue().splitlines()]
    mine = [x for x in lines if x["request_id"] == "req-123"]
    assert [x["logger"] for x in mine] == ["akg.test", "akg.access"]
    assert mine[0]["message"] == "written inside the request" and mine[0]["level"] == "WARNING"
    access = mine[1]
    assert access["route"] == "/_log_inside" and access["status"] == 200
    assert access["method"] == "GET" and access["duration_ms"] > 0 and "time" in access
    other = [x for x in lines if x["request_id"] not in ("req-123", None)]
    assert len(other) == 2 and len({x["request_id"] for x in other}) == 1


@pytest.mark.process
def test_the_server_writes_json_lines(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    env = {**os.environ, "AKG_DATABASE_URL": url, "AKG_LOG_LEVEL": "info"}
    assert subprocess.run([AKG, "migrate"], env=env, capture_output=True).returncode == 0
    port = free_port()
    log = tmp_path / "server.log"
    with open(log, "w") as sink:
        proc = subprocess.Popen([AKG, "serve", "--port", str(port)], env=env,
                                stdout=sink, stderr=subprocess.STDOUT)
        try:
            base = f"http://127.0.0.1:{port}"
            wait_until_answers(base, proc, log.read_text)
            answer = httpx.get(f"{base}/objects/77", headers={"X-Request-ID": "from-robot-7"})
            assert answer.status_code == 404
            assert "akg_requests_total" in httpx.get(f"{base}/metrics").text
        finally:
            proc.terminate()
            proc.wait(timeout=10)
    lines = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    assert all({"time", "level", "logger", "message", "request_id"} <= set(x) for x in lines)
    [access] = [x for x in lines if x["request_id"] == "from-robot-7"]
    assert access["logger"] == "akg.access" and access["status"] == 404
    assert access["route"] == "/objects/{object_id}" and access["path"] == "/objects/77"
    # uvicorn's own lines (start-up) come through the same formatter.
    assert any(x["logger"].startswith("uvicorn") for x in lines)
