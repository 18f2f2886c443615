"""The ``akg`` console script, run as a real process: migrate, load-data (twice), serve."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx2 as httpx
import pytest

from tests.backends import BACKENDS, fresh_database

AKG = shutil.which("akg", path=str(Path(sys.executable).parent)) or "akg"


def _url_for(engine) -> str:
    """A URL a child process can use to reach exactly the test's database (and schema)."""
    url = engine.url
    if url.get_backend_name() == "postgresql":
        with engine.connect() as connection:
            schema = connection.exec_driver_sql("SELECT current_schema()").scalar()
        url = url.update_query_dict({"options": f"-csearch_path={schema}"})
    return url.render_as_string(hide_password=False)


def _akg(*args: str, url: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "AKG_DATABASE_URL": url, "AKG_LOG_LEVEL": "warning"}
    return subprocess.run([AKG, *args], env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)


@pytest.mark.parametrize("backend", BACKENDS)
def test_migrate_then_load_data_twice(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (engine, _):
        url = _url_for(engine)
        migrated = _akg("migrate", url=url)
        assert migrated.returncode == 0, migrated.stderr
        assert "revision 0003" in migrated.stdout
        first = _akg("load-data", url=url)
        assert first.returncode == 0, first.stderr
        assert "objects" in first.stdout and "created  47" in first.stdout
        second = _akg("load-data", url=url)
        assert second.returncode == 0, second.stderr
        lines = [line.split() for line in second.stdout.splitlines() if "created" in line]
        assert lines and all(line[line.index("created") + 1] == "0" for line in lines)


def test_load_data_reports_a_bad_data_dir(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert _akg("migrate", url=url).returncode == 0
    result = _akg("load-data", "--data-dir", str(tmp_path / "nowhere"), url=url)
    assert result.returncode == 1
    assert "property_schema.json: missing" in result.stderr


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_serve_answers_over_http(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert _akg("migrate", url=url).returncode == 0
    assert _akg("load-data", url=url).returncode == 0
    port = _free_port()
    env = {**os.environ, "AKG_DATABASE_URL": url, "AKG_PORT": str(port),
           "AKG_LOG_LEVEL": "warning"}
    server = subprocess.Popen([AKG, "serve"], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    try:
        base = f"http://127.0.0.1:{port}"
        deadline = time.monotonic() + 30
        while True:
            try:
                if httpx.get(f"{base}/health", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            assert server.poll() is None, server.stdout.read() if server.stdout else ""
            assert time.monotonic() < deadline, "server did not start within 30 s"
            time.sleep(0.2)
        assert httpx.get(f"{base}/ready").json()["status"] == "ready"
        toy = httpx.get(f"{base}/objects", params={"environment": "toy"}).json()
        assert toy["total"] == 9
        missing = httpx.get(f"{base}/objects/424242")
        assert missing.status_code == 404
        assert missing.headers["content-type"].startswith("application/problem+json")
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.mark.slow
def test_http_commands_drive_the_loop(tmp_path):
    """demonstrate, generate, select, claim, outcome, predict and run, over HTTP."""
    import json as _json

    from tests.app.servers import servers
    from tests.app.test_runs import toy_labels

    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert _akg("migrate", url=url).returncode == 0
    assert _akg("load-data", url=url).returncode == 0
    with servers(url, count=1) as [base]:
        def cli(*args):
            result = _akg(*args, "--url", base, url=url)
            assert result.returncode == 0, result.stdout + result.stderr
            return result.stdout

        assert "Red Cube" in cli("demonstrate", "--affordance", "carry", "--tool", "Red Cube",
                                 "--environment", "toy")
        pools = _json.loads(cli("generate", "--json"))["pools"]
        assert {p["affordance"] for p in pools} == {"carry", "place", "stack", "insert"}
        assert "consistent" in cli("generate", "--affordance", "carry")
        [proposed] = _json.loads(cli("select", "--environment", "toy", "--json"))
        claimed = _json.loads(cli("claim", "--actor", "pr2", "--json"))
        assert claimed["id"] == proposed["id"] and claimed["claimed_by"] == "pr2"
        first = cli("outcome", str(claimed["id"]), "--failure", "--key", "cli-1", "--json")
        assert cli("outcome", str(claimed["id"]), "--failure", "--key", "cli-1", "--json") == first
        table = cli("predict", "--environment", "breakfast", "--affordance", "carry")
        assert "Cereal Box" in table and "certainty" in table
        refused = _akg("outcome", str(claimed["id"]), "--success", "--url", base, url=url)
        assert refused.returncode == 1 and "error 409" in refused.stdout
        httpx.put(f"{base}/ground-truth", json={"environment": "toy",
                                                "labels": toy_labels(httpx.Client(base_url=base))})
        final = _json.loads(cli("run", "--environment", "toy", "--max-experiments", "60",
                                "--json"))
        assert final["status"] == "done" and final["experiments_done"] > 0
