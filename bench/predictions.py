"""Predictions keep up with readers: POST /predictions against GET /health under the same
load, on SQLite and PostgreSQL, one server with 2 workers.

On a shared 2-core virtual machine absolute latencies are noise (the host steals CPU), so
the figures are ratios measured in one run: p99 of predictions / p99 of /health (target
at most 2) and throughput of predictions / throughput of /health (target at least 50%).
The readers (50 connections from ``wrk``, Debian package ``wrk``; without it 50 Python
threads, which share the cores with the server) ask what an environment of 100 objects
affords, the question dashboards and robots repeat; a second load mixes in
one outcome per second from a robot, so that the answer must be recomputed as the
posterior changes. Every request carries the admin key the bench makes in its store.

Run: ``.venv/bin/python bench/predictions.py [--quick] [--seconds N]`` (PostgreSQL from
AKG_TEST_POSTGRES_URL, default the local server; skipped if it does not answer).
``--quick``: 2-second loads and a 1-second warm-up: a check that the bench runs, not
figures to quote.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx2 as httpx
import numpy as np
from sqlalchemy.orm import sessionmaker

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.migrate import upgrade  # noqa: E402
from app.services.bundled_data import load_bundled_data  # noqa: E402
from bench._common import thread_load  # noqa: E402
from tests.app.servers import child_url, headers_for, servers  # noqa: E402
from tests.backends import fresh_database, postgres_unavailable  # noqa: E402

OBJECTS = 100
CONNECTIONS = 50

WRK_SCRIPT = """
local method, path, body = os.getenv("AKG_METHOD"), os.getenv("AKG_PATH"), os.getenv("AKG_BODY")
local key = os.getenv("AKG_AUTHORIZATION")
request = function()
  if method == "GET" then return wrk.format("GET", path, {["Authorization"] = key}) end
  return wrk.format("POST", path, {["Content-Type"] = "application/json",
                                   ["Authorization"] = key}, body)
end
done = function(summary, latency, requests)
  io.write(string.format("AKG %d %d %d %f %f %f\\n", summary.requests,
    summary.errors.status, summary.errors.connect + summary.errors.read
    + summary.errors.write + summary.errors.timeout,
    latency:percentile(50) / 1000, latency:percentile(99) / 1000, summary.duration / 1e6))
end
"""


def _environment(base: str) -> str:
    """An environment of OBJECTS random objects, and the bundled demonstrations' pools."""
    rng = np.random.default_rng(0)
    with httpx.Client(base_url=base, headers=headers_for(base), timeout=60) as http:
        schema = http.get("/property-categories").json()
        env = http.post("/environments", json={"name": "bench-100"}).json()
        items = [{"name": f"object-{i}", "environment_id": env["id"], "properties": {
            c["name"]: c["values"][int(rng.integers(len(c["values"])))]["name"] for c in schema}}
            for i in range(OBJECTS)]
        assert http.post("/objects/bulk", json={"items": items}).status_code == 201
        assert http.post("/hypotheses/generate", json={}).status_code == 200
        http.post("/actors", json={"name": "bench-robot", "kind": "robot"})
    return env["name"]


def load(base: str, method: str, path: str, body: str, seconds: int) -> dict[str, float]:
    wrk = shutil.which("wrk")
    if wrk is None:
        return thread_load(base, method, path, [body.encode()] if body else [], seconds,
                           headers=headers_for(base), connections=CONNECTIONS)
    with tempfile.TemporaryDirectory() as folder:
        script = Path(folder, "load.lua")
        script.write_text(WRK_SCRIPT)
        run = subprocess.run(
            [wrk, "-t1", f"-c{CONNECTIONS}", f"-d{seconds}s", "--timeout", "60s", "-s",
             str(script), base],
            env={**os.environ, "AKG_METHOD": method, "AKG_PATH": path, "AKG_BODY": body,
                 "AKG_AUTHORIZATION": headers_for(base)["Authorization"]},
            capture_output=True, text=True, check=True)
    line = next(x for x in run.stdout.splitlines() if x.startswith("AKG "))
    requests, bad_status, errors, p50, p99, duration = (float(v) for v in line.split()[1:])
    assert bad_status == 0 and errors == 0, run.stdout
    return {"rate": requests / duration, "p50": p50, "p99": p99}


def _outcomes(base: str, stop: threading.Event, count: list[int]) -> None:
    """One robot posting about one outcome a second (the posterior changes under load)."""
    with httpx.Client(base_url=base, headers=headers_for(base), timeout=60) as http:
        while not stop.is_set():
            http.post("/experiments/select", json={"environment": "toy", "strategy": "random",
                                                    "seed": count[0]})
            claimed = http.post("/experiments/next", json={"actor": "bench-robot"})
            if claimed.status_code == 200:
                e = claimed.json()
                http.post(f"/experiments/{e['id']}/outcome",
                          json={"actor": "bench-robot", "success": bool(count[0] % 2)})
                count[0] += 1
            stop.wait(1.0)


def _row(label: str, health: dict, predictions: dict) -> str:
    return (f"{label:<34} health p99 {health['p99']:7.1f} ms {health['rate']:7.0f}/s | "
            f"predictions p99 {predictions['p99']:7.1f} ms {predictions['rate']:7.0f}/s | "
            f"p99 ratio {predictions['p99'] / health['p99']:5.2f} (≤ 2)  "
            f"throughput {predictions['rate'] / health['rate']:5.0%} (≥ 50%)")


def bench(backend: str, seconds: int, warm: int) -> None:
    with tempfile.TemporaryDirectory() as folder, \
            fresh_database(backend, Path(folder)) as (engine, _):
        upgrade(engine)
        with sessionmaker(bind=engine)() as session:
            load_bundled_data(session=session, data_dir=ROOT / "data")
        with servers(child_url(engine), count=1, workers=2) as [base]:
            environment = _environment(base)
            body = f'{{"environment": "{environment}"}}'
            # Warm both workers' caches, then measure /health and predictions alternately.
            load(base, "POST", "/predictions", body, warm)
            health = load(base, "GET", "/health", "", seconds)
            predictions = load(base, "POST", "/predictions", body, seconds)
            print(f"[{backend}] " + _row("same question, beliefs unchanged", health,
                                         predictions), flush=True)
            stop, count = threading.Event(), [0]
            robot = threading.Thread(target=_outcomes, args=(base, stop, count))
            robot.start()
            try:
                health = load(base, "GET", "/health", "", seconds)
                predictions = load(base, "POST", "/predictions", body, seconds)
            finally:
                stop.set()
                robot.join()
            print(f"[{backend}] " + _row(f"with {count[0]} outcomes meanwhile", health,
                                         predictions), flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="2-second loads")
    parser.add_argument("--seconds", type=int, default=10, help="length of each load")
    args = parser.parse_args(argv)
    seconds, warm = (2, 1) if args.quick else (args.seconds, 2)
    if shutil.which("wrk") is None:
        print("(loads from 50 Python threads: install wrk for figures to quote)")
    bench("sqlite", seconds, warm)
    reason = postgres_unavailable()
    if reason:
        print(f"[postgresql] skipped: {reason}")
    else:
        bench("postgresql", seconds, warm)


if __name__ == "__main__":
    main()
