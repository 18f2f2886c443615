"""Demonstrations as axioms or as evidence, measured by the expressibility ceiling.

Hard (akg's choice): a model must accept every demonstration, so the pool is the
consistent product of :func:`learning.generation.generate_space`. Soft: a demonstration
carries the outcomes' noise model (a model that rejects one keeps weight ε), so no
salient model is excluded and the pool is the whole salient super-set
(:func:`learning.generation.superset_space`). For each environment and affordance this
prints the best accuracy any single model reaches on the environment's own labels: in
the whole language (the ceiling), in the soft pool and in the hard pool, all from the
bundled training demonstrations. Where soft and hard agree, excluding models that reject
a demonstration costs nothing.

Run: ``.venv/bin/python bench/demonstrations.py [--training toy] [--quick]`` (reads
``data/``; ``--quick``: carry and place only).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--training", default="toy", help="environment demonstrated in")
    parser.add_argument("--quick", action="store_true", help="carry and place only")
    args = parser.parse_args(argv)
    measured = ("carry", "place") if args.quick else ("carry", "place", "stack", "insert")

    import numpy as np

    from learning.ceiling import ceiling, pool_ceiling
    from learning.errors import PoolTooLarge
    from learning.generation import correlations, generate_space, salient_masks, superset_space
    from learning.universe import Universe

    data = ROOT / "data"
    schema = json.loads((data / "property_schema.json").read_text())["categories"]
    universe = Universe.of({c["name"]: c["values"] for c in schema},
                           ordinal=[c["name"] for c in schema if c["ordinal"]])
    relational = universe.relational()

    def objects(env: str) -> dict[str, np.ndarray]:
        doc = json.loads((data / "environments" / f"{env}.json").read_text())
        return {o["name"]: universe.encode(o["properties"]) for o in doc["objects"]}

    training = objects(args.training)
    demos = json.loads((data / "demonstrations" / f"{args.training}.json").read_text())
    pools: dict[str, dict[str, dict]] = {"hard": {}, "soft": {}}
    for affordance in ("carry", "place", "stack", "insert"):
        mine = [d for d in demos["demonstrations"] if d["affordance"] == affordance]
        tools = np.stack([training[d["tool"]] for d in mine])
        parts = {"tool": (universe, tools)}
        if affordance in ("stack", "insert"):
            affected = np.stack([training[d["affected"]] for d in mine])
            parts["affected"] = (universe, affected)
            parts["relation"] = (relational, universe.relate(tools, affected))
        for role, (u, examples) in parts.items():
            pools["hard"].setdefault(affordance, {})[role] = generate_space(u, examples)[0]
            salient = salient_masks(correlations(u, examples), 0.2)
            pools["soft"].setdefault(affordance, {})[role] = superset_space(u, salient)

    print(f"{'env':10s} {'affordance':8s} {'cases':>5s} {'majority':>8s} {'ceiling':>8s} "
          f"{'soft pool':>14s} {'hard pool':>14s}")
    for path in sorted((data / "ground_truth").glob("*.json")):
        truth = json.loads(path.read_text())
        codes = objects(truth["environment"])
        for affordance in measured:
            labels = [x for x in truth["labels"] if x["affordance"] == affordance]
            tools = np.stack([codes[x["tool"]] for x in labels])
            affected = (np.stack([codes[x["affected"]] for x in labels])
                        if labels[0]["affected"] else None)
            y = np.array([x["label"] for x in labels])
            majority = max(y.mean(), 1 - y.mean())
            best = ceiling(universe, tools, y, affected).accuracy
            row = []
            for kind in ("soft", "hard"):
                try:
                    found = pool_ceiling(pools[kind][affordance], tools, y, affected)
                    row.append(f"{100 * found.accuracy:6.1f} ({found.searched:>6d})")
                except PoolTooLarge as error:
                    row.append(f"{'—':>6s} ({error.size:>6d})")
            print(f"{truth['environment']:10s} {affordance:8s} {len(y):5d} {100 * majority:8.1f} "
                  f"{100 * best:8.1f} {row[0]:>14s} {row[1]:>14s}")


if __name__ == "__main__":
    main()
