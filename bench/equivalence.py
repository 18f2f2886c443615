"""Paper 000's three equivalence experiments on the simulated PR2 (figures for the
closing note).

For each experiment (``sim/equivalence_trials.py``): the trials on fresh scenes, the
Bayesian network learned from their records (``learning/equivalence.py``: hill climbing
with the MDL score and random restarts), P(effect | actor, action, object) for each
configuration beside the paper's figure, the learned structure, and every equivalent pair
with its row of Table 1 and of Table 2.

Run: ``.venv/bin/python bench/equivalence.py [--quick] [--trials N] [--seed S]
[--experiment NAME ...]``. Without ``--trials`` the paper's counts (15 per actor–action,
25 per object, 30 per action). ``--quick`` runs 3 trials each: a check that the bench
runs, not figures to quote.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from learning.equivalence import equivalences, learn_network  # noqa: E402
from sim.equivalence_trials import EXPERIMENTS, PAPER, run  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 trials each (a smoke run)")
    parser.add_argument("--trials", type=int, default=None, help="trials per run")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--theta", type=float, default=0.85)
    parser.add_argument("--experiment", nargs="*", choices=sorted(EXPERIMENTS),
                        default=list(EXPERIMENTS))
    args = parser.parse_args()
    trials = 3 if args.quick else args.trials
    for name in args.experiment:
        experiment = EXPERIMENTS[name]
        started = time.perf_counter()
        records = run(name, trials=trials, seed=args.seed)
        simulated = time.perf_counter() - started
        started = time.perf_counter()
        network = learn_network(records, seed=args.seed)
        result = equivalences(network, experiment.effect, theta=args.theta)
        learned = time.perf_counter() - started
        e = experiment.effect
        what = (f"{e.variable} = {e.equals}" if e.equals is not None
                else f"{e.lower} < {e.variable} < {e.upper}")
        print(f"\n== {name}: P({what} | actor, action, object), {len(records)} trials "
              f"({simulated:.0f} s simulated, {simulated / len(records):.2f} s each; "
              f"network and queries {learned:.1f} s)")
        print(f"{'actor':<14}{'action':<12}{'object':<12}{'trials':>7}{'P':>8}{'paper':>8}")
        for rated in result.configurations:
            c = rated.configuration
            paper = PAPER[name].get((c.actor.name, c.action, c.object))
            value = rated.probability.value
            print(f"{c.actor.name:<14}{c.action:<12}{c.object:<12}"
                  f"{rated.probability.trials:>7}{'-' if value is None else f'{value:.2f}':>8}"
                  f"{'' if paper is None else f'{paper:.2f}':>8}")
        print("structure (MDL score {:.1f}): {}".format(
            network.score, ", ".join(f"{a} -> {b}" for a, b in network.edges) or "no edges"))
        dropped = sorted(network.constant)
        if dropped:
            print(f"one state in these trials (not in the network): {', '.join(dropped)}")
        for i, j, actor_view, object_view in result.pairs:
            a, b = result.above[i].configuration, result.above[j].configuration
            note = " (inconsistent)" if actor_view.inconsistent else ""
            print(f"  {a.actor.name} {a.action} {a.object}  ~  {b.actor.name} {b.action} "
                  f"{b.object}: Table 1 row {actor_view.row}, {actor_view.conclusion}{note};"
                  f" Table 2 row {object_view.row}, {object_view.conclusion}")
        if not result.pairs:
            print(f"  no two configurations above theta = {args.theta}")


if __name__ == "__main__":
    main()
