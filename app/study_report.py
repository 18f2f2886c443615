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

__all__ = ["write_report", "summary"]

#: The paper's figures (001): mean transfer accuracy before and after interventions, and
#: the decrease in uncertainty.
PAPER = {"observational": 0.4706, "interventional": 0.6941, "uncertainty_decrease": 0.717}


def _mean(values) -> float:
    values = [v for v in values if v is not None and not math.isnan(v)]
    return float(np.mean(values)) if values else float("nan")


def _pct(value: float) -> str:
    return "—" if value is None or math.isnan(value) else f"{100 * value:.1f}"


def _unseen(report: dict[str, Any]) -> list[str]:
    return [e for e in report["config"]["targets"] if e != report["config"]["training"]]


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
    lines += (_ceiling_lines(report) + _sim_lines(report) + _svm_lines(report)
              + _noise_lines(report) + _transfer_lines(report))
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
            f"{_pair_of(report, sim['scores'], unseen)} |"]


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
             "| environment | experiments to the stopping rule | ceiling acc / bal % | "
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
        lines.append(f"| {env} | {t['experiments']} | {ceiling} | " + " | ".join(cells) + " |")
    return lines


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
    (folder / "report.json").write_text(json.dumps({**report, "summary": heads},
                                                   separators=(",", ":"), default=float) + "\n")
    figures = _figures(report, folder)
    path = folder / "report.md"
    path.write_text(_markdown(report, heads, figures))
    return path
