"""Simulator benchmark (figures for the closing note).

1. Wall time per experiment, median and p90, per affordance, on the toy environment's
   objects (every object for carry and place, a sample of ordered pairs for stack and
   insert), with the physics step time.
2. A full toy learning run with the ``sim`` executor in a worker process, to the stopping
   rule: wall time and experiments.
3. With ``--calibrate ENV ...``: the time to calibrate each environment (3 trials per case,
   2 simulator processes), as ``akg calibrate`` does it.
4. With ``--compare-models``: item 1 for the full PR2 model (every joint held by a motor)
   and for the model with the unused joints fixed, side by side, with their ratio.

Run: ``.venv/bin/python bench/sim.py [--quick] [--pairs N] [--compare-models]
[--calibrate ENV ...]``. ``--quick`` attempts three objects and two pairs and stops the run
after 5 experiments: a check that the bench runs, not figures to quote. The learning
run's requests carry the admin key the bench makes in its store.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path

import httpx2 as httpx
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sim.bodies import bodies_of  # noqa: E402
from sim.primitives import attempt  # noqa: E402
from tests.app.servers import child_url, headers_for, servers  # noqa: E402
from tests.backends import fresh_database  # noqa: E402


def bodies(environment: str):
    path = ROOT / "data" / "environments" / f"{environment}.json"
    return bodies_of(json.loads(path.read_text())["objects"])


def per_affordance(pairs: int, label: str = "", objects: int | None = None) -> dict[str, float]:
    """Median wall seconds per experiment, by affordance (and prints the figures); the
    first ``objects`` of toy's objects, or all."""
    specs = list(bodies("toy").values())[:objects]
    rng = np.random.default_rng(0)
    ordered = list(itertools.permutations(specs, 2))
    sample = [ordered[i] for i in rng.choice(len(ordered), size=min(pairs, len(ordered)),
                                             replace=False)]
    cases = {"carry": [(s, None) for s in specs], "place": [(s, None) for s in specs],
             "stack": sample, "insert": sample}
    medians = {}
    for affordance, items in cases.items():
        walls, sims, successes = [], [], 0
        for tool, affected in items:
            result = attempt(affordance, tool, affected)
            walls.append(result.wall_seconds)
            sims.append(result.sim_seconds)
            successes += result.success
        walls_a = np.array(walls)
        steps = np.sum(sims) * 240
        medians[affordance] = float(np.median(walls_a))
        print(f"{label}{affordance:>6}: {len(items):2d} experiments  wall median {np.median(walls_a):.2f} s"
              f"  p90 {np.percentile(walls_a, 90):.2f} s  (simulated {np.mean(sims):.1f} s each,"
              f" {np.sum(walls_a) / steps * 1e3:.2f} ms wall per 1/240 s step), "
              f"{successes} succeeded", flush=True)
    return medians


def compare_models(pairs: int, objects: int | None = None) -> None:
    """Before/after in one run: the full PR2 model (every joint held by a motor) against
    the model with the joints an experiment does not move fixed (``sim.robot.LOCKED``)."""
    import sim.robot

    results = {}
    for locked in (False, True):
        sim.robot.LOCKED = locked
        results[locked] = per_affordance(pairs, "locked " if locked else "full   ", objects)
    for affordance, full in results[False].items():
        print(f"{affordance:>6}: full model {full:.2f} s, locked {results[True][affordance]:.2f} s"
              f" per experiment ({full / results[True][affordance]:.1f}x)")


def learning_run(max_experiments: int = 200) -> None:
    from sqlalchemy.orm import sessionmaker

    from app.migrate import upgrade
    from app.services.bundled_data import load_bundled_data

    with tempfile.TemporaryDirectory() as folder, \
            fresh_database("sqlite", Path(folder)) as (engine, _):
        upgrade(engine)
        with sessionmaker(bind=engine)() as session:
            load_bundled_data(session=session, data_dir=ROOT / "data")
        with servers(child_url(engine), count=1) as [base], \
                httpx.Client(base_url=base, headers=headers_for(base), timeout=60) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
            start = time.perf_counter()
            run = http.post("/runs", json={"environment": "toy", "executor": "sim",
                                           "max_experiments": max_experiments}).json()
            while run["status"] in ("queued", "running"):
                time.sleep(0.5)
                run = http.get(f"/runs/{run['id']}").json()
            seconds = time.perf_counter() - start
            print(f"toy learning run, sim executor: {run['status']} ({run['result']['reason']}) "
                  f"after {run['experiments_done']} experiments in {seconds:.1f} s "
                  f"({seconds / max(run['experiments_done'], 1):.2f} s per experiment)")


def calibration(environments: list[str]) -> None:
    from sim.calibration import calibrate, cases_of

    for name in environments:
        specs = bodies(name)
        start = time.perf_counter()
        labels = calibrate(specs, trials=3, noise=0.01, workers=2)
        seconds = time.perf_counter() - start
        print(f"calibration of {name}: {len(cases_of(list(specs)))} cases x 3 trials in "
              f"{seconds:.0f} s with 2 processes ({sum(x['label'] for x in labels)} afford)")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="3 objects, 2 pairs, a run of 5 experiments")
    parser.add_argument("--pairs", type=int, default=None,
                        help="ordered pairs for stack/insert (default 12, quick 2)")
    parser.add_argument("--calibrate", nargs="*", default=[], metavar="ENV")
    parser.add_argument("--compare-models", action="store_true",
                        help="also time the full PR2 model against the locked one")
    args = parser.parse_args(argv)
    pairs = args.pairs if args.pairs is not None else (2 if args.quick else 12)
    objects = 3 if args.quick else None
    if args.compare_models:
        compare_models(pairs, objects)
    else:
        per_affordance(pairs, objects=objects)
    learning_run(5 if args.quick else 200)
    calibration(args.calibrate)


if __name__ == "__main__":
    main()
