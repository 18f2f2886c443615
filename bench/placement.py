"""Where to put things down on the tray (paper 004, ch. 4.3): the heuristic against the
learned place density, on the simulated PR2 (figures for the closing note).

1. **Past placements.** On ``--train`` seeded layouts of breakfast's table, the objects
   are put on the tray one after another, each at a point drawn uniformly from where it
   fits (``learning/placement.py``'s mask). A placement counts as successful when
   perception sees it resting on the tray and it came to rest within ``STAYED`` of the
   point (a ball that rolls to the wall did not stay) without moving what stood there.
   The successful ones are the past placements, per shape.
2. **Evaluation.** On ``--test`` other layouts, the same sequence is placed twice: by the
   heuristic (the fitting point nearest where the hand takes the object) and by the
   learned density (its most likely fitting point). Reported per policy: objects that
   found room, placements seen on the tray, those that stayed, and pairs of objects that
   ended up interpenetrating or on one another.
3. **Valid-placement rate** (Algorithm 1, on a 1 mm grid): of the points each policy
   chose, the share on the tray and outside every object, with the object's whole
   footprint (with the open hand) clear; and the same for the density's most likely point
   *without* the validity mask, which is what the mask prevents.

Run: ``.venv/bin/python bench/placement.py [--quick] [--train N] [--test N]``.
``--quick``: one layout each and three objects: a check that the bench runs, not figures
to quote.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import pybullet as pb  # noqa: E402

from learning.placement import PlaceDensity, fits, valid_rate  # noqa: E402
from sim.bodies import bodies_of  # noqa: E402
from sim.surfaces import footprints, frames, map_of, reach_of  # noqa: E402
from sim.tabletop import Tabletop  # noqa: E402

HANDLED = ("Cereal Box", "Apple", "Honey", "Orange Juice Bottle", "Coffee Cup", "Banana",
           "Butter", "Cereal Bowl")
SEQUENCE = ("Cereal Bowl", "Apple", "Honey", "Butter", "Coffee Cup", "Banana")
#: A placement stayed when it came to rest this close to its point (m).
STAYED = 0.02


def _specs():
    data = json.loads((ROOT / "data" / "environments" / "breakfast.json").read_text())
    specs = bodies_of(data["objects"])
    return specs, specs.pop("Tray")


def _interpenetrating(table, names) -> int:
    scene, count = table.scene, 0
    for a, b in itertools.combinations(names, 2):
        points = pb.getClosestPoints(scene.bodies[a], scene.bodies[b], 0.0,
                                     physicsClientId=scene.client)
        count += min((p[8] for p in points), default=0.0) < -0.003
    seen = table.observe()
    count += sum(1 for a, b in {**seen["stacked"], **seen["inside"]}.items()
                 if a in names and b in names)
    return count


def _episode(specs, tray, seed, sequence, policy, placements, rng):
    """Place ``sequence`` on the tray of a seeded layout; per placement: (name, shape,
    point chosen or None, success, stayed, unmasked argmax point, footprints, reach)."""
    out = []
    with Tabletop(list(specs.values()), tray, reachable=HANDLED, seed=seed, noise=0.01,
                  snapshots=False, placements=placements if policy == "learned" else None
                  ) as table:
        placed = []
        for name in sequence:
            table.settle()   # as the step does first: what rolled has come to rest
            surface, grid = map_of(table, "tray", exclude=(name,))
            spec = table.specs[name]
            reach = reach_of(spec, surface)
            standing = footprints(table, surface, (name,))
            raw = None
            if policy == "random":
                mask = fits(grid, reach)
                if not mask.any():
                    out.append((name, spec.shape, None, False, False, None, standing, reach))
                    continue
                cells = np.argwhere(mask)
                j, i = cells[rng.integers(len(cells))]
                point = grid.point((int(j), int(i)))
                outcome = table.perform("place", name, slot_xy=point)
            else:
                if policy == "learned":
                    model = PlaceDensity.fit(placements.get(("tray", spec.shape), []))
                    if model is not None:
                        x, y = grid.centres()
                        logs = model.log_density(x, y)
                        j, i = np.unravel_index(int(np.argmax(logs)), logs.shape)
                        raw = grid.point((int(j), int(i)))
                outcome = table.perform("place", name)
                chosen = outcome.effects["placement"]
                point = None if chosen["method"] == "no_room" else tuple(chosen["point"])
                if point is None:
                    out.append((name, spec.shape, None, False, False, raw, standing, reach))
                    continue
            final = table.scene.pose(name)[0][:2]
            miss = float(np.hypot(*(np.asarray(frames(table)["tray"].to_frame(final))
                                    - np.asarray(point))))
            before = _interpenetrating(table, placed)
            placed.append(name)
            clean = _interpenetrating(table, placed) == before
            out.append((name, spec.shape, point, outcome.success,
                        outcome.success and miss <= STAYED and clean, raw, standing, reach))
        collisions = _interpenetrating(table, placed)
    return out, collisions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run")
    parser.add_argument("--train", type=int, default=4, help="layouts for past placements")
    parser.add_argument("--test", type=int, default=3, help="layouts for the evaluation")
    args = parser.parse_args()
    specs, tray = _specs()
    sequence, train, test = SEQUENCE, range(args.train), range(100, 100 + args.test)
    if args.quick:
        sequence, train, test = SEQUENCE[:3], range(1), range(100, 101)
    started = time.perf_counter()
    rng = np.random.default_rng(0)
    placements: dict = defaultdict(list)
    explored = []
    for seed in train:
        rows, _ = _episode(specs, tray, seed, sequence, "random", {}, rng)
        explored += rows
        for name, shape, point, success, stayed, *_ in rows:
            if stayed:
                placements[("tray", shape)].append(point)
    print(f"Past placements: {len(explored)} random placements on {len(train)} layouts, "
          f"{sum(r[4] for r in explored)} successful "
          f"({time.perf_counter() - started:.0f} s)")
    for (surface, shape), points in sorted(placements.items()):
        model = PlaceDensity.fit(points)
        components = model.components if model else "-"
        print(f"  {shape:<11}{len(points):>3} placements, {components} components")
    size = frames_size = None
    results = {}
    for policy in ("heuristic", "learned"):
        rows, collisions = [], 0
        for seed in test:
            r, c = _episode(specs, tray, seed, sequence, policy, dict(placements), rng)
            rows += r
            collisions += c
        results[policy] = (rows, collisions)
    with Tabletop(list(specs.values()), tray, snapshots=False) as table:
        frames_size = frames(table)["tray"].size
    size = frames_size
    print(f"\nEvaluation on {len(test)} layouts × {len(sequence)} objects:")
    print(f"{'policy':<11}{'room':>6}{'on tray':>9}{'stayed':>8}{'collisions':>12}"
          f"{'valid (Alg. 1)':>16}{'unmasked':>10}")
    for policy, (rows, collisions) in results.items():
        chosen = [r for r in rows if r[2] is not None]
        valid = np.mean([valid_rate([r[2]], size, r[6], reach=r[7]) for r in chosen]) \
            if chosen else float("nan")
        raw = [r for r in rows if r[5] is not None]
        unmasked = np.mean([valid_rate([r[5]], size, r[6], reach=r[7]) for r in raw]) \
            if raw else float("nan")
        print(f"{policy:<11}{len(chosen):>3}/{len(rows):<2}{sum(r[3] for r in rows):>9}"
              f"{sum(r[4] for r in rows):>8}{collisions:>12}{valid:>16.2f}"
              f"{'' if np.isnan(unmasked) else f'{unmasked:.2f}':>10}")
    print(f"\nwall {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
