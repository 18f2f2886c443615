"""What a flood costs another robot: its ``GET /experiments`` p50/p99, polling 20 times a
second, before and during each kind of flood against one server process (SQLite): a
valid key sending as fast as it can (held at its rate limit), made-up keys, no key, and
no key with a new ``X-Forwarded-For`` each time (figures for the closing note; issue 38,
part 3 asks that one key at its limit at most double another robot's p50).

Each flood is 4 processes sharing ``--connections`` threads (16), each sending as fast as
it is answered for the measuring window. Run:
``.venv/bin/python bench/floods.py [--quick] [--rate 20/second]``; ``--quick``: 2 s windows,
a check that the bench runs, not figures to quote.
"""

from __future__ import annotations

import argparse
import multiprocessing
import secrets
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

from tests.app.servers import admin_key, akg, servers  # noqa: E402

KINDS = ("valid key", "made-up keys", "no key", "spoofed X-Forwarded-For")


def _flooder(base: str, kind: str, secret: str, seconds: float, counts,
             threads_each: int) -> None:
    deadline = time.monotonic() + seconds
    codes: dict[int, int] = {}
    lock = threading.Lock()

    def one() -> None:
        with httpx.Client(base_url=base, timeout=30) as http:
            while time.monotonic() < deadline:
                headers = {}
                if kind == "valid key":
                    headers["Authorization"] = f"Bearer {secret}"
                elif kind == "made-up keys":
                    headers["Authorization"] = f"Bearer akg_{secrets.token_hex(16)}"
                elif kind == "spoofed X-Forwarded-For":
                    headers["X-Forwarded-For"] = ".".join(
                        str(b) for b in secrets.token_bytes(4))
                code = http.get("/experiments", params={"limit": 5}, headers=headers).status_code
                with lock:
                    codes[code] = codes.get(code, 0) + 1

    threads = [threading.Thread(target=one) for _ in range(threads_each)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for code, n in codes.items():
        counts[code] = counts.get(code, 0) + n


def _robot(base: str, secret: str, seconds: float) -> list[float]:
    out, deadline = [], time.monotonic() + seconds
    with httpx.Client(base_url=base, timeout=30,
                      headers={"Authorization": f"Bearer {secret}"}) as http:
        while time.monotonic() < deadline:
            started = time.perf_counter()
            assert http.get("/experiments", params={"limit": 5}).status_code == 200
            out.append((time.perf_counter() - started) * 1e3)
            time.sleep(0.05)
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="2 s windows")
    parser.add_argument("--connections", type=int, default=16,
                        help="the flood's connections (4 processes share them)")
    parser.add_argument("--rate", default=None,
                        help="AKG_RATE_LIMIT for the server (default: the setting's default)")
    args = parser.parse_args(argv)
    window = 2.0 if args.quick else 10.0
    with tempfile.TemporaryDirectory(prefix="akg-floods-") as folder:
        url = f"sqlite:///{Path(folder) / 'akg.db'}"
        assert akg("migrate", url=url).returncode == 0
        assert akg("load-data", url=url).returncode == 0
        robot, flooder = admin_key(url), admin_key(url)
        env = {} if args.rate is None else {"AKG_RATE_LIMIT": args.rate}
        if args.rate is None:
            from app.config import Settings
            env["AKG_RATE_LIMIT"] = Settings.model_fields["rate_limit"].default
        with servers(url, count=1, env=env) as [base]:
            _robot(base, robot, 1.0)  # warm up
            print(f"another robot's GET /experiments (20 a second, {window:.0f} s) during "
                  f"each flood of {args.connections} connections; "
                  f"AKG_RATE_LIMIT={env['AKG_RATE_LIMIT']}:", flush=True)
            print(f"{'flood':<26} {'p50 ms':>7} {'p99 ms':>7} {'p50 / quiet':>12}  "
                  "flood answers", flush=True)
            quiet = _robot(base, robot, window)
            base_p50 = statistics.median(quiet)
            print(f"{'none':<26} {base_p50:>7.1f} {np.percentile(quiet, 99):>7.1f} "
                  f"{1.0:>11.2f}x", flush=True)
            context = multiprocessing.get_context("spawn")
            for kind in KINDS:
                with context.Manager() as manager:
                    counts = manager.dict()
                    procs = [context.Process(target=_flooder,
                                             args=(base, kind, flooder, window + 2, counts,
                                                   args.connections // 4))
                             for _ in range(4)]
                    for p in procs:
                        p.start()
                    time.sleep(1.5)
                    loud = _robot(base, robot, window)
                    for p in procs:
                        p.join(60)
                    answers = ", ".join(f"{n} × {code}" for code, n in sorted(dict(counts).items()))
                p50 = statistics.median(loud)
                print(f"{kind:<26} {p50:>7.1f} {np.percentile(loud, 99):>7.1f} "
                      f"{p50 / base_p50:>11.2f}x  {answers}", flush=True)
                time.sleep(2.0)


if __name__ == "__main__":
    main()
