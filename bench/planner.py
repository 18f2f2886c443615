"""Planning time and plan length of tray tasks, Fast Downward and pyperplan side by side.

Each task is a seeded synthetic table of N objects (footprints 4-12 cm; 85 % carriable,
40 % placeable, a stack predicted for 30 % of the ordered pairs and an insert for 10 %,
at certainties above the default trust), a tray with N // 4 free slots so that stacking
and inserting are needed, solved end to end as ``POST /plans`` does: selection of what
fits (the integer programme), PDDL, search, validation. Figures are per seed, then the
median over seeds.

Execution (``--execute``): breakfast's tray task planned with the committed calibration as
the beliefs (certainty 1 where the ground truth says the robot can, 0 elsewhere: the plan
a perfect learner would make), once with equal cells and once with the towers' rectangles
packed (``room``), executed on the simulated PR2 in the persistent scene without
replanning; prints each step's outcome and the median wall time per step. With
``--layouts K`` it runs K layouts: the first as laid out, the others with every object
shifted by up to ``--jitter`` metres (seeded), and prints the steps and objects on the
tray per layout.

Run: ``.venv/bin/python bench/planner.py [--sizes 5 10 20 40] [--seeds 3] [--timeout 60]
[--execute [--layouts 1] [--jitter 0.01]] [--quick]`` (``--quick``: sizes 5 and 10, one
seed).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def world(n: int, seed: int):
    import numpy as np

    from planner.task import Item, Prediction, TrayTask

    rng = np.random.default_rng(seed)
    names = [f"object {i}" for i in range(n)]
    items = tuple(Item(name, tuple(rng.uniform(0.04, 0.12, 2))) for name in names)
    predictions = {}
    for name in names:
        for affordance, share in (("carry", 0.85), ("place", 0.4)):
            c = float(rng.uniform(0.5, 1.0) if rng.random() < share else rng.uniform(0, 0.2))
            predictions[(affordance, name, None)] = Prediction(affordance, name, None, c)
    for tool in names:
        for affected in names:
            if tool == affected:
                continue
            for affordance, share in (("stack", 0.3), ("insert", 0.1)):
                if rng.random() < share:
                    predictions[(affordance, tool, affected)] = Prediction(
                        affordance, tool, affected, float(rng.uniform(0.4, 1.0)))
    return TrayTask(items, predictions, slots=max(1, n // 4))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 10, 20, 40])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--quick", action="store_true", help="sizes 5 and 10, one seed")
    parser.add_argument("--layouts", type=int, default=1)
    parser.add_argument("--jitter", type=float, default=0.01)
    parser.add_argument("--execute", action="store_true",
                        help="also execute breakfast's plan on the simulated PR2")
    args = parser.parse_args(argv)
    sizes, seeds = ([5, 10], 1) if args.quick else (args.sizes, args.seeds)

    from planner.engines import ENGINES
    from planner.tray import plan_tray

    print(f"Tray tasks, {seeds} seed(s) each, timeout {args.timeout:g} s "
          "(time: selection + PDDL + search + validation)\n")
    print(f"{'objects':>7}  {'handled':>7}  " + "  ".join(
        f"{e + ' s':>16}  {'steps':>5}" for e in ENGINES) + "  pyperplan / FD")
    for n in sizes:
        times = {e: [] for e in ENGINES}
        lengths = {e: [] for e in ENGINES}
        handled = []
        for seed in range(seeds):
            task = world(n, seed)
            for engine in ENGINES:
                started = time.perf_counter()
                plan = plan_tray(task, engine=engine, timeout=args.timeout)
                wall = time.perf_counter() - started
                times[engine].append(wall if plan.status == "solved" else float("inf"))
                lengths[engine].append(len(plan.steps) if plan.status == "solved" else 0)
            handled.append(len(plan.handled))
        cells = []
        for engine in ENGINES:
            t = statistics.median(times[engine])
            cells.append(f"{t:>16.3f}  {int(statistics.median(lengths[engine])):>5}"
                         if t != float("inf") else f"{'timeout':>16}  {'-':>5}")
        fd, pp = (statistics.median(times[e]) for e in ENGINES)
        ratio = f"{pp / fd:.2f}×" if fd not in (0, float("inf")) and pp != float("inf") else "-"
        print(f"{n:>7}  {int(statistics.median(handled)):>7}  " + "  ".join(cells)
              + f"  {ratio:>14}")
    if args.execute:
        execute(args.layouts, args.jitter)


def execute(layouts: int = 1, jitter: float = 0.01) -> None:
    """Breakfast's tray task with the ground truth as beliefs, on the simulated PR2."""
    import json

    from app.services.plan_execution import SPARE_CAUSES
    from app.services.plans import item_of
    from planner.task import Prediction, TrayTask
    from planner.tray import plan_tray
    from sim.bodies import bodies_of
    from sim.tabletop import Tabletop

    env = json.loads((ROOT / "data" / "environments" / "breakfast.json").read_text())
    truth = json.loads((ROOT / "data" / "ground_truth" / "breakfast.json").read_text())
    specs = bodies_of(env["objects"])
    tray = specs.pop("Tray")
    predictions = {}
    for label in truth["labels"]:
        key = (label["affordance"], label["tool"], label.get("affected"))
        if "Tray" in key:
            continue
        predictions[key] = Prediction(*key, 1.0 if label["label"] else 0.0, "ground truth")
    items = tuple(item_of(s) for s in specs.values())
    for room in ("cells", "packed"):
        plan = plan_tray(TrayTask(items, predictions, tray=(0.45, 0.32), room=room))
        print(f"\nBreakfast with the ground truth as beliefs, room {room}: {plan.status}, "
              f"{len(plan.slots)} slots, {len(plan.handled)} handled, left out "
              f"{[o.name for o in plan.left_out]}")
        rests = [s for s in plan.steps if s.action in ("place", "stack", "insert")]
        spare = [o.name for o in plan.left_out if o.cause in SPARE_CAUSES]
        totals = []
        for k in range(layouts):
            times, ok = [], 0
            if layouts > 1:
                print(f"  layout {k}: " + ("as laid out" if k == 0 else
                                           f"seed {k}, shifted up to {jitter} m"))
            with Tabletop(list(specs.values()), tray, reachable=plan.handled, spare=spare,
                          snapshots=False, seed=k, noise=0.0 if k == 0 else jitter) as table:
                for step in rests:
                    outcome = table.perform(step.action, step.tool, step.affected,
                                            step.slot_xy)
                    times.append(outcome.wall_seconds)
                    ok += outcome.success
                    print(f"  {step.action:6} {step.tool:20} {step.affected or 'tray':20} "
                          f"{'ok' if outcome.success else outcome.failure:12} "
                          f"{outcome.wall_seconds:6.2f} s")
                seen = table.observe()
            resting = sorted(seen["on_tray"] + list(seen["stacked"]) + list(seen["inside"]))
            resting = [n for n in resting if n in plan.handled]
            totals.append((ok, len(resting)))
            print(f"{ok} of {len(rests)} steps succeeded; median wall time per executed step "
                  f"{statistics.median(times):.2f} s; on the tray at the end ({len(resting)} "
                  f"of {len(plan.handled)} planned): {resting}")
        if layouts > 1:
            print(f"room {room}, {layouts} layouts: steps ok {[t[0] for t in totals]} of "
                  f"{len(rests)}, planned objects on the tray {[t[1] for t in totals]} of "
                  f"{len(plan.handled)}")

if __name__ == "__main__":
    main()
