"""Liveness and readiness."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.migrate import downgrade, upgrade
from graph.db import make_engine
from tests.backends import BACKENDS, fresh_database
from tests.factories import assert_problem, migration_head


def test_health_and_ready(client, backend):
    assert client.get("/health").json() == {"status": "ok"}
    ready = client.get("/ready")
    assert ready.status_code == 200
    assert ready.json() == {"status": "ready", "database": backend, "revision": [migration_head()]}


@pytest.mark.parametrize("backend", BACKENDS)
def test_not_ready_until_migrated(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (engine, _):
        with TestClient(create_app(Settings(), engine=engine)) as client:
            body = assert_problem(client.get("/ready"), 503)
            assert body["current"] == [] and body["head"] == [migration_head()]
            assert "akg migrate" in body["detail"]
            upgrade(engine)
            assert client.get("/ready").status_code == 200
            downgrade(engine, "base")
            assert client.get("/ready").status_code == 503
            assert client.get("/health").status_code == 200


def test_not_ready_when_the_database_is_unreachable():
    engine = make_engine("postgresql+psycopg://nobody@127.0.0.1:1/none",
                         connect_args={"connect_timeout": 2})
    with TestClient(create_app(Settings(), engine=engine)) as client:
        body = assert_problem(client.get("/ready"), 503)
        assert "unreachable" in body["detail"]
        # A data request against a dead database is a 503 problem, not a 500.
        assert_problem(client.get("/environments"), 503)
    engine.dispose()


def test_openapi_documents_every_resource(client):
    paths = client.get("/openapi.json").json()["paths"]
    for resource in ("property-categories", "environments", "objects", "affordances",
                     "actors", "actions"):
        assert f"/{resource}" in paths
    assert "/objects/bulk" in paths


def test_docs_pages_load_nothing_from_outside(client):
    """/docs and /redoc reference only assets this service serves itself (no CDN)."""
    import re

    for page in ("/docs", "/redoc"):
        html = client.get(page)
        assert html.status_code == 200
        urls = re.findall(r"""(?:src|href)=["']([^"']+)["']""", html.text)
        assert urls and all(u.startswith("/") for u in urls), urls
        for url in urls:
            assert client.get(url).status_code == 200, url
