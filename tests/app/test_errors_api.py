"""However malformed, a request gets a problem+json answer, never a 500, and writes nothing."""

from __future__ import annotations

import json

import anyio
import httpx2 as httpx
import pytest

from app.errors import MAX_BODY_BYTES
from tests.app.servers import child_url, headers_for, servers
from tests.factories import RED_CUBE, assert_problem, counts, created

JSON = {"content-type": "application/json"}


@pytest.mark.parametrize("method, path, kwargs, status, field", [
    ("post", "/environments", {"content": "{bad", "headers": JSON}, 422, "body"),
    ("post", "/environments", {"content": "name=x", "headers": {"content-type": "text/plain"}},
     422, "body"),
    ("post", "/environments", {"json": [1, 2]}, 422, "body"),
    ("post", "/environments", {}, 422, "body"),
    ("post", "/environments", {"json": {"name": "x", "extra": 1}}, 422, "extra"),
    ("post", "/environments", {"json": {"name": "  "}}, 422, "name"),
    ("post", "/environments", {"json": {"name": "x" * 129}}, 422, "name"),
    ("post", "/environments", {"json": {"name": "a\nb"}}, 422, "name"),
    ("post", "/environments", {"json": {"name": "x", "description": "a\u0000b"}}, 422,
     "description"),
    ("post", "/environments", {"content": '{"name": 1e999}', "headers": JSON}, 422, "name"),
    ("post", "/environments", {"content": "[" * 100_000, "headers": JSON}, 422, "body"),  # too deep
    ("get", "/objects/99999999999999999999", {}, 422, "object_id"),
    ("get", "/objects/0", {}, 422, "object_id"),
    ("get", "/objects/abc", {}, 422, "object_id"),
    ("get", "/objects?name=%00", {}, 422, "name"),
    ("get", "/objects?environment_id=-1", {}, 422, "environment_id"),
    ("get", "/environments?limit=1e3", {}, 422, "limit"),
    ("get", "/nowhere", {}, 404, None),
    ("put", "/environments", {}, 405, None),
    ("delete", "/objects", {}, 405, None),
])
def test_malformed_requests_get_problems(client, method, path, kwargs, status, field):
    before = counts(client)
    assert_problem(getattr(client, method)(path, **kwargs), status, field)
    assert counts(client) == before


def test_deeply_nested_attributes_are_refused(client):
    toy = client.get("/environments", params={"name": "toy"}).json()["items"][0]["id"]
    nested: dict = {}
    node = nested
    for _ in range(40):
        node["x"] = {}
        node = node["x"]
    body = {"name": "deep", "environment_id": toy, "properties": {}, "attributes": nested}
    assert_problem(client.post("/objects", json=body), 422)


def test_oversized_body_is_413(client):
    before = counts(client)
    response = client.post("/environments", content=b"x" * (MAX_BODY_BYTES + 1), headers=JSON)
    assert_problem(response, 413, "body")
    assert counts(client) == before


MIB = 1 << 20


def _chunks(count: int):
    for _ in range(count):
        yield b"x" * MIB


def _drive(app, headers: list[tuple[bytes, bytes]]):
    """POST /objects with a 40 MiB chunked body at the ASGI boundary, one 1 MiB message at
    a time: (chunks pulled, messages sent)."""
    pulled, sent = 0, []

    async def receive():
        nonlocal pulled
        pulled += 1
        return {"type": "http.request", "body": b"x" * MIB, "more_body": pulled < 40}

    async def send(message):
        sent.append(message)

    scope = {"type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1",
             "method": "POST", "scheme": "http", "path": "/objects", "raw_path": b"/objects",
             "root_path": "", "query_string": b"", "server": ("test", 80),
             "client": ("test", 1), "headers": [(b"host", b"test"),
                                               (b"content-type", b"application/json"),
                                               (b"transfer-encoding", b"chunked"),
                                               *headers]}
    anyio.run(app, scope, receive, send)
    return pulled, sent


def test_chunked_body_over_the_limit_is_413_and_read_no_further(app, client):
    """A body without Content-Length is counted as it arrives: past the limit the app answers
    413 and stops pulling chunks."""
    key = client.headers["Authorization"].encode()
    pulled, sent = _drive(app, [(b"authorization", key)])
    start = next(m for m in sent if m["type"] == "http.response.start")
    assert start["status"] == 413
    assert (b"content-type", b"application/problem+json") in start["headers"]
    body = json.loads(b"".join(m.get("body", b"") for m in sent if m["type"] == "http.response.body"))
    assert body["field"] == "body" and body["status"] == 413
    assert pulled == MAX_BODY_BYTES // MIB + 1
    assert sum(m["type"] == "http.response.start" for m in sent) == 1


def test_without_a_key_the_answer_is_401_before_any_of_the_body_is_read(app):
    """Issue 38, D3: the body was read and parsed before the key was checked."""
    pulled, sent = _drive(app, [])
    start = next(m for m in sent if m["type"] == "http.response.start")
    assert start["status"] == 401
    assert pulled == 0


def test_chunked_body_within_the_limit_is_read(client):
    toy = client.get("/environments", params={"name": "toy"}).json()["items"][0]["id"]
    payload = json.dumps({"name": "chunked", "environment_id": toy,
                          "properties": RED_CUBE}).encode()
    response = client.post("/objects", content=iter([payload[:10], payload[10:]]),
                           headers=JSON)
    assert "content-length" not in response.request.headers
    assert created(response)["name"] == "chunked"


@pytest.mark.process
def test_chunked_body_over_the_limit_is_413_on_a_real_server(database):
    """40 MiB streamed in 1 MiB chunks to ``akg serve``: refused, and the server serves on."""
    with servers(child_url(database), count=1) as [base]:
        response = httpx.post(f"{base}/objects", content=_chunks(40),
                              headers={**JSON, **headers_for(base)}, timeout=60)
        assert "content-length" not in response.request.headers
        assert_problem(response, 413, "body")
        assert httpx.get(f"{base}/health", timeout=5).status_code == 200
        assert httpx.get(f"{base}/objects", params={"limit": 1},
                         timeout=5).json()["total"] > 0


def test_every_response_carries_a_request_id(client):
    response = client.get("/nowhere", headers={"X-Request-ID": "abc-123"})
    assert response.headers["X-Request-ID"] == "abc-123"
    assert response.json()["request_id"] == "abc-123"
    assert len(client.get("/health").headers["X-Request-ID"]) == 32


def test_unexpected_errors_are_500_problems_without_internals(app):
    """A bug answers a problem with the request id, and the traceback goes to the log only."""
    from fastapi.testclient import TestClient

    @app.get("/boom")
    def boom() -> None:
        raise RuntimeError("secret internals")

    with TestClient(app, raise_server_exceptions=False) as client:
        response = client.get("/boom")
    body = assert_problem(response, 500)
    assert "secret" not in response.text
    assert body["request_id"] in body["detail"]


def test_a_write_that_waits_out_sqlites_busy_timeout_is_503_contention(database, monkeypatch):
    """Issue 38: SQLite's busy timeout answered 503 "unavailable", as if the database could
    not be reached; it is other writers holding the store: "contention", Retry-After."""
    import sqlite3

    from fastapi.testclient import TestClient

    import graph.db
    from app.config import Settings
    from app.main import create_app
    from graph.db import make_engine
    from tests.factories import admin_headers

    if database.url.get_backend_name() != "sqlite":
        pytest.skip("SQLite's busy timeout")
    monkeypatch.setattr(graph.db, "SQLITE_BUSY_TIMEOUT_MS", 300)
    engine = make_engine(str(database.url), connect_args={"timeout": 0.3})
    app = create_app(Settings(database_url=str(database.url), rate_limit=""), engine=engine)
    holder = sqlite3.connect(database.url.database, isolation_level=None)
    try:
        with TestClient(app) as http:
            http.headers.update(admin_headers(app.state.sessionmaker))
            holder.execute("BEGIN IMMEDIATE")  # another writer holds the store
            refused = assert_problem(http.post("/environments", json={"name": "waits"}), 503)
            assert refused["type"].endswith(":contention") and "busy timeout" in refused["detail"]
            assert refused["detail"].startswith("Other writers")
            holder.execute("ROLLBACK")
            assert http.post("/environments", json={"name": "waits"}).status_code == 201
    finally:
        holder.close()
        engine.dispose()
