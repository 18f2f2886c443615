"""The Docker deployment without a Docker engine (none runs here): the compose file's and
the Dockerfile's structure, and the container's entrypoint script run as it is against
the local PostgreSQL: it waits for the database, migrates, loads the data, serves; a
second start loads nothing again; a database that never answers makes it give up."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import httpx2 as httpx
import pytest
import yaml
from sqlalchemy.engine import make_url

from app.config import PROJECT_ROOT
from tests.app.servers import child_url, free_port, wait_until_answers
from tests.backends import fresh_database

ENTRYPOINT = PROJECT_ROOT / "docker" / "entrypoint.sh"
COMPOSE = yaml.safe_load((PROJECT_ROOT / "docker-compose.yml").read_text())
DOCKERFILE = (PROJECT_ROOT / "Dockerfile").read_text()


def test_compose_runs_the_api_against_a_healthy_postgresql_with_volumes():
    services = COMPOSE["services"]
    assert set(services) == {"db", "akg"}
    db, api = services["db"], services["akg"]
    assert db["image"].startswith("postgres:")
    data = [v for v in db["volumes"] if v.endswith(":/var/lib/postgresql/data")]
    assert len(data) == 1 and data[0].split(":")[0] in COMPOSE["volumes"]
    assert "pg_isready" in " ".join(db["healthcheck"]["test"])
    assert api["build"] == "."
    assert api["depends_on"] == {"db": {"condition": "service_healthy"}}
    assert "/ready" in " ".join(api["healthcheck"]["test"])
    # The API's database URL names the db service with the credentials it was given.
    url = make_url(api["environment"]["AKG_DATABASE_URL"])
    env = db["environment"]
    assert (url.host, url.username, url.password, url.database) == (
        "db", env["POSTGRES_USER"], env["POSTGRES_PASSWORD"], env["POSTGRES_DB"])
    cypher = api["environment"]["AKG_CYPHER_DIR"]
    assert any(v.split(":")[0] in COMPOSE["volumes"] and v.endswith(f":{cypher}")
               for v in api["volumes"])
    [port] = api["ports"]
    assert port.endswith(":8000") and "AKG_PORT=8000" in DOCKERFILE


def test_the_image_holds_every_package_and_starts_with_the_entrypoint():
    copied = {line.split()[1] for line in DOCKERFILE.splitlines() if line.startswith("COPY ")}
    project = tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())
    packages = {p.rstrip("*") for p in project["tool"]["setuptools"]["packages"]["find"]
                ["include"]}
    assert packages == {"app", "graph", "learning", "planner", "sim"}
    assert packages | {"migrations", "data", "docker"} <= copied
    [entry] = re.findall(r'^ENTRYPOINT \["([^"]+)"\]', DOCKERFILE, re.M)
    assert entry == "/srv/akg/docker/entrypoint.sh" and "WORKDIR /srv/akg" in DOCKERFILE
    assert os.access(ENTRYPOINT, os.X_OK)
    assert "HEALTHCHECK" in DOCKERFILE and "/ready" in DOCKERFILE


def _start(url: str, port: int, log: Path, **extra: str) -> subprocess.Popen:
    env = {**os.environ, "AKG_DATABASE_URL": url, "AKG_PORT": str(port),
           "AKG_LOG_LEVEL": "warning", "AKG_CYPHER_DIR": str(log.parent / "cypher"),
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}", **extra}
    sink = open(log, "w")
    return subprocess.Popen(["sh", str(ENTRYPOINT)], env=env, stdout=sink,
                            stderr=subprocess.STDOUT, cwd=log.parent)


def _stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    proc.wait(timeout=20)


@pytest.mark.process
@pytest.mark.postgres
def test_the_entrypoint_waits_migrates_loads_and_serves_and_restarts(tmp_path):
    with fresh_database("postgresql", tmp_path) as (engine, _):
        url = child_url(engine)
        for start in ("first", "second"):
            port = free_port()
            log = tmp_path / f"{start}.log"
            proc = _start(url, port, log)
            try:
                base = f"http://127.0.0.1:{port}"
                wait_until_answers(base, proc, log.read_text, path="/ready", seconds=120)
                toy = httpx.get(f"{base}/objects", params={"environment": "toy"}).json()
                assert toy["total"] == 15
            finally:
                _stop(proc)
            text = log.read_text()
            assert "answered after" in text and "database at revision" in text
            created = [int(n) for n in re.findall(r"created\s+(\d+)", text)]
            assert created and (sum(created) > 0 if start == "first" else sum(created) == 0)


@pytest.mark.process
def test_the_entrypoint_gives_up_on_a_database_that_never_answers(tmp_path):
    closed = free_port()
    url = f"postgresql+psycopg://akg:secret@127.0.0.1:{closed}/akg"
    log = tmp_path / "server.log"
    started = time.monotonic()
    proc = _start(url, free_port(), log, AKG_DB_WAIT_SECONDS="2")
    assert proc.wait(timeout=60) == 1
    assert time.monotonic() - started < 30
    text = log.read_text()
    assert "did not answer within 2 s" in text and "secret" not in text
    assert "database at revision" not in text  # it never went on to migrate
