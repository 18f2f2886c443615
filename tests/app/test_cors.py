"""CORS by setting: off by default (no page of another origin may call the API); with
``AKG_CORS_ORIGINS``, those origins' preflights are answered and others are not."""

from __future__ import annotations

from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app

PREFLIGHT = {"Access-Control-Request-Method": "POST",
             "Access-Control-Request-Headers": "content-type,idempotency-key"}


def _client(engine, **settings) -> TestClient:
    return TestClient(create_app(Settings(database_url=str(engine.url), **settings),
                                 engine=engine))


def test_off_by_default(engine):
    with _client(engine) as client:
        answer = client.options("/experiments/next",
                                headers={"Origin": "http://elsewhere:3000", **PREFLIGHT})
        assert "access-control-allow-origin" not in answer.headers
        plain = client.get("/health", headers={"Origin": "http://elsewhere:3000"})
        assert plain.status_code == 200
        assert "access-control-allow-origin" not in plain.headers


def test_listed_origins_only(engine):
    with _client(engine, cors_origins=["http://lab:3000"]) as client:
        answer = client.options("/experiments/next",
                                headers={"Origin": "http://lab:3000", **PREFLIGHT})
        assert answer.status_code == 200
        assert answer.headers["access-control-allow-origin"] == "http://lab:3000"
        assert "idempotency-key" in answer.headers["access-control-allow-headers"].lower()
        assert "POST" in answer.headers["access-control-allow-methods"]
        plain = client.get("/health", headers={"Origin": "http://lab:3000"})
        assert plain.headers["access-control-allow-origin"] == "http://lab:3000"
        assert "x-request-id" in plain.headers["access-control-expose-headers"].lower()
        other = client.options("/experiments/next",
                               headers={"Origin": "http://elsewhere:3000", **PREFLIGHT})
        assert other.status_code == 400
        assert "access-control-allow-origin" not in other.headers
