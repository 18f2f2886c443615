"""Grasp success with and without a learned approach density (paper 004, ch. 4.2), on
the simulated PR2, on the same objects and seeds (figures for the closing note).

For each bundled object of the chosen environments: ``--explore`` carries, each grasped
from one approach drawn uniformly from the cap within 60° of straight down
(``sim/grasp_trials.py``); the approaches of the successful ones are fitted per shape
with a von Mises–Fisher density (``learning/grasp_density.py``). Then ``--seeds`` carries
of every object under three policies, the same seeds for each: the geometric grasp alone
(``sim/grasps.py``), approaches drawn uniformly from the cap (no density), approaches
drawn from the learned density. A carry succeeds when perception sees it carried.

Run: ``.venv/bin/python bench/grasp_density.py [--quick] [--explore N] [--seeds N]
[--environment NAME ...]``. ``--quick``: 2 objects, 4 explorations, 2 seeds: a check that
the bench runs, not figures to quote.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sim.bodies import bodies_of  # noqa: E402
from sim.grasp_trials import densities, explore, success_rate  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run")
    parser.add_argument("--explore", type=int, default=16, help="exploration carries per object")
    parser.add_argument("--seeds", type=int, default=8, help="evaluation seeds per object")
    parser.add_argument("--environment", nargs="*", default=["breakfast"])
    args = parser.parse_args()
    specs = []
    for name in args.environment:
        data = json.loads((ROOT / "data" / "environments" / f"{name}.json").read_text())
        specs += [s for s in bodies_of(data["objects"]).values() if s.name != "Tray"]
    explore_n, seeds = args.explore, range(100, 100 + args.seeds)
    if args.quick:
        specs, explore_n, seeds = specs[:2], 4, range(100, 102)
    started = time.perf_counter()
    trials = explore(specs, explore_n, seed=0)
    learned = densities(trials)
    print(f"Exploration: {len(trials)} carries of {len(specs)} objects "
          f"({time.perf_counter() - started:.0f} s); the arm reached "
          f"{sum(t.steered for t in trials)} of the drawn approaches, "
          f"{sum(t.success for t in trials if t.steered)} of those carried")
    print(f"\n{'shape':<12}{'grasps':>7}{'mean direction':>28}{'kappa':>9}{'95 % within':>13}")
    for shape, d in sorted(learned.items()):
        mean = "(" + ", ".join(f"{v:+.2f}" for v in d.mean) + ")"
        print(f"{shape:<12}{d.count:>7}{mean:>28}{d.kappa:>9.1f}{d.spread_degrees():>12.0f}°")
    rows = {}
    for label, draw in (("geometric", None), ("uniform", "uniform"), ("learned", learned)):
        rate, out = success_rate(specs, seeds, draw)
        rows[label] = (rate, out)
    print(f"\nCarry success over {len(specs)} objects × {len(seeds)} seeds (same seeds):")
    by_shape: dict[str, dict[str, list[bool]]] = defaultdict(lambda: defaultdict(list))
    for label, (_, out) in rows.items():
        for t in out:
            by_shape[t.shape][label].append(t.success)
    print(f"{'shape':<12}" + "".join(f"{label:>12}" for label in rows))
    for shape, cells in sorted(by_shape.items()):
        print(f"{shape:<12}" + "".join(
            f"{sum(cells[label]) / len(cells[label]):>12.2f}" for label in rows))
    print(f"{'all':<12}" + "".join(f"{rate:>12.2f}" for rate, _ in rows.values()))
    print(f"\nwall {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
