"""What open event streams cost the others: ``/health`` latency with 0, 100 and 500
streams open on one server process, while events are being written (figures for the
closing note; issue 38 asks for p99 within 2x of the no-stream figure up to the cap).

The streams are held by a separate process (asyncio, one connection each); the probe
sends ``GET /health`` one request after another from this one; a writer proposes an
experiment every 0.2 s, so every stream has events to be sent. SQLite store.

Run: ``.venv/bin/python bench/event_streams.py [--quick]``; ``--quick``: 0, 20 and 50
streams, 50 probes each: a check that the bench runs, not figures to quote.
"""

from __future__ import annotations

import argparse
import asyncio
import multiprocessing
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx2 as httpx
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.app.servers import akg, headers_for, servers  # noqa: E402


def _hold(base: str, count: int, ready, stop) -> None:
    """Open ``count`` streams and read them until ``stop`` is set."""
    async def main() -> None:
        opened = 0
        async with httpx.AsyncClient(base_url=base, timeout=None,
                                     limits=httpx.Limits(max_connections=count + 10)) as http:
            async def one() -> None:
                nonlocal opened
                async with http.stream("GET", "/events", params={"after": 10**9}) as response:
                    assert response.status_code == 200, response.status_code
                    opened += 1
                    async for _ in response.aiter_lines():
                        if stop.is_set():
                            return
            tasks = [asyncio.create_task(one()) for _ in range(count)]
            while opened < count:
                await asyncio.sleep(0.1)
            ready.set()
            while not stop.is_set():
                await asyncio.sleep(0.1)
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
    asyncio.run(main())


def _probe(base: str, n: int) -> tuple[float, float]:
    latencies = []
    with httpx.Client(base_url=base, timeout=60) as http:
        for _ in range(n):
            start = time.perf_counter()
            assert http.get("/health").status_code == 200
            latencies.append((time.perf_counter() - start) * 1e3)
            time.sleep(0.01)
    return statistics.median(latencies), float(np.percentile(latencies, 99))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="0, 20 and 50 streams")
    parser.add_argument("--streams", default="0,100,500",
                        help="the numbers of open streams to measure at (comma-separated)")
    args = parser.parse_args(argv)
    counts = tuple(int(n) for n in args.streams.split(","))
    counts, probes = ((0, 20, 50), 50) if args.quick else (counts, 400)
    with tempfile.TemporaryDirectory(prefix="akg-streams-") as folder:
        url = f"sqlite:///{Path(folder) / 'akg.db'}"
        assert akg("migrate", url=url).returncode == 0
        assert akg("load-data", url=url).returncode == 0
        env = {"AKG_MAX_EVENT_STREAMS": str(max(counts)),
               "AKG_MAX_EVENT_STREAMS_PER_CLIENT": str(max(counts))}
        with servers(url, count=1, env=env) as [base]:
            with httpx.Client(base_url=base, headers=headers_for(base), timeout=60) as http:
                assert http.post("/hypotheses/generate", json={}).status_code == 200
            writing = threading.Event()

            def write() -> None:
                with httpx.Client(base_url=base, headers=headers_for(base), timeout=60) as w:
                    while writing.is_set():
                        w.post("/experiments/select", json={"environment": "toy"})
                        time.sleep(0.2)

            print(f"GET /health, {probes} requests one after another, an experiment "
                  "proposed every 0.2 s meanwhile:", flush=True)
            print(f"{'streams':>8} {'p50 ms':>8} {'p99 ms':>8} {'p99 / no streams':>17}",
                  flush=True)
            baseline = None
            context = multiprocessing.get_context("spawn")
            for count in counts:
                ready, stop = context.Event(), context.Event()
                holder = context.Process(target=_hold, args=(base, count, ready, stop))
                if count:
                    holder.start()
                    assert ready.wait(120), f"{count} streams did not open"
                writing.set()
                writer = threading.Thread(target=write)
                writer.start()
                p50, p99 = _probe(base, probes)
                writing.clear()
                writer.join()
                if count:
                    stop.set()
                    holder.join(60)
                baseline = baseline or p99
                print(f"{count:>8} {p50:>8.1f} {p99:>8.1f} {p99 / baseline:>16.2f}x",
                      flush=True)
                time.sleep(1.0)  # the server sees the streams go


if __name__ == "__main__":
    main()
