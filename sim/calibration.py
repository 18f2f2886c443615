"""Ground truth by calibration: every single-role affordance on every object and stack and
insert on every ordered pair, several seeded trials each with small pose perturbations.

A case's label is its success rate ≥ 0.5; ``failures`` lists the physical reason of each
failed trial (:mod:`sim.judge`), written apart from the labels (``data/failures/``). Trial ``k`` of a case runs with seed
``seed + k`` whatever else is calibrated, so any case can be re-run alone and gives the
same outcomes (the reproduction test relies on it).
"""

from __future__ import annotations

import itertools
import multiprocessing
import random
from collections.abc import Callable, Mapping, Sequence

from sim.bodies import BodySpec
from learning.perception import SINGLE_OBJECT_ACTIONS
from sim.primitives import attempt

__all__ = ["cases_of", "run_case", "calibrate", "documents", "reason_table", "SINGLE", "PAIRED"]

SINGLE = SINGLE_OBJECT_ACTIONS
PAIRED = ("stack", "insert")

Case = tuple[str, str, str | None]


def cases_of(names: Sequence[str], pairs: int | None = None, seed: int = 0) -> list[Case]:
    """Every single-role case, and stack and insert on every ordered pair or, with
    ``pairs``, on a sample of that many ordered pairs drawn with ``seed`` (each pair tried
    for both): a 14-object room has 182 ordered pairs, and the mean over rooms, not any
    one room's figure, is what a sample must estimate well."""
    singles = [(a, n, None) for a in SINGLE for n in names]
    ordered = list(itertools.permutations(names, 2))
    if pairs is not None and pairs < len(ordered):
        rng = random.Random(seed)
        ordered = sorted(rng.sample(ordered, pairs), key=ordered.index)
    return singles + [(a, t, o) for a in PAIRED for t, o in ordered]


def run_case(bodies: Mapping[str, BodySpec], case: Case, trials: int, noise: float,
             seed: int) -> dict:
    affordance, tool, affected = case
    results = [attempt(affordance, bodies[tool], bodies[affected] if affected else None,
                       seed=seed + k, noise=noise) for k in range(trials)]
    rate = sum(r.success for r in results) / trials
    return {"affordance": affordance, "tool": tool, "affected": affected,
            "label": rate >= 0.5, "rate": round(rate, 4),
            "failures": [r.effects["failure"] for r in results if not r.success]}


def _work(job):
    return run_case(*job)


def calibrate(bodies: Mapping[str, BodySpec], *, trials: int = 3, noise: float = 0.01,
              seed: int = 0, workers: int = 1, pairs: int | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Labels for every case of ``bodies`` (or a sample of ``pairs`` ordered pairs for
    stack and insert, drawn with ``seed``), in :func:`cases_of` order."""
    refused = [f"{spec.name}: {spec.unbuildable}" for spec in bodies.values() if spec.unbuildable]
    if refused:
        raise ValueError("cannot calibrate what the simulator cannot build: "
                         + "; ".join(refused))
    jobs = [(bodies, case, trials, noise, seed)
            for case in cases_of(list(bodies), pairs, seed)]
    out: list[dict] = []
    if workers <= 1:
        for job in jobs:
            out.append(_work(job))
            if progress:
                progress(len(out), len(jobs))
        return out
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        for label in pool.imap(_work, jobs):
            out.append(label)
            if progress:
                progress(len(out), len(jobs))
    return out


def documents(environment: str, measured: Sequence[Mapping], *, trials: int, noise: float,
              seed: int, pairs: int | None = None) -> tuple[dict, dict]:
    """The ground-truth document (``ground_truth/<environment>.json``: the labels) and the
    failures document (``failures/<environment>.json``: each failed trial's reason) of
    :func:`calibrate`'s results."""
    labels = [{k: v for k, v in m.items() if k != "failures"} for m in measured]
    truth = {"environment": environment, "source": "akg calibrate", "trials": trials,
             "pose_noise_m": noise, "seed": seed,
             **({"sampled_pairs": pairs} if pairs is not None else {}), "labels": labels}
    failures = {"environment": environment, "cases": [
        {k: m[k] for k in ("affordance", "tool", "affected", "failures")}
        for m in measured if m["failures"]]}
    return truth, failures


def reason_table(documents: Sequence[Mapping]) -> str:
    """A Markdown table of failed trials by physical reason (rows) and environment
    (columns), from ``data/failures/*.json`` documents."""
    from collections import Counter

    from sim.judge import REASONS

    counts = {d["environment"]: Counter(r for case in d["cases"] for r in case["failures"])
              for d in documents}
    environments = sorted(counts)
    lines = ["| reason | " + " | ".join(environments) + " |",
             "|---|" + "---|" * len(environments)]
    for reason in REASONS:
        if any(counts[e][reason] for e in environments):
            lines.append(f"| `{reason}` | " + " | ".join(str(counts[e][reason])
                                                       for e in environments) + " |")
    return "\n".join(lines)
