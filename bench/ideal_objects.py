"""Ideal objects (issue 37, part 3): toy learning on the simulated PR2, alone and given
the ideal object wherever the stopping rule would stop, each scored on the bundled rooms
and on the committed generated rooms (``data/generated``), after interventions.

Both runs are the study's sim run (``app.study._sim_run``: information gain, ε = 0.05,
pose noise 5 mm, seed 0) with one budget of experiments; the second has
``ideal_objects`` on. Printed: experiments, ideal objects built (and their values), and
per group of rooms the mean accuracy / balanced accuracy and the balanced accuracy of
stack and insert.

With ``--transfer K``, each run's final state then learns K more information-gain
experiments in each generated room (the study's active transfer, table executor), and
the bench prints how many rooms reach 95 % of their balanced ceiling (issue 37's target).

Run: ``.venv/bin/python bench/ideal_objects.py [--quick] [--max N] [--transfer K]``. ``--quick``: a
budget of 6 experiments (a check that the bench runs, not figures to quote).
"""

from __future__ import annotations

import argparse
import logging
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def _means(scores: dict, envs: list[str]) -> tuple[float, float, float, float]:
    """Mean accuracy and balanced accuracy over ``envs``, and stack's and insert's
    balanced accuracy, as the report computes them."""
    from app.study_report import _affordance_mean, _phase_mean

    return (_phase_mean(scores, envs, "accuracy"), _phase_mean(scores, envs, "balanced_accuracy"),
            _affordance_mean(scores, envs, "stack", "balanced_accuracy"),
            _affordance_mean(scores, envs, "insert", "balanced_accuracy"))


def _transfers(config, folder: Path, rooms: list[str], k: int) -> None:
    """Active transfer from each sim run's final state: share of each room's balanced
    ceiling after ``k`` experiments in it."""
    from dataclasses import replace

    import numpy as np

    from app.study import _ceilings, _transfer

    ceilings = _ceilings(replace(config, targets=tuple(rooms)), folder)
    print(f"active transfer, {k} experiments in each of {len(rooms)} generated rooms:",
          flush=True)
    for label, db in (("sim", "sim.db"), ("sim + ideal objects", "sim-ideal.db")):
        out = _transfer(replace(config, targets=tuple(rooms), transfer_k=(k,)), folder,
                        folder / db)
        shares = []
        for room in rooms:
            scores = out[room]["scores"][str(k)]
            bal = np.mean([c["balanced_accuracy"] for c in scores.values()])
            ceiling = np.mean([c["balanced_accuracy"] for c in ceilings[room].values()])
            shares.append(bal / ceiling)
        reached = sum(s >= 0.95 - 1e-12 for s in shares)
        print(f"{label:<22} {reached} of {len(rooms)} rooms at 95 % of the balanced ceiling; "
              f"mean {100 * np.mean(shares):.1f} % (min {100 * min(shares):.1f} %)", flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a budget of 6 experiments")
    parser.add_argument("--max", type=int, default=150, help="experiments at most, per run")
    parser.add_argument("--transfer", type=int, default=0,
                        help="then K experiments in each generated room (0: none)")
    args = parser.parse_args(argv)
    budget = 6 if args.quick else args.max

    from app.cli_rooms import GENERATED, with_rooms
    from app.study import StudyConfig, _sim_run

    logging.getLogger("alembic.runtime.migration").setLevel(logging.WARNING)
    with tempfile.TemporaryDirectory(prefix="akg-ideal-") as scratch:
        data, generated = with_rooms(ROOT / "data", GENERATED, Path(scratch) / "data")
        targets = tuple(sorted(p.stem for p in (data / "ground_truth").glob("*.json")))
        config = StudyConfig(name="ideal", data_dir=data, targets=targets,
                             generated=generated, sim_max_experiments=budget)
        bundled = [t for t in targets if t not in generated and t != config.training]
        groups = [("bundled", bundled), ("generated", list(generated))]
        print(f"toy learning on the simulated PR2, at most {budget} experiments; scored on "
              f"{len(bundled)} bundled and {len(generated)} generated rooms", flush=True)
        print(f"{'run':<22} {'experiments':>11} {'built':>6} | "
              + " | ".join(f"{g} acc / bal   stack / insert bal" for g, _ in groups), flush=True)
        for ideal in (False, True):
            started = time.perf_counter()
            result = _sim_run(config, Path(scratch), ideal=ideal)
            cells = []
            for _, envs in groups:
                acc, bal, stack, insert = _means(result["scores"], envs)
                cells.append(f"{100 * acc:5.1f} / {100 * bal:5.1f}   {100 * stack:5.1f} / "
                             f"{100 * insert:5.1f}    ")
            label = "sim + ideal objects" if ideal else "sim"
            print(f"{label:<22} {result['experiments']:>11} {len(result['built']):>6} | "
                  + " | ".join(cells) + f"  ({time.perf_counter() - started:.0f} s; "
                  f"{result['reason']})", flush=True)
            for name in result["built"]:
                print(f"    built: {name}", flush=True)
        if args.transfer:
            _transfers(config, Path(scratch), list(generated), args.transfer)


if __name__ == "__main__":
    main()
