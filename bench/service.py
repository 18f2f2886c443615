"""Service benchmark on SQLite and PostgreSQL (figures for the closing note).

1. Store and load a belief whose pool has 2^20 = 1,048,576 models (bulk model rows).
2. Outcome posting with 8 concurrent robots over two server processes, for carry pools of
   1,024 and 131,072 models: throughput and p50/p99 latency of POST .../outcome.
3. POST /predictions for 100 ad-hoc objects with 50 concurrent readers: p50/p99, for
   bodies that are all different (each computed) and all the same (answered from cache).

Run: ``.venv/bin/python bench/service.py [--quick]`` (PostgreSQL from AKG_TEST_POSTGRES_URL,
default the local server; skipped if it does not answer). ``--quick`` stores a 131,072-model
pool, posts 20 outcomes to the 1,024-model pool and loads predictions for 2 s: a check that
the bench runs, not figures to quote. Every request carries the admin key the bench makes
in its store.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import httpx2 as httpx
import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import sessionmaker

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.migrate import upgrade  # noqa: E402
from app.services.bundled_data import load_bundled_data  # noqa: E402
from graph.learning_store import load_belief, save_belief, universe_of  # noqa: E402
from graph.models import Affordance, Belief  # noqa: E402
from graph.repositories.property_schema import list_categories  # noqa: E402
from learning.belief import RoleBelief  # noqa: E402
from learning.generation import PoolCounts, superset_space  # noqa: E402
from learning.pools import AffordanceBelief  # noqa: E402
from bench._common import thread_load  # noqa: E402
from tests.app.servers import child_url, headers_for, servers  # noqa: E402
from tests.backends import fresh_database, postgres_unavailable  # noqa: E402

SALIENT = {1_024: (2, 2, 1, 1, 1, 1, 1, 1), 131_072: (2, 2, 3, 3, 2, 2, 2, 1),
           1_048_576: (2, 2, 3, 3, 2, 3, 2, 3)}
ROBOTS = 8


@dataclass(frozen=True)
class Sizes:
    """What one run of the bench measures."""

    stored_pool: int  # models of the pool stored and loaded (a key of SALIENT)
    outcome_pools: tuple[int, ...]  # carry pools outcomes are posted to
    outcomes: int
    bodies: int  # distinct prediction bodies
    seconds: int  # of each prediction load
    settle: float  # seconds let pass before each prediction load


FULL = Sizes(stored_pool=1_048_576, outcome_pools=(1_024, 131_072), outcomes=160,
             bodies=3000, seconds=10, settle=3)
QUICK = Sizes(stored_pool=131_072, outcome_pools=(1_024,), outcomes=20, bodies=200, seconds=2,
              settle=1)


def install_carry_pool(engine, size: int) -> tuple[float, float]:
    """Replace carry's belief by a salient super-set pool of ``size`` models; returns the
    seconds to store (commit included) and to load it."""
    with sessionmaker(bind=engine)() as session:
        universe = universe_of(list_categories(session))
        carry = session.scalars(select(Affordance).where(Affordance.name == "carry")).one()
        space = superset_space(universe, [(1 << k) - 1 for k in SALIENT[size]])
        assert space.size == size
        belief = AffordanceBelief("carry", ("tool",), universe,
                                  {"tool": PoolCounts(2 ** 52, space.size, space.size)},
                                  single=RoleBelief(space, 0.05))
        start = time.perf_counter()
        save_belief(session, affordance_id=carry.id, belief=belief, threshold=0.2, evidence=0)
        session.commit()
        stored = time.perf_counter() - start
        row = session.scalars(select(Belief).where(Belief.affordance_id == carry.id)).one()
        start = time.perf_counter()
        load_belief(session, row, name="carry", roles=("tool",))
        loaded = time.perf_counter() - start
    return stored, loaded


def percentiles(samples: list[float]) -> str:
    a = np.array(samples) * 1e3
    return f"p50 {np.percentile(a, 50):6.1f} ms  p99 {np.percentile(a, 99):6.1f} ms"


def robots(bases: list[str], outcomes: int) -> tuple[float, list[float]]:
    lock = threading.Lock()
    latencies: list[float] = []

    def robot(i: int) -> None:
        name = f"robot-{i}"
        base = bases[i % len(bases)]
        with httpx.Client(base_url=base, headers=headers_for(base), timeout=60) as http:
            while True:
                with lock:
                    if len(latencies) >= outcomes:
                        return
                http.post("/experiments/select", json={"environment": "toy", "k": 1,
                                                        "strategy": "random", "seed": i,
                                                        "affordances": ["carry"]})
                claimed = http.post("/experiments/next", json={"actor": name})
                if claimed.status_code != 200:  # 204: another robot took it
                    continue
                e = claimed.json()
                start = time.perf_counter()
                response = http.post(f"/experiments/{e['id']}/outcome",
                                     json={"actor": name, "success": bool(e["id"] % 2)},
                                     headers={"Idempotency-Key": str(uuid.uuid4())})
                elapsed = time.perf_counter() - start
                assert response.status_code == 200, response.text
                with lock:
                    latencies.append(elapsed)

    start = time.perf_counter()
    with ThreadPoolExecutor(ROBOTS) as pool:
        list(pool.map(robot, range(ROBOTS)))
    return time.perf_counter() - start, latencies


def prediction_bodies(base: str, count: int) -> list[bytes]:
    """``count`` request bodies, each about 100 random ad-hoc objects."""
    rng = np.random.default_rng(0)
    with httpx.Client(base_url=base, headers=headers_for(base)) as http:
        schema = http.get("/property-categories").json()

    def body_of() -> bytes:
        objects = [{"name": f"o{i}", "properties": {
            c["name"]: c["values"][int(rng.integers(len(c["values"])))]["name"] for c in schema}}
            for i in range(100)]
        return json.dumps({"objects": objects, "affordances": ["carry", "place"],
                           "top_pairs": 10}).encode()

    return [body_of() for _ in range(count)]


#: wrk script: POST the bodies of a file (one per line) in turn, one sequence per connection.
WRK_SCRIPT = """
local bodies = {}
for line in io.lines(os.getenv("AKG_BENCH_BODIES")) do bodies[#bodies + 1] = line end
local key = os.getenv("AKG_AUTHORIZATION")
local n = 0
request = function()
  n = n + 1
  return wrk.format("POST", "/predictions", {["Content-Type"] = "application/json",
                                             ["Authorization"] = key},
                    bodies[(n - 1) % #bodies + 1])
end
done = function(summary, latency, requests)
  io.write(string.format("AKG %d %d %f %f %f\\n", summary.requests,
    summary.errors.status + summary.errors.connect + summary.errors.read
    + summary.errors.write + summary.errors.timeout,
    latency:percentile(50) / 1000, latency:percentile(99) / 1000, summary.duration / 1e6))
end
"""


def cpu_ticks() -> np.ndarray:
    """Machine-wide (busy, steal, all) clock ticks from /proc/stat (Linux)."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    user, nice, system, idle, iowait, irq, softirq, steal = fields[:8]
    return np.array([user + nice + system + irq + softirq, steal, sum(fields[:8])])


def readers(base: str, bodies: list[bytes], seconds: int = 10) -> str:
    """50 concurrent readers posting ``bodies`` in turn. The load comes from wrk (Debian
    package ``wrk``), which leaves the cores to the server; without it, from 50 Python
    threads, which share the 2 cores with the server and overstate its latency."""
    wrk = shutil.which("wrk")
    if wrk is None:
        return _thread_readers(base, bodies, seconds)
    with tempfile.TemporaryDirectory() as folder:
        script, lines = Path(folder, "post.lua"), Path(folder, "bodies.jsonl")
        script.write_text(WRK_SCRIPT)
        lines.write_bytes(b"\n".join(bodies) + b"\n")
        before = cpu_ticks()
        run = subprocess.run([wrk, "-t1", "-c50", f"-d{seconds}s", "--timeout", "60s", "-s",
                              str(script), base],
                             env={**os.environ, "AKG_BENCH_BODIES": str(lines),
                                  "AKG_AUTHORIZATION": headers_for(base)["Authorization"]},
                             capture_output=True, text=True, check=True)
        busy, steal, total = cpu_ticks() - before
    line = next(x for x in run.stdout.splitlines() if x.startswith("AKG "))
    requests, errors, p50, p99, duration = line.split()[1:]
    assert int(errors) == 0, run.stdout
    tick = 1 / os.sysconf("SC_CLK_TCK")
    # CPU per request (server, wrk and kernel together) does not depend on what the host
    # takes from this virtual machine; steal says how much it took during the run.
    return (f"p50 {float(p50):6.1f} ms  p99 {float(p99):6.1f} ms  "
            f"{int(requests) / float(duration):.0f} requests/s (wrk), "
            f"{busy * tick / int(requests) * 1e3:.2f} ms CPU/request, "
            f"steal {steal / total:.0%}")


def _thread_readers(base: str, bodies: list[bytes], seconds: int) -> str:
    load = thread_load(base, "POST", "/predictions", bodies, seconds, headers=headers_for(base))
    return (f"p50 {load['p50']:6.1f} ms  p99 {load['p99']:6.1f} ms  "
            f"{load['rate']:.0f} requests/s (Python threads; install wrk)")


def bench(backend: str, sizes: Sizes) -> None:
    with tempfile.TemporaryDirectory() as folder, \
            fresh_database(backend, Path(folder)) as (engine, _):
        upgrade(engine)
        with sessionmaker(bind=engine)() as session:
            load_bundled_data(session=session, data_dir=ROOT / "data")
        stored, loaded = install_carry_pool(engine, sizes.stored_pool)
        print(f"[{backend}] {sizes.stored_pool:,}-model pool: store {stored:.2f} s, "
              f"load {loaded * 1e3:.0f} ms")
        url = child_url(engine)
        with servers(url, count=2) as bases:
            with httpx.Client(base_url=bases[0], headers=headers_for(bases[0]),
                              timeout=60) as http:
                assert http.post("/hypotheses/generate", json={}).status_code == 200
                for i in range(ROBOTS):
                    http.post("/actors", json={"name": f"robot-{i}", "kind": "robot"})
            for size in sizes.outcome_pools:
                install_carry_pool(engine, size)
                seconds, latencies = robots(bases, sizes.outcomes)
                print(f"[{backend}] outcomes, carry pool {size:>7,} models, {ROBOTS} robots, "
                      f"2 servers: {len(latencies) / seconds:6.1f} outcomes/s  "
                      f"{percentiles(latencies)}")
            with httpx.Client(base_url=bases[0], headers=headers_for(bases[0]),
                              timeout=60) as http:
                assert http.post("/hypotheses/generate", json={}).status_code == 200
        with servers(url, count=1, workers=2) as [base]:
            distinct = prediction_bodies(base, sizes.bodies)
            for bodies, label in ((distinct[:1], "all the same"), (distinct, "all different")):
                time.sleep(sizes.settle)  # let the server finish what a load left queued
                print(f"[{backend}] POST /predictions, 100 objects, 50 concurrent readers, "
                      f"requests {label}, 1 server x 2 workers: "
                      f"{readers(base, bodies, sizes.seconds)}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="a smaller pool, fewer outcomes, shorter loads")
    sizes = QUICK if parser.parse_args(argv).quick else FULL
    bench("sqlite", sizes)
    reason = postgres_unavailable()
    if reason:
        print(f"[postgresql] skipped: {reason}")
    else:
        bench("postgresql", sizes)


if __name__ == "__main__":
    main()
