"""Writing up an evaluation study: ``report.json`` (every figure), ``report.md`` (tables
and a plain reading against the paper) and the figures, PNG and SVG (matplotlib, Agg):

- ``fig7_pools``: effective candidate models per pool (2^entropy, log scale) across
  generation and every experiment of the information-gain run (the paper's Fig. 7);
- ``fig8_accuracy``: accuracy and balanced accuracy per environment, observational vs
  interventional, with the trivial baselines and the expressibility ceiling drawn in (the
  paper's Fig. 8).

Every accuracy stands beside the expressibility ceiling of its environment and affordance
(:mod:`learning.ceiling`: the best any single model of the hypothesis language reaches on
that environment's own labels) and, for the learner, its share of it ("of ceiling": the
mean over environments of the mean over affordances of accuracy / ceiling).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["write_report", "summary", "generalisation", "TARGETS"]

#: The paper's figures (001): mean transfer accuracy before and after interventions, and
#: the decrease in uncertainty.
PAPER = {"observational": 0.4706, "interventional": 0.6941, "uncertainty_decrease": 0.717}


def _mean(values) -> float:
    values = [v for v in values if v is not None and not math.isnan(v)]
    return float(np.mean(values)) if values else float("nan")


def _pct(value: float) -> str:
    return "—" if value is None or math.isnan(value) else f"{100 * value:.1f}"


def _generated(report: dict[str, Any]) -> list[str]:
    """The targets drawn from physical priors (``akg evaluate --rooms`` / ``--fresh``)."""
    return list(report["config"].get("generated") or [])


def _unseen(report: dict[str, Any]) -> list[str]:
    """The bundled targets other than the training environment (the headline's)."""
    generated = set(_generated(report))
    return [e for e in report["config"]["targets"]
            if e != report["config"]["training"] and e not in generated]


def _interval(values: list[float]) -> tuple[float, float]:
    """Mean and the half-width of its 95 % confidence interval (Student's t over rooms)."""
    from scipy import stats

    values = [v for v in values if v is not None and not math.isnan(v)]
    if not values:
        return float("nan"), float("nan")
    if len(values) == 1:
        return float(values[0]), float("nan")
    sem = float(np.std(values, ddof=1)) / math.sqrt(len(values))
    return float(np.mean(values)), float(stats.t.ppf(0.975, len(values) - 1) * sem)


def _phase_mean(scores: dict, environments: list[str], metric: str) -> float:
    """Mean over environments of the mean over affordances."""
    return _mean(_mean(c[metric] for c in scores[env].values())
                 for env in environments if env in scores)


def _ceiling(report: dict[str, Any], env: str, affordance: str, metric: str) -> float:
    """The expressibility ceiling of ``metric`` (NaN where the report has none)."""
    entry = (report.get("ceilings") or {}).get(env, {}).get(affordance)
    return entry[metric] if entry else float("nan")


def _ratio(value: float, ceiling: float) -> float:
    return value / ceiling if ceiling and not math.isnan(ceiling) else float("nan")


def _of_ceiling(report: dict[str, Any], scores: dict, environments: list[str],
                metric: str) -> float:
    """Mean over environments of the mean over affordances of score / ceiling."""
    return _mean(_mean(_ratio(c[metric], _ceiling(report, env, affordance, metric))
                       for affordance, c in scores[env].items())
                 for env in environments if env in scores)


def _ceiling_mean(report: dict[str, Any], environments: list[str], metric: str) -> float:
    """Mean over environments of the mean over affordances of the ceiling."""
    return _mean(_mean(c[metric] for c in (report.get("ceilings") or {}).get(env, {}).values())
                 for env in environments)


def _pair(report: dict[str, Any], env: str, affordance: str) -> str:
    """``acc / bal`` of the ceiling, in percent."""
    return (f"{_pct(_ceiling(report, env, affordance, 'accuracy'))} / "
            f"{_pct(_ceiling(report, env, affordance, 'balanced_accuracy'))}")


def _pair_of(report: dict[str, Any], scores: dict, environments: list[str]) -> str:
    """``acc / bal`` shares of the ceiling, in percent."""
    return (f"{_pct(_of_ceiling(report, scores, environments, 'accuracy'))} / "
            f"{_pct(_of_ceiling(report, scores, environments, 'balanced_accuracy'))}")


def summary(report: dict[str, Any]) -> dict[str, Any]:
    """The headline numbers: per strategy and phase, mean accuracy and balanced accuracy
    over the unseen environments (random: mean and spread over its seeds)."""
    unseen = _unseen(report)
    phases = ["observational"] + [f"after {k}" for k in report["config"]["checkpoints"]] + [
        "interventional"]
    out: dict[str, Any] = {}
    for strategy in report["config"]["strategies"]:
        arms = [a for a in report["arms"] if a["strategy"] == strategy]
        row: dict[str, Any] = {"experiments": [a["experiments"] for a in arms]}
        for phase in phases:
            for metric in ("accuracy", "balanced_accuracy"):
                values = [_phase_mean(a["scores"][phase], unseen, metric)
                          for a in arms if phase in a["scores"]]
                row[f"{phase} {metric}"] = (_mean(values), float(np.std(values))
                                            if len(values) > 1 else 0.0)
                shares = [_of_ceiling(report, a["scores"][phase], unseen, metric)
                          for a in arms if phase in a["scores"]]
                row[f"{phase} {metric} of ceiling"] = (
                    _mean(shares), float(np.std(shares)) if len(shares) > 1 else 0.0)
        out[strategy] = row
    base = {}
    for name in ("all_no", "all_yes", "majority"):
        for metric in ("accuracy", "balanced_accuracy"):
            base[f"{name} {metric}"] = _mean(
                _mean(b[name][metric] for b in report["baselines"][env].values())
                for env in unseen)
    for metric in ("accuracy", "balanced_accuracy"):
        base[f"ceiling {metric}"] = _ceiling_mean(report, unseen, metric)
    out["baselines"] = base
    return out


def _figures(report: dict[str, Any], folder: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    arm = next((a for a in report["arms"] if a["strategy"] == "info_gain"), report["arms"][0])
    fig, ax = plt.subplots(figsize=(9, 5))
    generated = report["pools"]["generated"]
    for pool, points in sorted(arm["curves"].items()):
        # The paper's phases first (power set, salient super-set), then the consistent
        # pool at generation (0) and the effective models after each experiment.
        phases = [generated[pool]["power_set"], generated[pool]["salient_super_set"]]
        line, = ax.plot([-8, -4] + [p["step"] for p in points],
                        phases + [p["effective"] for p in points], marker=".", label=pool)
        ax.plot([p["step"] for p in points], [p["size"] for p in points], linestyle=":",
                color=line.get_color(), linewidth=1)
    ax.set_yscale("log")
    steps = max((p["step"] for points in arm["curves"].values() for p in points), default=0)
    ticks = [t for t in range(5, steps + 1, 5)]
    ax.set_xticks([-8, -4, 0, *ticks], ["power\nset", "salient\nsuper-set", "consistent",
                                         *map(str, ticks)])
    ax.set_xlabel("phases, then the experiments on the pool's affordance "
                  "(dotted: models above the listing floor)")
    ax.set_ylabel("candidate models (solid: effective, 2^entropy)")
    ax.set_title(f"Pools during the {arm['strategy']} run in {report['config']['training']}")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(folder / f"fig7_pools.{ext}")
    plt.close(fig)
    names.append("fig7_pools")

    envs = report["config"]["targets"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    width = 0.35
    x = np.arange(len(envs))
    for ax, metric in zip(axes, ("accuracy", "balanced_accuracy")):
        obs = [_mean(c[metric] for c in arm["scores"]["observational"][e].values()) for e in envs]
        itv = [_mean(c[metric] for c in arm["scores"]["interventional"][e].values()) for e in envs]
        ax.bar(x - width / 2, obs, width, label="observation")
        ax.bar(x + width / 2, itv, width, label="intervention")
        for name, style in (("all_no", "--"), ("majority", ":")):
            values = [_mean(b[name][metric] for b in report["baselines"][e].values())
                      for e in envs]
            ax.scatter(x, values, marker="_", s=900, color="black" if name == "all_no"
                       else "grey", label=f"baseline: {name.replace('_', ' ')}")
        ceiling = [_mean(c[metric] for c in (report.get("ceilings") or {}).get(e, {}).values())
                   for e in envs]
        ax.scatter(x, ceiling, marker="v", s=60, color="tab:red",
                   label="expressibility ceiling")
        ax.set_xticks(x, envs)
        ax.set_ylim(0, 1.05)
        ax.set_title(metric.replace("_", " "))
    axes[0].set_ylabel("mean over affordances")
    # Below the axes: inside, five entries would cover the bars.
    fig.legend(*axes[0].get_legend_handles_labels(), fontsize=7, loc="lower center", ncol=5)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    for ext in ("png", "svg"):
        fig.savefig(folder / f"fig8_accuracy.{ext}")
    plt.close(fig)
    names.append("fig8_accuracy")
    figures = generalisation(report)
    if figures:
        fig, ax = plt.subplots(figsize=(5, 5))
        ax.plot([0, 1], [0, 1], linestyle=":", color="grey", label="calibrated")
        points = [(m, r, n) for n, m, r in figures["reliability"] if n]
        ax.plot([p[0] for p in points], [p[1] for p in points], marker="o",
                label=f"generated rooms ({len(figures['rooms'])})")
        for (m, r, n) in points:
            ax.annotate(str(n), (m, r), fontsize=7, xytext=(3, -9), textcoords="offset points")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xlabel("certainty (mean in each of 10 bins; cases annotated)")
        ax.set_ylabel("share that afford")
        ax.set_title("Reliability after interventions (info_gain)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        for ext in ("png", "svg"):
            fig.savefig(folder / f"fig9_reliability.{ext}")
        plt.close(fig)
        names.append("fig9_reliability")
    return names


def _markdown(report: dict[str, Any], heads: dict[str, Any], figures: list[str]) -> str:
    config = report["config"]
    unseen = _unseen(report)
    lines = [f"# akg evaluation: {config['name']}", "",
             f"Training environment `{config['training']}`; targets "
             f"{', '.join(f'`{e}`' for e in config['targets'])}; ε = {config['epsilon']}, "
             f"outcome flips {config['noise']:.0%}, stopping rule min gain "
             f"{config['min_gain']} bits, decision threshold {config['threshold']}. "
             f"Run time {report['seconds']:.0f} s.", "",
             "## Pools", "",
             "| pool | power set | salient super-set | consistent (observation) | "
             "effective after observation | models after interventions (listed / "
             "effective) | classes on training objects | lower bound (experiments) | "
             "decrease in uncertainty |",
             "|---|---|---|---|---|---|---|---|---|"]
    final = next(iter(report["pools"]["final"].values()), {})
    for pool, p in report["pools"]["generated"].items():
        bound = report["pools"]["lower_bounds"].get(pool, {})
        lines.append(
            f"| {pool} | {p['power_set']:.3g} | {p['salient_super_set']:,} | "
            f"{p['consistent']:,} | {p['effective']:.1f} | "
            f"{final.get(pool, p)['size']:,} / {final.get(pool, p)['effective']:.2f} | "
            f"{bound.get('classes', '—')} | "
            f"{bound.get('lower_bound', '—')} | "
            f"{_pct(report['uncertainty_decrease'].get(pool, float('nan')))}% |")
    lines += ["", "## Strategies (mean over " + ", ".join(unseen) + ")", "",
              "\"Of ceiling\": the share of the expressibility ceiling reached (mean over "
              "environments and affordances of accuracy / ceiling; see *Expressibility "
              "ceiling*).", "",
              "| strategy | experiments | phase | accuracy % | of ceiling % | "
              "balanced accuracy % | of ceiling % |",
              "|---|---|---|---|---|---|---|"]
    for strategy in config["strategies"]:
        row = heads[strategy]
        experiments = row["experiments"]
        shown = (f"{np.mean(experiments):.1f} ± {np.std(experiments):.1f}"
                 if len(experiments) > 1 else str(experiments[0]))
        for phase in ["observational"] + [f"after {k}" for k in config["checkpoints"]] + [
                "interventional"]:
            spread = (lambda sd: f" ± {100 * sd:.1f}" if sd else "")
            cells = []
            for metric in ("accuracy", "balanced_accuracy"):
                (value, sd), (share, share_sd) = (row[f"{phase} {metric}"],
                                                  row.get(f"{phase} {metric} of ceiling",
                                                          (float("nan"), 0.0)))
                cells += [f"{_pct(value)}{spread(sd)}", f"{_pct(share)}{spread(share_sd)}"]
            lines.append(f"| {strategy} | {shown} | {phase} | " + " | ".join(cells) + " |")
    base = heads["baselines"]
    lines += ["", "| baseline | accuracy % | balanced accuracy % |", "|---|---|---|"]
    for name in ("all_no", "all_yes", "majority"):
        lines.append(f"| {name.replace('_', ' ')} | {_pct(base[f'{name} accuracy'])} | "
                     f"{_pct(base[f'{name} balanced_accuracy'])} |")
    lines.append(f"| expressibility ceiling (best single model on each environment's own "
                 f"labels) | {_pct(base.get('ceiling accuracy', float('nan')))} | "
                 f"{_pct(base.get('ceiling balanced_accuracy', float('nan')))} |")
    arm = next((a for a in report["arms"] if a["strategy"] == "info_gain"), report["arms"][0])
    lines += ["", f"## Per environment and affordance ({arm['strategy']} run)", "",
              "| environment | affordance | cases | observational acc / bal % | "
              "interventional acc / bal % | ceiling acc / bal % | interventional of "
              "ceiling acc / bal % | precision / recall % | tp fp tn fn | "
              "all no acc / bal % | majority acc % |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for env in config["targets"]:
        for affordance, after in sorted(arm["scores"]["interventional"][env].items()):
            before = arm["scores"]["observational"][env][affordance]
            base = report["baselines"][env].get(affordance, {})
            no = base.get("all_no", {})
            lines.append(
                f"| {env} | {affordance} | {after['cases']} | {_pct(before['accuracy'])} / "
                f"{_pct(before['balanced_accuracy'])} | {_pct(after['accuracy'])} / "
                f"{_pct(after['balanced_accuracy'])} | {_pair(report, env, affordance)} | "
                f"{_pair_of(report, {env: {affordance: after}}, [env])} | "
                f"{_pct(after['precision'])} / "
                f"{_pct(after['recall'])} | {after['tp']} {after['fp']} {after['tn']} "
                f"{after['fn']} | {_pct(no.get('accuracy'))} / "
                f"{_pct(no.get('balanced_accuracy'))} | "
                f"{_pct(base.get('majority', {}).get('accuracy'))} |")
    lines += (_generated_lines(report) + _ceiling_lines(report) + _sim_lines(report)
              + _svm_lines(report) + _noise_lines(report) + _transfer_lines(report))
    lines += ["", "## Figures", ""]
    lines += [f"![{name}]({name}.png)" for name in figures]
    lines += ["", "## Reading", "", *_reading(report, heads)]
    return "\n".join(lines) + "\n"


def _ceiling_lines(report: dict[str, Any]) -> list[str]:
    ceilings = report.get("ceilings") or {}
    if not ceilings:
        return []
    training = report["config"]["training"]
    lines = ["", "## Expressibility ceiling", "",
             "The best accuracy (and, separately, balanced accuracy) that any single model "
             "of the hypothesis language reaches on each environment's own labels: per "
             "category a set of allowed values, categories AND-ed; for stack and insert "
             "the tool's, the affected object's and the relations of their ordinal values "
             "(`learning/ceiling.py`, exact by a mixed-integer programme). Below it, no "
             "property can say what the labels say; between the learner and it, the "
             "learner did not find the model. The learner votes over many models, so it "
             "can in principle exceed it. Colour, material and shape have a dozen values "
             "each and nearly name single objects, so the ceiling says what can be "
             "expressed on these objects, not what would generalise. The pool ceiling is the "
             f"best model among the pools the `{training}` demonstrations generate (every "
             "model enumerated; for an affordance that presupposes carry, every whole-action "
             "model, a carry model AND one of its own, as its certainty is scored): below "
             "the ceiling, the demonstrations' hard constraints left the best model out.", "",
             "| environment | affordance | cases | affording % | majority share % | "
             "ceiling acc % | ceiling bal % | best model's tp fp tn fn | "
             f"pool ceiling ({training}'s pools) acc / bal % | models in the pool |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    logic = []
    for env in report["config"]["targets"]:
        for affordance, c in sorted(ceilings.get(env, {}).items()):
            best = c["best"]["accuracy"]
            pool = c.get("pool") or {}
            shown = ("too many to enumerate" if pool.get("too_large") else
                     f"{_pct(pool['accuracy'])} / {_pct(pool['balanced_accuracy'])}"
                     if pool else "—")
            lines.append(
                f"| {env} | {affordance} | {c['cases']} | "
                f"{_pct(c['positives'] / c['cases'])} | {_pct(c['majority_share'])} | "
                f"{_pct(c['accuracy'])} | {_pct(c['balanced_accuracy'])} | "
                f"{best['tp']} {best['fp']} {best['tn']} {best['fn']} | {shown} | "
                f"{pool['models']:,} |" if pool else "— |")
            logic.append(f"- {env} / {affordance}: `{best['logic']}`")
            balanced = c["best"]["balanced_accuracy"]
            if balanced["logic"] != best["logic"]:
                logic.append(f"  - best balanced ({_pct(balanced['balanced_accuracy'])}%): "
                             f"`{balanced['logic']}`")
    return lines + ["", "A best model per environment and affordance (accuracy, and balanced "
                    "accuracy where another model is best for it): one of the optimal "
                    "models, without colour, material and shape where an equally good one "
                    "does without them:", "", *logic]


def _sim_lines(report: dict[str, Any]) -> list[str]:
    sim = report.get("sim")
    if not sim:
        return []
    unseen = _unseen(report)
    arm = next((a for a in report["arms"] if a["strategy"] == "info_gain"), report["arms"][0])
    return ["", "## The headline run on the simulated PR2 (`sim` executor)", "",
            "| executor | experiments | ended | median wall time per experiment | outcomes "
            "agreeing with the table | accuracy % (unseen) | balanced accuracy % | "
            "of ceiling acc / bal % |",
            "|---|---|---|---|---|---|---|---|",
            f"| table | {arm['experiments']} | {arm['stop_reason']} | — | — | "
            f"{_pct(_phase_mean(arm['scores']['interventional'], unseen, 'accuracy'))} | "
            f"{_pct(_phase_mean(arm['scores']['interventional'], unseen, 'balanced_accuracy'))} | "
            f"{_pair_of(report, arm['scores']['interventional'], unseen)} |",
            f"| sim | {sim['experiments']} | {sim['reason']} | "
            f"{sim['wall_per_experiment']:.2f} s | {_pct(sim['agreement'])}% of "
            f"{sim['compared']} | {_pct(_phase_mean(sim['scores'], unseen, 'accuracy'))} | "
            f"{_pct(_phase_mean(sim['scores'], unseen, 'balanced_accuracy'))} | "
            f"{_pair_of(report, sim['scores'], unseen)} |"] + _ideal_lines(report)


def _affordance_mean(scores: dict, environments: list[str], affordance: str,
                     metric: str) -> float:
    return _mean(scores[env][affordance][metric] for env in environments
                 if affordance in scores.get(env, {}))


def _ideal_lines(report: dict[str, Any]) -> list[str]:
    """The sim run against the same run given ideal objects where it would stop."""
    sim, ideal = report.get("sim"), report.get("sim_ideal")
    if not sim or not ideal:
        return []
    groups = [("bundled", _unseen(report))] + (
        [("generated", _generated(report))] if _generated(report) else [])
    header = " | ".join(f"{name} acc / bal % | {name} stack / insert bal %" for name, _ in groups)
    lines = ["", "### Ideal objects (the sim run again, given the ideal object where it would "
             "stop)", "",
             "Where the stopping rule would stop, the run with `ideal_objects` builds the "
             "object whose experiment would teach most (`app/services/ideal_objects.py`) and "
             "tries it, until no buildable object would teach the minimum gain. Means over "
             "the environments of each group, after interventions.", "",
             f"| run | experiments | ideal objects built | {header} |",
             "|---|---|---|" + "---|---|" * len(groups)]
    for label, arm in (("sim", sim), ("sim + ideal objects", ideal)):
        cells = []
        for _, envs in groups:
            cells.append(f"{_pct(_phase_mean(arm['scores'], envs, 'accuracy'))} / "
                         f"{_pct(_phase_mean(arm['scores'], envs, 'balanced_accuracy'))}")
            cells.append(" / ".join(_pct(_affordance_mean(arm['scores'], envs, a,
                                                          'balanced_accuracy'))
                                    for a in ("stack", "insert")))
        lines.append(f"| {label} | {arm['experiments']} | {len(arm.get('built') or [])} | "
                     + " | ".join(cells) + " |")
    return lines


def _svm_lines(report: dict[str, Any]) -> list[str]:
    svm = report.get("svm")
    if not svm:
        return []
    arm = next((a for a in report["arms"] if a["strategy"] == "info_gain"), report["arms"][0])
    lines = ["", "## The SVM baseline (paper 002) on the same evidence", "",
             "| environment | affordance | SVM acc / bal % | causal models acc / bal % | "
             "ceiling acc / bal % |",
             "|---|---|---|---|---|"]
    for env in report["config"]["targets"]:
        for affordance, c in sorted(svm["scores"].get(env, {}).items()):
            ours = arm["scores"]["interventional"][env].get(affordance)
            lines.append(f"| {env} | {affordance} | {_pct(c['accuracy'])} / "
                         f"{_pct(c['balanced_accuracy'])} | "
                         + (f"{_pct(ours['accuracy'])} / {_pct(ours['balanced_accuracy'])}"
                            if ours else "—") + f" | {_pair(report, env, affordance)} |")
    lines += ["", "Distinctive features the SVM selected (forward selection, at most 10), "
              "beside the heaviest causal model of each pool:", ""]
    causal = svm.get("causal_models", {})
    for affordance, names in sorted(svm["features"].items()):
        lines.append(f"- {affordance}: SVM {', '.join(names) or 'none (too few examples of a label)'}")
        for pool, logic in sorted(causal.items()):
            if pool.startswith(f"{affordance}/"):
                lines.append(f"  - causal {pool.split('/')[1]}: `{logic}`")
    return lines


def _noise_lines(report: dict[str, Any]) -> list[str]:
    rows = report.get("noise_study") or []
    if not rows:
        return []
    unseen = _unseen(report)
    lines = ["", "## Noise study (information gain, outcomes flipped in training)", "",
             "| flipped | ε | experiments | ended | accuracy % | balanced accuracy % | "
             "of ceiling acc / bal % | "
             "the noise-free run's top model (kept / lost / pruned pools) |",
             "|---|---|---|---|---|---|---|---|"]
    for row in rows:
        states = list(row["survival"].values())
        lines.append(
            f"| {row['flip']:.0%} | {row['epsilon']} | {row['experiments']} | "
            f"{row['reason']} | {_pct(_phase_mean(row['scores'], unseen, 'accuracy'))} | "
            f"{_pct(_phase_mean(row['scores'], unseen, 'balanced_accuracy'))} | "
            f"{_pair_of(report, row['scores'], unseen)} | "
            f"{states.count('kept')} / {states.count('lost')} / {states.count('pruned')} |")
    return lines


def _transfer_lines(report: dict[str, Any]) -> list[str]:
    transfer = report.get("transfer") or {}
    if not transfer:
        return []
    ks = sorted({int(k) for t in transfer.values() for k in t["scores"]})
    lines = ["", "## Active transfer (information-gain experiments in the target itself, "
             "after toy learning; a run that reached the stopping rule earlier stays as it "
             "ended)", "",
             "Each cell: accuracy / balanced accuracy %, then (of ceiling acc / bal %): the "
             "share of the environment's expressibility ceiling reached.", "",
             "| environment | experiments, how the run ended | ceiling acc / bal % | "
             + " | ".join(f"k = {k} acc / bal % (of ceiling)" for k in ks) + " |",
             "|---|---|---|" + "---|" * len(ks)]
    for env, t in transfer.items():
        ceiling = (f"{_pct(_ceiling_mean(report, [env], 'accuracy'))} / "
                   f"{_pct(_ceiling_mean(report, [env], 'balanced_accuracy'))}")
        cells = []
        for k in ks:
            scores = t["scores"].get(str(k))
            cells.append("—" if scores is None else
                         f"{_pct(_mean(c['accuracy'] for c in scores.values()))} / "
                         f"{_pct(_mean(c['balanced_accuracy'] for c in scores.values()))} "
                         f"({_pair_of(report, {env: scores}, [env])})")
        ended = t.get("reason", "").removeprefix("stopping rule: ")
        lines.append(f"| {env} | {t['experiments']}, {ended} | {ceiling} | "
                     + " | ".join(cells) + " |")
    return lines + _growth_lines(report)


def _models_in(pool: dict[str, Any]) -> int | None:
    """The models of a pool entry: the product of its roles' pool sizes."""
    return int(np.prod(list(pool["sizes"].values()))) if pool.get("sizes") else None


def _growth_lines(report: dict[str, Any]) -> list[str]:
    """Per target and affordance, the best model the pools hold on its own labels before
    active transfer (the training demonstrations' pools) and after it (grown where the
    room's outcomes left them poorly explained, learning.growth), beside the ceiling."""
    transfer = {env: t for env, t in (report.get("transfer") or {}).items() if t.get("pools")}
    if not transfer:
        return []
    lines = ["", "### Pools before and after active transfer", "",
             "The best single model each pool holds, on the environment's own labels (balanced "
             "accuracy %), before the experiments in the room and after them; a pool grows "
             "when its best model's mistakes exceed what ε allows (`docs/model-semantics.md`, "
             "*Pools that grow*). Models: the product of the pools' sizes.", "",
             "| environment | affordance | ceiling bal % | pool before bal % (models) | "
             "pool after bal % (models) | grew |", "|---|---|---|---|---|---|"]
    grew = 0
    for env, t in transfer.items():
        for affordance, after in sorted(t["pools"].items()):
            ceiling = report["ceilings"].get(env, {}).get(affordance, {})
            before = ceiling.get("pool") or {}

            def shown(pool: dict[str, Any], models: int | None) -> str:
                if not pool or pool.get("too_large"):
                    return "—"
                return f"{_pct(pool['balanced_accuracy'])}" + (
                    f" ({models:,})" if models is not None else "")

            after_models, before_models = _models_in(after), _models_in(before)
            changed = before_models is not None and after_models != before_models
            grew += changed
            lines.append(f"| {env} | {affordance} | "
                         f"{_pct(ceiling.get('balanced_accuracy', float('nan')))} | "
                         f"{shown(before, before_models)} | "
                         f"{shown(after, after_models)} | {'yes' if changed else ''} |")
    lines += ["", f"Pools grew in {grew} of {sum(map(len, (t['pools'] for t in transfer.values())))} "
                  "(environment, affordance) cells."]
    return lines


#: The targets issue 37 set on generated rooms, learned in toy.
TARGETS = {"accuracy": 0.90, "balanced_accuracy": 0.85, "stack_balanced": 0.80,
           "insert_balanced": 0.80, "gap": 0.03, "transfer_of_ceiling": 0.95, "ece": 0.10}


def generalisation(report: dict[str, Any]) -> dict[str, Any]:
    """The figures on the generated rooms (information-gain run, after interventions):
    per affordance the mean over rooms and its 95 % interval, beside the bundled mean, the
    generalisation gap (bundled − generated), calibration, and active transfer."""
    rooms = _generated(report)
    if not rooms:
        return {}
    arm = next((a for a in report["arms"] if a["strategy"] == "info_gain"), report["arms"][0])
    after = arm["scores"]["interventional"]
    before = arm["scores"]["observational"]
    bundled = _unseen(report)
    affordances = sorted({a for env in rooms for a in after.get(env, {})})
    rows: dict[str, Any] = {}
    for affordance in affordances + ["mean"]:
        def per_room(scores, metric, envs, affordance=affordance):
            if affordance == "mean":
                return [_mean(c[metric] for c in scores[e].values()) for e in envs if e in scores]
            return [scores[e][affordance][metric] for e in envs
                    if affordance in scores.get(e, {})]
        row = {}
        for metric in ("accuracy", "balanced_accuracy", "brier", "ece"):
            row[f"generated {metric}"] = _interval(per_room(after, metric, rooms))
            row[f"bundled {metric}"] = _mean(per_room(after, metric, bundled))
        row["generated observational accuracy"] = _interval(per_room(before, "accuracy", rooms))
        for metric in ("accuracy", "balanced_accuracy"):
            row[f"gap {metric}"] = row[f"bundled {metric}"] - row[f"generated {metric}"][0]
            row[f"ceiling {metric}"] = _mean(
                (_ceiling_mean(report, [e], metric) if affordance == "mean"
                 else _ceiling(report, e, affordance, metric)) for e in rooms)
            no = [(_mean(b["all_no"][metric] for b in report["baselines"][e].values())
                   if affordance == "mean" else
                   report["baselines"][e].get(affordance, {}).get("all_no", {}).get(metric))
                  for e in rooms]
            row[f"all no {metric}"] = _mean(no)
        rows[affordance] = row
    transfer = report.get("transfer") or {}
    shares = {}
    for env in rooms:
        t = transfer.get(env)
        if not t:
            continue
        last = t["scores"].get(str(max(int(k) for k in t["scores"])))
        shares[env] = _ratio(_mean(c["balanced_accuracy"] for c in last.values()),
                             _ceiling_mean(report, [env], "balanced_accuracy"))
    bins = np.zeros((10, 3))          # cases, sum of certainty, positives: pooled over rooms
    for env in rooms:
        for c in after.get(env, {}).values():
            for b, (n, mean, rate) in enumerate(c.get("bins") or []):
                if n:
                    bins[b] += (n, n * mean, n * rate)
    return {"rooms": rooms, "rows": rows, "transfer_of_ceiling": shares,
            "reliability": [[int(n), (m / n if n else None), (p / n if n else None)]
                            for n, m, p in bins]}


def _generated_lines(report: dict[str, Any]) -> list[str]:
    figures = generalisation(report)
    if not figures:
        return []
    rows, rooms = figures["rows"], figures["rooms"]
    lines = ["", f"## Generated rooms ({len(rooms)}, drawn from physical priors: "
             "sim/rooms.py)", "",
             f"Rooms {', '.join(f'`{r}`' for r in rooms)}; learned in "
             f"`{report['config']['training']}`, information-gain run, after interventions. "
             "Each generated cell: the mean over rooms ± the half-width of its 95 % "
             "confidence interval (Student's t). Bundled: the mean over "
             f"{', '.join(_unseen(report))}. Gap: bundled − generated.", "",
             "| affordance | generated observational acc % | generated acc % | generated "
             "bal % | bundled acc / bal % | gap acc / bal (points) | all no acc % | ceiling "
             "acc / bal % | Brier | ECE |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for affordance, row in rows.items():
        lines.append(
            f"| {affordance} | {_fmt(row['generated observational accuracy'])} | "
            f"{_fmt(row['generated accuracy'])} | {_fmt(row['generated balanced_accuracy'])} | "
            f"{_pct(row['bundled accuracy'])} / {_pct(row['bundled balanced_accuracy'])} | "
            f"{_points(row['gap accuracy'])} / {_points(row['gap balanced_accuracy'])} | "
            f"{_pct(row['all no accuracy'])} | {_pct(row['ceiling accuracy'])} / "
            f"{_pct(row['ceiling balanced_accuracy'])} | "
            f"{row['generated brier'][0]:.3f} | {row['generated ece'][0]:.3f} |")
    shares = figures["transfer_of_ceiling"]
    if shares:
        reached = sum(v >= TARGETS["transfer_of_ceiling"] for v in shares.values())
        lines += ["", f"Active transfer on the generated rooms: after "
                  f"{max(report['config']['transfer_k'])} experiments in each room, the "
                  f"balanced accuracy is {_fmt(_interval(list(shares.values())))}% of the room's "
                  f"balanced ceiling (mean over rooms); {reached} of {len(shares)} rooms "
                  f"reach {TARGETS['transfer_of_ceiling']:.0%}."]
    mean = rows["mean"]
    checks = [
        ("interventional accuracy", mean["generated accuracy"][0], TARGETS["accuracy"], ">="),
        ("balanced accuracy", mean["generated balanced_accuracy"][0],
         TARGETS["balanced_accuracy"], ">="),
        *[(f"{a} balanced accuracy", rows[a]["generated balanced_accuracy"][0],
           TARGETS[f"{a}_balanced"], ">=") for a in ("stack", "insert") if a in rows],
        ("generalisation gap (accuracy)", mean["gap accuracy"], TARGETS["gap"], "<="),
        ("generalisation gap (balanced accuracy)", mean["gap balanced_accuracy"],
         TARGETS["gap"], "<="),
        ("active transfer, rooms at 95 % of the balanced ceiling",
         (sum(v >= TARGETS["transfer_of_ceiling"] for v in shares.values()) / len(shares))
         if shares else float("nan"), 1.0, ">="),
        ("expected calibration error", mean["generated ece"][0], TARGETS["ece"], "<="),
    ]
    lines += ["", "| target | measured | wanted | met |", "|---|---|---|---|"]
    for what, value, wanted, sense in checks:
        met = (value >= wanted - 1e-12) if sense == ">=" else (value <= wanted + 1e-12)
        shown = f"{value:.3f}" if what.startswith("expected") else _pct(value) + "%"
        want = f"{sense} {wanted:.2f}" if what.startswith("expected") else \
            f"{sense} {_pct(wanted)}%"
        lines.append(f"| {what} | {shown} | {want} | {'yes' if met else '**no**'} |")
    return lines + _ideal_targets(report)


def _ideal_targets(report: dict[str, Any]) -> list[str]:
    """The scoring targets again for the sim run given ideal objects (the table above is
    the information-gain run on the table executor, which builds none)."""
    ideal, generated = report.get("sim_ideal"), _generated(report)
    if not ideal or not generated:
        return []
    scores, bundled = ideal["scores"], _unseen(report)
    measured = [("interventional accuracy", _phase_mean(scores, generated, "accuracy"),
                 TARGETS["accuracy"]),
                ("balanced accuracy", _phase_mean(scores, generated, "balanced_accuracy"),
                 TARGETS["balanced_accuracy"]),
                ("stack balanced accuracy",
                 _affordance_mean(scores, generated, "stack", "balanced_accuracy"),
                 TARGETS["stack_balanced"]),
                ("insert balanced accuracy",
                 _affordance_mean(scores, generated, "insert", "balanced_accuracy"),
                 TARGETS["insert_balanced"])]
    gap = (_phase_mean(scores, bundled, "accuracy") - _phase_mean(scores, generated, "accuracy"),
           _phase_mean(scores, bundled, "balanced_accuracy")
           - _phase_mean(scores, generated, "balanced_accuracy"))
    said = "; ".join(f"{what} {_pct(value)}% ({'met' if value >= wanted - 1e-12 else 'not met'})"
                     for what, value, wanted in measured)
    return ["", f"The sim run given ideal objects ({len(ideal.get('built') or [])} built, "
            f"{ideal['experiments']} experiments; *Ideal objects* above), on the generated "
            f"rooms: {said}; gap {100 * gap[0]:+.1f} / {100 * gap[1]:+.1f} points "
            f"({'met' if max(gap) <= TARGETS['gap'] + 1e-12 else 'not met'})."]


def _fmt(interval: tuple[float, float]) -> str:
    mean, half = interval
    return f"{_pct(mean)} ± {_pct(half)}" if not math.isnan(half) else _pct(mean)


def _points(value: float) -> str:
    return "—" if math.isnan(value) else f"{100 * value:+.1f}"


def _reading(report: dict[str, Any], heads: dict[str, Any]) -> list[str]:
    unseen = ", ".join(_unseen(report))
    gain = heads.get("info_gain") or next(iter(v for k, v in heads.items() if k != "baselines"))
    obs, itv = gain["observational accuracy"][0], gain["interventional accuracy"][0]
    bal_obs, bal_itv = (gain["observational balanced_accuracy"][0],
                        gain["interventional balanced_accuracy"][0])
    no = heads["baselines"]["all_no accuracy"]
    out = [f"- Mean accuracy on {unseen}: {_pct(obs)}% after observation, {_pct(itv)}% after "
           f"interventions (paper 001: {_pct(PAPER['observational'])}% → "
           f"{_pct(PAPER['interventional'])}%). Predicting \"no\" everywhere scores {_pct(no)}%.",
           f"- Balanced accuracy (0.5 for any constant predictor): {_pct(bal_obs)}% → "
           f"{_pct(bal_itv)}%."]
    worse = []
    arm = next((a for a in report["arms"] if a["strategy"] == "info_gain"), report["arms"][0])
    for env in _unseen(report):
        for affordance, after in sorted(arm["scores"]["interventional"][env].items()):
            base = report["baselines"][env].get(affordance, {}).get("all_no", {})
            if base and after["accuracy"] < base["accuracy"]:
                worse.append(f"{affordance} in {env} ({_pct(after['accuracy'])}% vs "
                             f"{_pct(base['accuracy'])}%)")
    if itv <= no:
        out.append("- **akg is worse than predicting \"no\" everywhere** on the mean of the "
                   "unseen environments.")
    if worse:
        out.append("- Below \"no\" everywhere after interventions: " + "; ".join(worse) + ".")
    out += _ceiling_reading(report, arm)
    decrease = _mean(report["uncertainty_decrease"].values())
    out.append(f"- Mean decrease in uncertainty (effective models) over the pools: "
               f"{_pct(decrease)}% (paper: {_pct(PAPER['uncertainty_decrease'])}%).")
    return out


def _ceiling_reading(report: dict[str, Any], arm: dict[str, Any]) -> list[str]:
    ceilings = report.get("ceilings") or {}
    if not ceilings:
        return []
    unseen = _unseen(report)
    scores = arm["scores"]["interventional"]
    out = [f"- Of the expressibility ceiling, after interventions on {', '.join(unseen)}: "
           f"{_pct(_of_ceiling(report, scores, unseen, 'accuracy'))}% of the accuracy "
           f"ceiling, {_pct(_of_ceiling(report, scores, unseen, 'balanced_accuracy'))}% of "
           f"the balanced one (mean over environments and affordances; ceiling "
           f"{_pct(_ceiling_mean(report, unseen, 'accuracy'))}% / "
           f"{_pct(_ceiling_mean(report, unseen, 'balanced_accuracy'))}%)."]
    short, above = [], []
    for env in report["config"]["targets"]:
        for affordance, c in sorted(ceilings.get(env, {}).items()):
            pool = c.get("pool") or {}
            if pool and not pool.get("too_large") and pool["accuracy"] < c["accuracy"]:
                short.append(f"{affordance} in {env} ({_pct(pool['accuracy'])}% vs "
                             f"{_pct(c['accuracy'])}%)")
            after = scores.get(env, {}).get(affordance)
            if after and after["accuracy"] > c["accuracy"] + 1e-9:
                above.append(f"{affordance} in {env}")
    if short:
        out.append(f"- The {report['config']['training']} pools hold no model at the ceiling "
                   "(the demonstrations' constraints left it out): " + "; ".join(short) + ".")
    if above:
        out.append("- Above the single-model ceiling by voting over models: "
                   + "; ".join(above) + ".")
    return out


def write_report(report: dict[str, Any], folder: Path) -> Path:
    """Write ``report.json``, the figures and ``report.md`` into ``folder``; returns the
    Markdown file."""
    folder.mkdir(parents=True, exist_ok=True)
    heads = summary(report)
    (folder / "report.json").write_text(json.dumps({**report, "summary": heads,
                                                    "generalisation": generalisation(report)},
                                                   separators=(",", ":"), default=float) + "\n")
    figures = _figures(report, folder)
    path = folder / "report.md"
    path.write_text(_markdown(report, heads, figures))
    return path
