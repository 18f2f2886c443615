"""The evaluation study (``akg evaluate``) as a benchmark: its run time, and the headline
figures of the report it writes under ``reports/<name>/``.

Run: ``.venv/bin/python bench/evaluate.py [--quick] [--name NAME] [--out DIR]``.
``--quick`` runs every part of the study, small: the information-gain and linear
strategies only, at most 10 experiments per run (the sim executor's too), one noise level
and transfer after 5 experiments (a check that the study runs, not figures to quote); the
full study adds the learning-progress strategy and 5 seeds of the random one.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

#: What ``--quick`` changes in the study's configuration.
QUICK = {"strategies": ("info_gain", "linear"), "max_experiments": 10, "sim_max_experiments": 10,
         "checkpoints": (5, 10), "noise_levels": (0.1,), "transfer_k": (5,)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="two strategies, 10 experiments, one noise level, transfer k=5")
    parser.add_argument("--name", default=None, help="report name (default: bench or quick)")
    parser.add_argument("--out", type=Path, default=None,
                        help="report folder (default: reports/NAME)")
    args = parser.parse_args(argv)

    from app.study import StudyConfig, run_study
    from app.study_report import summary, write_report

    data = ROOT / "data"
    targets = tuple(sorted(p.stem for p in (data / "ground_truth").glob("*.json")
                           if p.stem != "toy"))
    config = StudyConfig(name=args.name or ("quick" if args.quick else "bench"), data_dir=data,
                         targets=targets + ("toy",),
                         **(QUICK if args.quick else {}))
    started = time.perf_counter()
    report = run_study(config, progress=print)
    path = write_report(report, args.out or ROOT / "reports" / config.name)
    heads = summary(report)
    print(f"\n{path}: study {report['seconds']:.0f} s, with the report "
          f"{time.perf_counter() - started:.0f} s")
    print(f"{'strategy':<10} {'experiments':>12} {'obs acc':>8} {'int acc':>8} "
          f"{'obs bal':>8} {'int bal':>8}   (mean over {', '.join(targets)}, %)")
    for strategy in config.strategies:
        row = heads[strategy]
        print(f"{strategy:<10} {sum(row['experiments']) / len(row['experiments']):>12.1f} "
              f"{100 * row['observational accuracy'][0]:>8.1f} "
              f"{100 * row['interventional accuracy'][0]:>8.1f} "
              f"{100 * row['observational balanced_accuracy'][0]:>8.1f} "
              f"{100 * row['interventional balanced_accuracy'][0]:>8.1f}")
    base = heads["baselines"]
    print(f"{'all no':<10} {'':>12} {100 * base['all_no accuracy']:>8.1f} {'':>8} "
          f"{100 * base['all_no balanced_accuracy']:>8.1f}")


if __name__ == "__main__":
    main()
