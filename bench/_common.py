"""What the benches that load a service share (not a bench: nothing to run).

The key: a bench that starts its own servers on a fresh store (``tests.app.servers``)
sends the admin key :func:`tests.app.servers.headers_for` made in that store; one that
talks to a server already running takes its key as the CLI does
(``app.cli_http._key_headers``: AKG_API_KEY, else the local admin key file).
"""

from __future__ import annotations

import itertools
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import httpx2 as httpx
import numpy as np

__all__ = ["thread_load"]


def thread_load(base: str, method: str, path: str, bodies: list[bytes], seconds: float, *,
                headers: dict[str, str], connections: int = 50) -> dict[str, float]:
    """``connections`` Python threads sending ``method path`` for ``seconds``, posting
    ``bodies`` in turn, the next in line for each request as wrk does (none for a GET):
    requests per second and p50/p99 latency (ms). The stand-in for ``wrk`` where it is
    not installed: the threads share the cores with the server and overstate its latency.
    Every answer must be 200. Each connection sends at least one request, so a window
    shorter than the threads take to start (a loaded machine) still measures something."""
    latencies: list[float] = []
    lock, turn = threading.Lock(), itertools.count()
    deadline = time.perf_counter() + seconds

    def client(_: int) -> None:
        with httpx.Client(base_url=base, headers=headers, timeout=60) as http:
            while True:
                extra = ({"content": bodies[next(turn) % len(bodies)],
                          "headers": {"Content-Type": "application/json"}} if bodies else {})
                start = time.perf_counter()
                response = http.request(method, path, **extra)
                elapsed = time.perf_counter() - start
                assert response.status_code == 200, response.text
                with lock:
                    latencies.append(elapsed)
                if time.perf_counter() >= deadline:
                    return

    start = time.perf_counter()
    with ThreadPoolExecutor(connections) as pool:
        list(pool.map(client, range(connections)))
    wall = time.perf_counter() - start
    ms = np.array(latencies) * 1e3
    return {"rate": len(latencies) / wall, "p50": float(np.percentile(ms, 50)),
            "p99": float(np.percentile(ms, 99))}
