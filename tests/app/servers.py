"""Real ``akg serve`` processes for tests that need concurrency across processes."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

import httpx2 as httpx

AKG = shutil.which("akg", path=str(Path(sys.executable).parent)) or "akg"


def child_url(engine) -> str:
    """A URL a child process can use to reach exactly the test's database (and schema)."""
    url = engine.url
    if url.get_backend_name() == "postgresql":
        with engine.connect() as connection:
            schema = connection.exec_driver_sql("SELECT current_schema()").scalar()
        url = url.update_query_dict({"options": f"-csearch_path={schema}"})
    return url.render_as_string(hide_password=False)


def akg(*args: str, url: str, timeout: float = 120, key: str | None = None,
        env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``akg`` on the database ``url``; ``key`` is its AKG_API_KEY (the HTTP commands
    send it). Without one, no key file of the developer's is picked up either."""
    env = {**os.environ, "AKG_DATABASE_URL": url, "AKG_LOG_LEVEL": "warning",
           "AKG_API_KEY": key or "", "AKG_LOCAL_KEY_FILE": os.devnull, **(env or {})}
    return subprocess.run([AKG, *args], env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)


def admin_key(url: str) -> str:
    """A new admin key in the (migrated) database ``url``, made by ``akg keys create``."""
    import json
    import secrets

    made = akg("keys", "create", f"tests-{secrets.token_hex(4)}", "--scope", "admin",
               "--json", url=url)
    assert made.returncode == 0, made.stdout + made.stderr
    return json.loads(made.stdout)["secret"]


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def wait_until_answers(base: str, proc: subprocess.Popen, output: Callable[[], str], *,
                       path: str = "/health", seconds: float = 30) -> None:
    """Poll ``base + path`` until it answers 200; fail with ``output()`` (what the server
    wrote) if ``proc`` exits first or ``seconds`` pass."""
    deadline = time.monotonic() + seconds
    while True:
        try:
            if httpx.get(f"{base}{path}", timeout=1).status_code == 200:
                return
        except httpx.TransportError:
            pass
        assert proc.poll() is None, output()
        assert time.monotonic() < deadline, f"no answer within {seconds:g} s: {output()}"
        time.sleep(0.2)


#: The admin key's headers for each base URL :func:`servers` started.
HEADERS: dict[str, dict[str, str]] = {}


def headers_for(base: str) -> dict[str, str]:
    """Headers with an admin key of the server at ``base`` (started by :func:`servers`)."""
    return HEADERS[base]


def _admin_headers(url: str) -> dict[str, str]:
    from graph.db import make_engine, make_sessionmaker
    from tests.factories import admin_headers

    engine = make_engine(url)
    try:
        return admin_headers(make_sessionmaker(engine))
    finally:
        engine.dispose()


#: The server process behind each base URL :func:`servers` started (its pid, whether it
#: still runs).
PROCESSES: dict[str, subprocess.Popen] = {}


@contextmanager
def servers(url: str, count: int = 2, workers: int = 1, env: dict[str, str] | None = None):
    """Start ``count`` server processes on one (migrated) database; yield their base URLs.
    An admin key is made for them: :func:`headers_for` gives it. Their rate limit is off
    unless ``env`` sets ``AKG_RATE_LIMIT``."""
    procs, bases = [], []
    headers = _admin_headers(url)
    try:
        for _ in range(count):
            port = free_port()
            environment = {**os.environ, "AKG_DATABASE_URL": url, "AKG_PORT": str(port),
                           "AKG_LOG_LEVEL": "warning", "AKG_WORKERS": str(workers),
                           "AKG_RATE_LIMIT": "", **(env or {})}
            procs.append(subprocess.Popen([AKG, "serve"], env=environment,
                                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                          text=True))
            bases.append(f"http://127.0.0.1:{port}")
            HEADERS[bases[-1]] = headers
            PROCESSES[bases[-1]] = procs[-1]
        for proc, base in zip(procs, bases):
            wait_until_answers(base, proc, lambda p=proc: p.stdout.read() if p.stdout else "")
        yield bases
    finally:
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.wait(timeout=10)
