"""How long a write waits on SQLite with 8 robots: every write's latency (propose, claim,
post the outcome) while 8 robots share two server processes on one SQLite file and the
pools are regenerated meanwhile, as in ``tests/app/test_lost_updates.py`` (figures for
the closing note; issue 38, part 6). A write that waits out SQLite's 15 s busy timeout
answers 503 ``contention`` and is retried.

Run: ``.venv/bin/python bench/sqlite_writers.py [--quick] [--outcomes N]``; ``--quick``: 5
outcomes per robot, a check that the bench runs, not figures to quote.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx2 as httpx
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.app.servers import akg, headers_for, servers  # noqa: E402

ROBOTS = 8


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="5 outcomes per robot")
    parser.add_argument("--outcomes", type=int, default=40, help="outcomes per robot")
    args = parser.parse_args(argv)
    per_robot = 5 if args.quick else args.outcomes
    with tempfile.TemporaryDirectory(prefix="akg-writers-") as folder:
        url = f"sqlite:///{Path(folder) / 'akg.db'}"
        assert akg("migrate", url=url).returncode == 0
        assert akg("load-data", url=url).returncode == 0
        with servers(url, count=2, env={"AKG_MAX_CLAIMS_PER_ACTOR": "100"}) as bases:
            with httpx.Client(base_url=bases[0], headers=headers_for(bases[0]),
                              timeout=60) as http:
                assert http.post("/hypotheses/generate", json={}).status_code == 200
                for i in range(ROBOTS):
                    http.post("/actors", json={"name": f"writer-{i}", "kind": "robot"})
            lock, latencies, refused = threading.Lock(), [], [0]
            stop = threading.Event()

            def write(http, method, path, **kw):
                while True:
                    start = time.perf_counter()
                    response = http.request(method, path, **kw)
                    with lock:
                        latencies.append(time.perf_counter() - start)
                    if response.status_code != 503:
                        return response
                    with lock:
                        refused[0] += 1

            def robot(i: int) -> None:
                base = bases[i % 2]
                with httpx.Client(base_url=base, headers=headers_for(base), timeout=120) as http:
                    done = 0
                    while done < per_robot:
                        write(http, "POST", "/experiments/select", json={
                            "environment": "toy", "k": 1, "strategy": "random",
                            "seed": i * 1000 + done})
                        claimed = write(http, "POST", "/experiments/next",
                                        json={"actor": f"writer-{i}"})
                        if claimed.status_code != 200:
                            continue
                        e = claimed.json()
                        answer = write(http, "POST", f"/experiments/{e['id']}/outcome",
                                       json={"actor": f"writer-{i}", "success": bool(e["id"] % 2)},
                                       headers={"Idempotency-Key": str(uuid.uuid4())})
                        assert answer.status_code == 200, answer.text
                        done += 1

            def regenerate() -> None:
                with httpx.Client(base_url=bases[1], headers=headers_for(bases[1]),
                                  timeout=120) as http:
                    while not stop.is_set():
                        write(http, "POST", "/hypotheses/generate", json={})
                        stop.wait(2.0)

            regenerating = threading.Thread(target=regenerate)
            regenerating.start()
            started = time.perf_counter()
            with ThreadPoolExecutor(ROBOTS) as pool:
                list(pool.map(robot, range(ROBOTS)))
            wall = time.perf_counter() - started
            stop.set()
            regenerating.join()
    ms = np.array(latencies) * 1e3
    print(f"{ROBOTS} robots, 2 server processes, one SQLite file, pools regenerated every 2 s:")
    print(f"writes {len(ms)} in {wall:.1f} s; latency p50 {np.percentile(ms, 50):.1f} ms, "
          f"p99 {np.percentile(ms, 99):.1f} ms, max {ms.max():.0f} ms; "
          f"over 1 s: {int((ms > 1000).sum())}; 503 after the busy timeout: {refused[0]}")


if __name__ == "__main__":
    main()
