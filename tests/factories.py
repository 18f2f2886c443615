"""Row factories over the HTTP API, and checks shared by the API tests."""

from __future__ import annotations

import itertools
from typing import Any

from fastapi.testclient import TestClient

PROBLEM_JSON = "application/problem+json"

#: Every category of the bundled schema, with one valid value each.
RED_CUBE = {"size": "small", "weight": "light", "color": "red", "material": "organic",
            "rigidity": "hard", "concavity": "none", "surface": "medium", "shape": "cube",
            "height": "raised"}

_names = itertools.count(1)


def unique(prefix: str) -> str:
    return f"{prefix}-{next(_names)}"


def created(response) -> dict[str, Any]:
    assert response.status_code == 201, response.text
    return response.json()


def assert_problem(response, status: int, field: str | None = None) -> dict[str, Any]:
    """The response is an RFC 9457 problem with ``status`` naming ``field``."""
    assert response.status_code == status, response.text
    assert response.headers["content-type"].startswith(PROBLEM_JSON)
    body = response.json()
    assert body["status"] == status
    assert body["type"].startswith("urn:akg:problem:")
    assert body["title"] and body["detail"]
    if field is not None:
        assert body.get("field") == field, body
    return body


def environment(client: TestClient, **fields: Any) -> dict[str, Any]:
    return created(client.post("/environments", json={"name": unique("env"), **fields}))


def obj(client: TestClient, environment_id: int, **fields: Any) -> dict[str, Any]:
    body = {"name": unique("obj"), "environment_id": environment_id,
            "properties": dict(RED_CUBE), **fields}
    return created(client.post("/objects", json=body))


def affordance(client: TestClient, roles: list[str], **fields: Any) -> dict[str, Any]:
    return created(client.post("/affordances", json={"name": unique("aff"), "roles": roles,
                                                     **fields}))


def actor(client: TestClient, kind: str = "robot", **fields: Any) -> dict[str, Any]:
    return created(client.post("/actors", json={"name": unique("actor"), "kind": kind,
                                                **fields}))


def counts(client: TestClient) -> dict[str, int]:
    """Totals of every listable resource, to show that a refused request wrote nothing."""
    totals = {path: client.get(path, params={"limit": 1}).json()["total"]
              for path in ("/environments", "/objects", "/affordances", "/actors", "/actions")}
    schema = client.get("/property-categories").json()
    totals["categories"] = len(schema)
    totals["values"] = sum(len(c["values"]) for c in schema)
    return totals


def copy_of(client, name: str) -> tuple[str, list[dict[str, Any]]]:
    """A new environment holding copies (same names and properties) of the objects of
    environment ``name``, and no ground truth; works with TestClient and httpx.Client."""
    made = created(client.post("/environments", json={"name": unique(f"{name}-copy")}))
    source = client.get("/objects", params={"environment": name, "limit": 100}).json()["items"]
    copies = [created(client.post("/objects", json={
        "name": o["name"], "environment_id": made["id"], "properties": o["properties"],
        **({"attributes": o["attributes"]} if o.get("attributes") else {})}))
        for o in source]
    return made["name"], copies


def migration_head() -> str:
    """The newest migration's revision id (the one head of migrations/)."""
    from alembic.script import ScriptDirectory

    from app.migrate import alembic_config

    [head] = ScriptDirectory.from_config(alembic_config()).get_heads()
    return head


def admin_headers(sessions) -> dict[str, str]:
    """Headers with a new admin key, committed through ``sessions`` (a sessionmaker)."""
    import secrets

    from app.services.keys import create_key

    with sessions() as session:
        secret = create_key(session=session, name=f"tests-{secrets.token_hex(4)}",
                            scopes=["admin"]).secret
    return {"Authorization": f"Bearer {secret}"}


def keyed_client(app):
    """A TestClient of ``app`` that sends a new admin key (app.auth)."""
    from fastapi.testclient import TestClient

    return TestClient(app, headers=admin_headers(app.state.write_sessionmaker))


def bundled_app(engine, folder):
    """The service on ``engine``'s empty database, migrated and loaded with the bundled
    data (committed: other connections and processes see it); its Cypher projection
    under ``folder``."""
    from sqlalchemy.orm import sessionmaker

    from app.config import PROJECT_ROOT, Settings
    from app.main import create_app
    from app.migrate import upgrade
    from app.services.bundled_data import load_bundled_data

    upgrade(engine)
    with sessionmaker(bind=engine)() as session:
        load_bundled_data(session=session, data_dir=PROJECT_ROOT / "data")
    app = create_app(Settings(database_url=str(engine.url)), engine=engine)
    app.state.cypher_root = folder / "cypher"
    return app
