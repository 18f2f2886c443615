"""Benchmark of the learning core on the bundled property schema (9 categories, 54 values: the paper's 8 and 52 and akg's height).

Prints, for single-role pools of about 1e3..1e6 models and 10/100/1,000 candidate
objects: time to build the pool, select the best experiment, update after one outcome,
vote every candidate, answer the ideal-object request, and resident bytes per model;
and, in the same process, the naive reference (for each candidate, scan every model's
accept mask with numpy) and the ratio. Then two-role pools of 16,384 x 16,384 models,
before and after failed experiments couple them: best experiment over all ordered pairs
of 100 objects.

Pools of a given size are salient super-sets (every subset of chosen salient values per
category), since pools consistent with demonstrations over 9 categories hold at most
2^9 models. Run: ``.venv/bin/python bench/learning_core.py [--quick]``; ``--quick`` times
the two smaller pools, 10 and 100 candidates and smaller two-role pools with fewer repeats
(a check that the bench runs, in seconds; not figures to quote).
"""

from __future__ import annotations

import argparse
import gc
import json
import time
from dataclasses import dataclass
from pathlib import Path
from statistics import median

import numpy as np

from learning import contraction
from learning.belief import PairBelief, RoleBelief
from learning.generation import PoolCounts, generate_space, superset_space
from learning.pools import AffordanceBelief, Demonstration, generate_beliefs
from learning.selection import ideal_experiment, select_experiments
from learning.universe import Category, Universe
from learning.voting import certainty

DATA = Path(__file__).resolve().parent.parent / "data"
SCHEMA = json.loads((DATA / "property_schema.json").read_text())
U = Universe(tuple(Category(c["name"], tuple(c["values"]), c["ordinal"])
                   for c in SCHEMA["categories"]))
#: Salient values per category (size, weight, color, material, rigidity, concavity,
#: surface, shape) giving pools of 2^10, 2^13, 2^17 and 2^20 models.
SALIENT = {1_024: (2, 2, 1, 1, 1, 1, 1, 1), 8_192: (2, 2, 2, 2, 2, 1, 1, 1),
           131_072: (2, 2, 3, 3, 2, 2, 2, 1), 1_048_576: (2, 2, 3, 3, 2, 3, 2, 3)}




@dataclass(frozen=True)
class Sizes:
    """What one run of the bench measures."""

    pools: tuple[int, ...]  # keys of SALIENT
    candidates: tuple[int, ...]
    repeat: int  # runs per median
    tool: tuple[int, ...]  # salient values per category of the two-role pools
    affected: tuple[int, ...]
    failures: tuple[int, ...]
    vote_objects: int = 1_000  # objects of the two-role vote (the matrix holds models x objects)


FULL = Sizes(pools=tuple(SALIENT), candidates=(10, 100, 1000), repeat=5,
             tool=(2, 2, 2, 2, 2, 2, 1, 1), affected=(1, 1, 2, 2, 2, 2, 2, 2),
             failures=(0, 3, 6, 10))
QUICK = Sizes(pools=(1_024, 8_192), candidates=(10, 100), repeat=1,
              tool=(2, 2, 2, 1, 1, 1, 1, 1), affected=(1, 1, 2, 2, 1, 1, 1, 1),
              failures=(0, 3), vote_objects=100)


def space_of(counts) -> "OptionSpace":  # noqa: F821
    """Salient super-set with ``counts`` salient values of the paper's 8 categories (no
    category after them, such as akg's height, is salient)."""
    counts = tuple(counts) + (0,) * (len(U.categories) - len(counts))
    return superset_space(U, [(1 << k) - 1 for k in counts])


def timed(fn, repeat: int = 5) -> float:
    """Median wall time in seconds."""
    times = []
    for _ in range(repeat):
        gc.collect()
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return median(times)


def naive_votes(belief: RoleBelief, objects: np.ndarray) -> np.ndarray:
    """The reference: per candidate, one numpy scan of every model's 54-bit accept mask."""
    space = belief.space
    offsets = np.cumsum((0,) + U.sizes[:-1])
    index = np.unravel_index(np.arange(space.size), space.shape)
    masks = np.zeros(space.size, dtype=np.uint64)
    for c, options in enumerate(space.options):
        masks |= np.array(options, dtype=np.uint64)[index[c]] << np.uint64(offsets[c])
    weights = belief.weights.reshape(-1)
    out = np.empty(len(objects))
    for i, o in enumerate(objects):
        bits = np.uint64(sum(1 << int(offsets[c] + v) for c, v in enumerate(o)))
        accepted = np.bitwise_count(masks & bits) == len(o)
        out[i] = weights[accepted].sum()
    return out / weights.sum()


def random_objects(rng, n):
    return np.stack([rng.integers(0, k, n) for k in U.sizes], axis=1)


def single_role(sizes: Sizes) -> None:
    repeat = sizes.repeat
    toy = json.loads((DATA / "environments" / "toy.json").read_text())["objects"]
    demos = [Demonstration("carry", U.encode(o["properties"])) for o in toy[:6]]
    generate = timed(lambda: generate_beliefs(U, {"carry": ("tool",)}, demos), repeat)
    print(f"generate the toy carry pool from 6 demonstrations: {generate * 1e3:.2f} ms "
          f"({generate_space(U, np.stack([d.tool for d in demos]))[1]})")
    print(f"\nSingle-role pools: median of {repeat} run(s), milliseconds")
    print(f"{'models':>9} {'cands':>6} {'build':>7} {'select':>8} {'update':>8} {'vote':>8} "
          f"{'ideal':>7} {'B/model':>8} {'naive':>9} {'ratio':>6}")
    for size in sizes.pools:
        salient = SALIENT[size]
        build = timed(lambda: RoleBelief(space_of(salient), 0.05), min(3, repeat))
        space = space_of(salient)
        assert space.size == size
        single = RoleBelief(space, 0.05)
        belief = AffordanceBelief("carry", ("tool",), U, {"tool": PoolCounts(0, 0, size)},
                                  single=single)
        rng = np.random.default_rng(size)
        for obj in random_objects(rng, 4):
            belief.update(obj, None, bool(rng.integers(2)))  # some evidence first
        ideal = timed(lambda: ideal_experiment(belief), repeat)
        # The stored posterior (int32 mistake counts) and the float weights derived from it.
        bytes_per_model = (single.mistakes.nbytes + single.weights.nbytes) / size
        for n in sizes.candidates:
            objects = random_objects(rng, n)
            beliefs = {"carry": belief}
            select = timed(lambda: select_experiments(beliefs, objects, 1), repeat)
            vote = timed(lambda: certainty(belief, objects), repeat)
            copy = single.copy()
            update = timed(lambda: copy.update(objects[0], True), repeat)
            naive = timed(lambda: naive_votes(single, objects),
                          1 if size * n >= 1e8 else min(3, repeat))
            assert np.allclose(naive_votes(single, objects[:5]), certainty(belief, objects[:5]))
            print(f"{size:>9} {n:>6} {build * 1e3:>7.1f} {select * 1e3:>8.2f} "
                  f"{update * 1e3:>8.2f} {vote * 1e3:>8.2f} {ideal * 1e3:>7.1f} "
                  f"{bytes_per_model:>8.1f} {naive * 1e3:>9.1f} {naive / select:>6.0f}")


def two_role(sizes: Sizes) -> None:
    repeat = min(3, sizes.repeat)
    # FULL: 16,384 models per role.
    tool, affected = space_of(sizes.tool), space_of(sizes.affected)
    relation = superset_space(U.relational(), [0b111] * len(U.relational().categories))
    pair = PairBelief.of(tool, affected, relation, 0.05)
    belief = AffordanceBelief("stack", ("tool", "affected"), U,
                              {r: PoolCounts(0, 0, 0) for r in ("tool", "affected", "relation")},
                              pair=pair)
    beliefs = {"stack": belief}
    rng = np.random.default_rng(2)
    objects = random_objects(rng, 100)
    print(f"\nTwo-role pools: {tool.size:,} tool x {affected.size:,} affected x "
          f"{relation.size} relational models; 100 objects, 9,900 ordered pairs")
    print(f"{'failures':>8} {'groups t/a/r':>14} {'select ms':>10} {'update ms':>10} "
          f"{'B/model':>8}")
    for failures in sizes.failures:
        while len(belief.history) < failures:
            i, j = rng.choice(len(objects), 2, replace=False)
            belief.update(objects[i], objects[j], False)
        pair = belief.pair
        select = timed(lambda: select_experiments(beliefs, objects, 1), repeat)

        def one_update():
            copy = pair.copy()
            copy.update(objects[0], objects[1], U.relate(objects[0], objects[1]), False)

        update = timed(one_update, repeat)
        groups = f"{pair.tool.n_groups}/{pair.affected.n_groups}/{pair.relation.n_groups}"
        per_model = (pair.tool.labels.nbytes + pair.affected.labels.nbytes
                     + pair.relation.labels.nbytes + pair.mistakes.nbytes
                     + pair.joint.nbytes) / (
            tool.size + affected.size + relation.size)
        print(f"{failures:>8} {groups:>14} {select * 1e3:>10.1f} {update * 1e3:>10.2f} "
              f"{per_model:>8.1f}")
    # The tool role's vote (a certainty per object, as predictions and the Cypher
    # projection's certainty columns ask it) after the last failures: the models weighted
    # by their group's marginal and contracted category by category, beside the
    # (objects x models) acceptance matrix of the groups it replaced.
    pair = belief.pair
    groups = pair.tool
    n = sizes.vote_objects
    many = random_objects(rng, n)
    marginal = pair._marginal("tool")
    matrix = timed(lambda: groups.accepted_counts(many) @ marginal / pair.total, repeat)
    contracted, sorted_ = _counted_and_sorted(belief, many, repeat)
    assert np.allclose(groups.accepted_counts(many) @ marginal / pair.total,
                       belief.role_vote("tool", many), rtol=0, atol=1e-12)
    print(f"tool role vote of {n:,} objects ({groups.n_groups} groups): acceptance matrix "
          f"{matrix * 1e3:.1f} ms, contraction {contracted * 1e3:.1f} ms "
          f"({matrix / contracted:.0f}x); prefixes grouped by sorting {sorted_ * 1e3:.1f} ms "
          f"({sorted_ / contracted:.1f}x)")
    # As many objects as the Cypher projection votes after an outcome (bench/cypher.py).
    many = random_objects(rng, 100 * n)
    contracted, sorted_ = _counted_and_sorted(belief, many, repeat)
    print(f"tool role vote of {100 * n:,} objects: contraction {contracted * 1e3:.1f} ms, "
          f"prefixes grouped by sorting {sorted_ * 1e3:.1f} ms ({sorted_ / contracted:.1f}x)")


def _counted_and_sorted(belief, objects, repeat: int) -> tuple[float, float]:
    """Seconds of the tool role's vote as the contraction groups value prefixes (marked in
    a table), and as it did before (sorted by np.unique); the two answers are checked
    equal."""
    counted = timed(lambda: belief.role_vote("tool", objects), repeat)
    bound = contraction._COUNTING_BOUND
    contraction._COUNTING_BOUND = 0
    try:
        by_sort = timed(lambda: belief.role_vote("tool", objects), repeat)
        answer = belief.role_vote("tool", objects)
    finally:
        contraction._COUNTING_BOUND = bound
    assert np.array_equal(answer, belief.role_vote("tool", objects))
    return counted, by_sort


def toy_ideal_pair(sizes: Sizes) -> None:
    toy = json.loads((DATA / "environments" / "toy.json").read_text())["objects"]
    codes = {o["name"]: U.encode(o["properties"]) for o in toy}
    demos = json.loads((DATA / "demonstrations" / "toy.json").read_text())["demonstrations"]
    pairs = [Demonstration(d["affordance"], codes[d["tool"]], codes[d["affected"]])
             for d in demos if d["affordance"] == "stack"]
    belief = generate_beliefs(U, {"stack": ("tool", "affected")}, pairs)["stack"]
    t = timed(lambda: ideal_experiment(belief), min(3, sizes.repeat))
    sizes = {s.role: s.size for s in belief.summaries()}
    print(f"\nideal stack pair over all {int(np.prod(U.sizes)):,}^2 combinations, toy pools "
          f"{sizes}: {t * 1e3:.0f} ms")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="smaller pools, fewer candidates and repeats (seconds)")
    sizes = QUICK if parser.parse_args(argv).quick else FULL
    single_role(sizes)
    two_role(sizes)
    toy_ideal_pair(sizes)


if __name__ == "__main__":
    main()
