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


def akg(*args: str, url: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "AKG_DATABASE_URL": url, "AKG_LOG_LEVEL": "warning"}
    return subprocess.run([AKG, *args], env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)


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


@contextmanager
def servers(url: str, count: int = 2, workers: int = 1):
    """Start ``count`` server processes on one database; yield their base URLs."""
    procs, bases = [], []
    try:
        for _ in range(count):
            port = free_port()
            env = {**os.environ, "AKG_DATABASE_URL": url, "AKG_PORT": str(port),
                   "AKG_LOG_LEVEL": "warning", "AKG_WORKERS": str(workers)}
            procs.append(subprocess.Popen([AKG, "serve"], env=env, stdout=subprocess.PIPE,
                                          stderr=subprocess.STDOUT, text=True))
            bases.append(f"http://127.0.0.1:{port}")
        for proc, base in zip(procs, bases):
            wait_until_answers(base, proc, lambda p=proc: p.stdout.read() if p.stdout else "")
        yield bases
    finally:
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.wait(timeout=10)
