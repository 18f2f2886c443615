"""The evaluation study of paper 001, run through the service's own code paths.

For each strategy (and each seed of ``random``) a fresh embedded database of its own is
migrated and loaded with the bundled data (or another data folder); the pools are
generated from the training environment's demonstrations; predictions for every target
environment are scored against the stored ground truth (observational learning); then a
learning run with the ``table`` executor experiments in the training environment until
the stopping rule (``app.worker.execute_run``, in this process), and the predictions are
scored again after 5, 10, 20 experiments and at the end (interventional learning).
Baselines, lower bounds and effective model counts come from :mod:`learning.metrics`; the
expressibility ceiling of every environment and affordance (the best any single model of
the hypothesis language reaches on that environment's own labels, and the best of the
pools the training demonstrations generate) from :mod:`learning.ceiling`.

The result is plain data (``report.json``); :mod:`app.study_report` writes it up.
"""

from __future__ import annotations

import math
import sqlite3
import tempfile
import time
from collections.abc import Callable, Sequence
from contextlib import closing
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from sqlalchemy.orm import Session

from app.config import PROJECT_ROOT
from app.migrate import upgrade
from app.schemas.evaluation import EvaluateIn
from app.schemas.learning import GenerateIn
from app.schemas.runs import RunIn
from app.services import evaluation as evaluation_service
from app.services import learning as learning_service
from app.services import runs as run_service
from app.services.bundled_data import load_bundled_data
from app.services.ideal_objects import IDEAL_PREFIX
from app.worker import execute_run
from graph.beliefs import current_universe, load_all
from graph.db import make_engine, make_sessionmaker
from graph.evidence import evidence_of
from graph.learning_store import object_codes
from graph.models import Environment, Run
from graph.repositories import agents as agent_repo
from graph.repositories import experiments as experiment_repo
from graph.repositories import pools as pool_repo
from graph.repositories.common import get_node_by_name
from graph.repositories.experiments import done_count
from graph.repositories.ground_truth import labels_by_case
from graph.repositories.objects import objects_of
from learning.baseline_svm import FeatureSVM, feature_names, features
from learning.ceiling import OBJECTIVES, ceilings, pool_ceiling
from learning.errors import LearningError, PoolTooLarge
from learning.metrics import (
    Confusion,
    baselines,
    confusion,
    distinguishable_classes,
    lower_bound,
)
from learning.presupposition import whole_action_space
from learning.space import OptionSpace
from learning.universe import Universe

__all__ = ["StudyConfig", "run_study"]


@dataclass(frozen=True)
class StudyConfig:
    """What one study measures."""

    name: str = "default"
    data_dir: Path = PROJECT_ROOT / "data"
    training: str = "toy"
    targets: tuple[str, ...] = ("breakfast", "bathroom", "chemistry", "toy")
    strategies: tuple[str, ...] = ("info_gain", "linear", "learning_progress", "random")
    random_seeds: int = 5
    epsilon: float = 0.05
    noise: float = 0.0
    min_gain: float = 0.01
    max_experiments: int = 200
    checkpoints: tuple[int, ...] = (5, 10, 20)
    threshold: float = 0.33
    #: Outcome flip rates of the noise study (besides the main runs' ``noise``).
    noise_levels: tuple[float, ...] = (0.05, 0.1, 0.2)
    #: Experiments in each target environment after toy learning (active transfer).
    transfer_k: tuple[int, ...] = (5, 10, 20)
    #: The headline run again with the ``sim`` executor (the simulated PR2), this pose
    #: noise (m); None leaves it out.
    sim_noise: float | None = 0.005
    #: Targets that are rooms drawn from physical priors (:mod:`sim.rooms`), reported
    #: apart from the bundled ones: the generalisation gap is bundled − generated.
    generated: tuple[str, ...] = ()
    #: The sim run once more with ``ideal_objects``: where the stopping rule would stop, the
    #: simulated PR2 is given the ideal object (app.services.ideal_objects).
    ideal_objects: bool = True
    #: The sim runs' budget: enough for the plain run to reach its stopping rule and the
    #: run with ideal objects to go on past it (toy: about 50, and 70).
    sim_max_experiments: int = 150


@dataclass
class Arm:
    """One learning run of the study: a strategy and a seed."""

    strategy: str
    seed: int
    experiments: int = 0
    stop_reason: str = ""
    seconds: float = 0.0
    #: pool name -> phase/experiment points {"experiment", "event", "size", "effective"}
    curves: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    #: "observational" | "after k" | "interventional" -> env -> affordance -> confusion
    scores: dict[str, dict[str, dict[str, dict[str, Any]]]] = field(default_factory=dict)


def _scores(session: Session, environment: str, threshold: float) -> dict[str, dict[str, Any]]:
    """Per affordance: the confusion's scores, and how calibrated the certainties are
    (Brier score, expected calibration error, reliability bins)."""
    answer = evaluation_service.evaluate(
        session=session, data=EvaluateIn(environment=environment, threshold=threshold))
    return {r.affordance: {**Confusion(r.true_positive, r.false_positive, r.true_negative,
                                       r.false_negative).as_dict(),
                           "brier": r.brier, "ece": r.ece, "bins": r.reliability}
            for r in answer.results}


def _score(session: Session, config: StudyConfig) -> dict[str, dict[str, dict[str, Any]]]:
    return {env: _scores(session, env, config.threshold) for env in config.targets}


def _pools(session: Session) -> dict[str, dict[str, Any]]:
    out = {}
    for pool, belief in pool_repo.pools_with_beliefs(session):
        out[f"{pool.affordance.name}/{pool.role}"] = {
            "power_set": pool.power_set, "salient_super_set": pool.salient_super_set,
            "consistent": pool.consistent, "size": pool.size,
            "entropy_bits": pool.entropy_bits, "effective": 2.0 ** pool.entropy_bits}
    return out


def _lower_bounds(session: Session, training: str) -> dict[str, dict[str, int]]:
    """Per pool: distinguishable model classes on the training objects, and the fewest
    experiments that can tell them apart."""
    environment = get_node_by_name(session, Environment, training, field="training")
    objects = session.scalars(objects_of(environment)).all()
    codes = object_codes(current_universe(session), objects)
    out = {}
    for name, loaded in load_all(session).items():
        for role in loaded.belief.pool_names():
            classes = distinguishable_classes(loaded.belief, codes, role)
            out[f"{name}/{role}"] = {"classes": classes, "lower_bound": lower_bound(classes)}
    return out


def _curves(session: Session) -> dict[str, list[dict[str, Any]]]:
    curves: dict[str, list[dict[str, Any]]] = {}
    for pool, _ in pool_repo.pools_with_beliefs(session):
        points = []
        for step, point in enumerate(pool_repo.history_of(session, pool.id)):
            points.append({"step": step, "event": point.event, "size": point.size,
                           "effective": 2.0 ** point.entropy_bits})
        curves[f"{pool.affordance.name}/{pool.role}"] = points
    return curves


def _remove_database(path: Path) -> None:
    """Remove an SQLite database and its write-ahead log: a copy written over the file
    alone would be read with the log of the database it replaced."""
    for leftover in (path, path.with_name(path.name + "-wal"), path.with_name(path.name + "-shm")):
        leftover.unlink(missing_ok=True)


def _copy_database(source: Path, target: Path) -> None:
    """A consistent copy of an SQLite database (with what its write-ahead log holds) in
    place of whatever was at ``target``."""
    _remove_database(target)
    with closing(sqlite3.connect(source)) as src, closing(sqlite3.connect(target)) as dst:
        src.backup(dst)


def _fresh(config: StudyConfig, path: Path, epsilon: float):
    """A new database at ``path`` (replacing one left there): migrated, loaded, pools
    generated."""
    _remove_database(path)
    engine = make_engine(f"sqlite:///{path}")
    upgrade(engine)
    sessions = make_sessionmaker(engine, immediate=True)
    with sessions() as session:
        load_bundled_data(session=session, data_dir=config.data_dir)
        learning_service.generate(session=session, data=GenerateIn(epsilon=epsilon))
    return engine, sessions


def _learn(sessions, config: StudyConfig, *, environment: str, strategy: str, seed: int,
           noise: float, caps: Sequence[int], checkpoint: Callable[[Session, int], None],
           executor: str = "table", ideal_objects: bool = False) -> tuple[int, str]:
    """A learning run (the table executor unless told) through the worker's loop, in this process,
    stopped at each of ``caps`` in turn (``checkpoint`` sees the database there) until the
    stopping rule ends it. Returns (experiments, why it ended); a run whose outcomes
    contradict every hypothesis (ε = 0) ends there."""
    with sessions() as session:
        run = run_service.create_run(
            session=session, admission=run_service.Admission(max_active=1), data=RunIn(
            environment=environment, strategy=strategy, executor=executor, noise=noise,
            seed=seed, min_gain=config.min_gain, max_experiments=max(caps),
            ideal_objects=ideal_objects))
        run_id = run.id
    for cap in sorted(set(caps)):
        with sessions() as session:
            run = session.get(Run, run_id)
            if run.status == "done" and not run.result["reason"] == "max experiments":
                break
            run.max_experiments, run.status = cap, "queued"
            session.commit()
        try:
            execute_run(sessions, run_id)
        except LearningError as error:  # every hypothesis ruled out: the run ends here
            with sessions() as session:
                return done_count(session, run_id), f"failed: {error.detail}"
        with sessions() as session:
            if session.get(Run, run_id).experiments_done >= cap:
                checkpoint(session, cap)
    with sessions() as session:
        run = session.get(Run, run_id)
        return run.experiments_done, run.result["reason"]


def _top_logic(session: Session) -> dict[str, str]:
    """The heaviest model of each pool in logic form, with its posterior weight."""
    out = {}
    for name, loaded in load_all(session).items():
        for role in loaded.belief.pool_names():
            weights = loaded.belief.model_weights(role).reshape(-1)
            top = int(np.argmax(weights))
            out[f"{name}/{role}"] = (f"{loaded.belief.space(role).model(top).logic(name)} "
                                     f"({weights[top]:.0%})")
    return out


def _top_models(session: Session) -> dict[str, int]:
    """The heaviest model of each pool (its flat index)."""
    out = {}
    for name, loaded in load_all(session).items():
        for role in loaded.belief.pool_names():
            out[f"{name}/{role}"] = int(np.argmax(loaded.belief.model_weights(role)))
    return out


def _survival(session: Session, clean: dict[str, int]) -> dict[str, str]:
    """Per pool: does the model the noise-free labels select still weigh most (kept), is
    it outweighed (lost) or ruled out for good (pruned)?"""
    out = {}
    for name, loaded in load_all(session).items():
        for role in loaded.belief.pool_names():
            pool = f"{name}/{role}"
            weights = loaded.belief.model_weights(role).reshape(-1)
            weight = weights[clean[pool]]
            out[pool] = ("pruned" if weight == 0 else
                         "kept" if weight >= weights.max() * (1 - 1e-9) else "lost")
    return out


def _arm(config: StudyConfig, strategy: str, seed: int, folder: Path,
         shared: dict[str, Any]) -> Arm:
    arm = Arm(strategy, seed)
    path = folder / f"{strategy}-{seed}.db"
    engine, sessions = _fresh(config, path, config.epsilon)
    try:
        with sessions() as session:
            if not shared:
                shared["generated"] = _pools(session)
                shared["lower_bounds"] = _lower_bounds(session, config.training)
            arm.scores["observational"] = _score(session, config)

        def checkpoint(session: Session, cap: int) -> None:
            if cap in config.checkpoints:
                arm.scores[f"after {cap}"] = _score(session, config)

        started = time.perf_counter()
        arm.experiments, arm.stop_reason = _learn(
            sessions, config, environment=config.training, strategy=strategy, seed=seed,
            noise=config.noise, caps=[*config.checkpoints, config.max_experiments],
            checkpoint=checkpoint)
        arm.seconds = time.perf_counter() - started
        with sessions() as session:
            arm.scores["interventional"] = _score(session, config)
            arm.curves = _curves(session)
            shared.setdefault("final_pools", {})[f"{strategy}-{seed}"] = _pools(session)
            if strategy == "info_gain" and "clean_models" not in shared:
                shared["clean_models"] = _top_models(session)
                shared["trained"] = path
                shared["svm"] = _svm(session, config)
                shared["svm"]["causal_models"] = _top_logic(session)
    finally:
        engine.dispose()
    return arm


def _svm(session: Session, config: StudyConfig) -> dict[str, Any]:
    """Paper 002's baseline on the same evidence (the demonstrations and the information-
    gain run's outcomes): per affordance, an RBF SVM on forward-selected one-hot features,
    scored on every target; with its distinctive features."""
    universe = current_universe(session)
    out: dict[str, Any] = {"features": {}, "scores": {env: {} for env in config.targets}}
    cases_of = {env: _labelled_cases(session, get_node_by_name(
        session, Environment, env, field="targets"), universe) for env in config.targets}
    for affordance in agent_repo.all_affordances(session):
        demos, outcomes = evidence_of(session, affordance, universe)
        if not demos:
            continue
        two = len(affordance.roles) == 2
        cases = [(d.tool, d.affected, True) for d in demos] + [
            (o.tool, o.affected, o.success) for o in outcomes]
        x = features(universe, np.stack([c[0] for c in cases]),
                     np.stack([c[1] for c in cases]) if two else None)
        svm = FeatureSVM().fit(x, np.array([c[2] for c in cases]),
                               feature_names(universe, two))
        out["features"][affordance.name] = svm.selected
        for env, cases in cases_of.items():
            if affordance.name not in cases:
                continue
            tools, affected, labels = cases[affordance.name]
            predicted = svm.predict(features(universe, tools, affected if two else None))
            out["scores"][env][affordance.name] = confusion(labels, predicted).as_dict()
    return out


def _sim_run(config: StudyConfig, folder: Path, *, ideal: bool = False) -> dict[str, Any]:
    """The information-gain run with the simulated PR2 as executor: its experiments, wall
    time per experiment, and how often its outcomes agree with the stored ground truth;
    with ``ideal`` the run builds the ideal object where it would stop (how many: ``built``)."""
    engine, sessions = _fresh(config, folder / ("sim-ideal.db" if ideal else "sim.db"),
                              config.epsilon)
    try:
        started = time.perf_counter()
        experiments, reason = _learn(
            sessions, config, environment=config.training, strategy="info_gain", seed=0,
            noise=config.sim_noise or 0.0, caps=[config.sim_max_experiments],
            checkpoint=lambda session, cap: None, executor="sim", ideal_objects=ideal)
        seconds = time.perf_counter() - started
        with sessions() as session:
            environment = get_node_by_name(session, Environment, config.training,
                                           field="training")
            truth = labels_by_case(session, environment)
            built = [o.name for o in session.scalars(objects_of(environment))
                     if o.name.startswith(IDEAL_PREFIX)]
            pairs = [(truth.get((e.affordance.name, a.tool_id, a.affected_id)), a.success,
                      a.effects.get("wall_seconds"))
                     for e, a in experiment_repo.done_with_actions(session, environment.id)]
            scores = _score(session, config)
    finally:
        engine.dispose()
    labelled = [(t, s) for t, s, _ in pairs if t is not None]
    walls = [w for _, _, w in pairs if w is not None]
    return {"experiments": experiments, "reason": reason, "seconds": seconds,
            "wall_per_experiment": float(np.median(walls)) if walls else float("nan"),
            "agreement": (sum(t == s for t, s in labelled) / len(labelled)
                          if labelled else float("nan")), "compared": len(labelled),
            "scores": scores, "built": built}


def _noise_study(config: StudyConfig, folder: Path, clean: dict[str, int]) -> list[dict]:
    """Information-gain runs on flipped outcomes, with the noise-aware posterior and with
    the paper's hard pruning (ε = 0)."""
    rows = []
    for flip in config.noise_levels:
        # (once when the study's own ε is the paper's 0)
        for epsilon in dict.fromkeys((config.epsilon, 0.0)):
            engine, sessions = _fresh(config, folder / f"noise-{flip}-{epsilon}.db", epsilon)
            try:
                experiments, reason = _learn(
                    sessions, config, environment=config.training, strategy="info_gain",
                    seed=0, noise=flip, caps=[config.max_experiments],
                    checkpoint=lambda session, cap: None)
                with sessions() as session:
                    rows.append({"flip": flip, "epsilon": epsilon, "experiments": experiments,
                                 "reason": reason, "scores": _score(session, config),
                                 "survival": _survival(session, clean)})
            finally:
                engine.dispose()
    return rows


def _transfer(config: StudyConfig, folder: Path, trained: Path) -> dict[str, dict[str, Any]]:
    """Active transfer: from the state toy learning left, k information-gain experiments
    in each target environment itself (a copy of the trained database per target)."""
    out: dict[str, dict[str, Any]] = {}
    for env in config.targets:
        if env == config.training:
            continue
        path = folder / f"transfer-{env}.db"
        _copy_database(trained, path)
        engine = make_engine(f"sqlite:///{path}")
        sessions = make_sessionmaker(engine, immediate=True)
        scores: dict[str, Any] = {}
        try:
            with sessions() as session:
                scores["0"] = _score_one(session, env, config)

            def checkpoint(session: Session, cap: int) -> None:
                scores[str(cap)] = _score_one(session, env, config)

            experiments, reason = _learn(
                sessions, config, environment=env, strategy="info_gain", seed=0,
                noise=config.noise, caps=list(config.transfer_k), checkpoint=checkpoint)
            with sessions() as session:
                final = _score_one(session, env, config)
                pools = _pools_in(session, env)
            # A run that reached the stopping rule before k experiments stays as it ended.
            for k in config.transfer_k:
                scores.setdefault(str(k), final)
            out[env] = {"experiments": experiments, "reason": reason, "scores": scores,
                        "pools": pools}
        finally:
            engine.dispose()
    return out


def _score_one(session: Session, env: str, config: StudyConfig) -> dict[str, Any]:
    return _scores(session, env, config.threshold)


def _baselines(config: StudyConfig, folder: Path) -> dict[str, dict[str, dict[str, Any]]]:
    """The trivial predictors per target environment and affordance, the majority label
    taken from the training environment's ground truth."""
    engine = make_engine(f"sqlite:///{folder / 'baselines.db'}")
    try:
        upgrade(engine)
        with make_sessionmaker(engine)() as session:
            load_bundled_data(session=session, data_dir=config.data_dir)

            def truth(name: str) -> dict[str, list[bool]]:
                env = get_node_by_name(session, Environment, name, field="environment")
                out: dict[str, list[bool]] = {}
                for (affordance, _, _), label in labels_by_case(session, env).items():
                    out.setdefault(affordance, []).append(label)
                return out

            training = truth(config.training)
            result = {}
            for env in config.targets:
                result[env] = {}
                for affordance, labels in sorted(truth(env).items()):
                    scores = baselines(np.array(labels), np.array(training.get(affordance, [])))
                    result[env][affordance] = {k: v.as_dict() for k, v in scores.items()}
            return result
    finally:
        engine.dispose()


def _labelled_cases(session: Session, environment: Environment, universe: Universe
                    ) -> dict[str, tuple[np.ndarray, np.ndarray | None, np.ndarray]]:
    """Per affordance, the stored labels of ``environment`` as (tool codes, affected codes
    or None, labels): the cases the evaluation scores."""
    objects = session.scalars(objects_of(environment)).all()
    codes = dict(zip((o.id for o in objects), object_codes(universe, objects)))
    cases: dict[str, list[tuple[int, int | None, bool]]] = {}
    for (affordance, tool, affected), label in labels_by_case(session, environment).items():
        cases.setdefault(affordance, []).append((tool, affected, label))
    out = {}
    for affordance, items in sorted(cases.items()):
        two = items[0][1] is not None
        out[affordance] = (np.stack([codes[t] for t, _, _ in items]),
                           np.stack([codes[a] for _, a, _ in items]) if two else None,
                           np.array([label for _, _, label in items], dtype=bool))
    return out


def _ceilings(config: StudyConfig, folder: Path) -> dict[str, dict[str, Any]]:
    """Per target environment and affordance: the expressibility ceiling on its own stored
    labels (accuracy and balanced accuracy, each with its best model), the share of its
    majority label, and the ceiling of the pools the training demonstrations generate
    (every model of the pool enumerated)."""
    engine, sessions = _fresh(config, folder / "ceilings.db", config.epsilon)
    try:
        with sessions() as session:
            universe = current_universe(session)
            pools = _pool_spaces(session)
            out: dict[str, dict[str, Any]] = {}
            for env in config.targets:
                environment = get_node_by_name(session, Environment, env, field="targets")
                out[env] = {}
                for affordance, (tools, affected, labels) in _labelled_cases(
                        session, environment, universe).items():
                    best = ceilings(universe, tools, labels, affected)
                    positives = int(labels.sum())
                    entry: dict[str, Any] = {
                        "cases": len(labels), "positives": positives,
                        "majority_share": max(positives, len(labels) - positives) / len(labels),
                        "accuracy": best["accuracy"].accuracy,
                        "balanced_accuracy": best["balanced_accuracy"].balanced_accuracy,
                        "best": {o: best[o].as_dict(affordance) for o in OBJECTIVES}}
                    if affordance in pools:
                        entry["pool"] = _pool_ceiling(pools[affordance], tools, labels,
                                                      affected, affordance)
                    out[env][affordance] = entry
            return out
    finally:
        engine.dispose()


def _pool_spaces(session: Session) -> dict[str, dict[str, OptionSpace]]:
    """Each affordance's pools as they are stored, the tool pool of one that presupposes
    another scored as the whole action (carry AND its own)."""
    every = load_all(session)
    pools = {name: {role: loaded.belief.space(role) for role in loaded.belief.pool_names()}
             for name, loaded in every.items()}
    for name, loaded in every.items():
        first = every.get(loaded.belief.presupposes or "")
        if first is not None:
            pools[name]["tool"] = whole_action_space(first.belief.space("tool"),
                                                     pools[name]["tool"])
    return pools


def _pools_in(session: Session, env: str) -> dict[str, dict[str, Any]]:
    """Per affordance, the models its stored pools hold and the best of them on ``env``'s
    own labels (:func:`_pool_ceiling`): after active transfer, pools that grew show here."""
    universe = current_universe(session)
    pools = _pool_spaces(session)
    environment = get_node_by_name(session, Environment, env, field="targets")
    out = {}
    for affordance, (tools, affected, labels) in _labelled_cases(session, environment,
                                                                 universe).items():
        if affordance in pools:
            out[affordance] = _pool_ceiling(pools[affordance], tools, labels, affected,
                                            affordance)
    return out


def _pool_ceiling(spaces: dict[str, OptionSpace], tools: np.ndarray, labels: np.ndarray,
                  affected: np.ndarray | None, affordance: str) -> dict[str, Any]:
    """The best model of these pools on the labels; ``sizes`` the models of each role."""
    sizes = {role: space.size for role, space in spaces.items()}
    try:
        best = {o: pool_ceiling(spaces, tools, labels, affected, objective=o)
                for o in OBJECTIVES}
    except PoolTooLarge as error:
        return {"models": error.size, "too_large": True, "sizes": sizes}
    return {"models": best["accuracy"].searched, "too_large": False, "sizes": sizes,
            "accuracy": best["accuracy"].accuracy,
            "balanced_accuracy": best["balanced_accuracy"].balanced_accuracy,
            "best": {o: best[o].as_dict(affordance) for o in OBJECTIVES}}


def _arms(config: StudyConfig) -> list[tuple[str, int]]:
    arms = []
    for strategy in config.strategies:
        seeds = range(config.random_seeds) if strategy == "random" else range(1)
        arms += [(strategy, seed) for seed in seeds]
    return arms


def run_study(config: StudyConfig, *,
              progress: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """Run every arm of the study; returns the report's data (JSON-ready)."""
    started = time.perf_counter()
    shared: dict[str, Any] = {}
    arms: list[Arm] = []
    with tempfile.TemporaryDirectory(prefix="akg-study-") as folder:
        for strategy, seed in _arms(config):
            arm = _arm(config, strategy, seed, Path(folder), shared)
            progress(f"{strategy} (seed {seed}): {arm.experiments} experiments, "
                     f"{arm.stop_reason}")
            arms.append(arm)
        noise_rows = (_noise_study(config, Path(folder), shared["clean_models"])
                      if config.noise_levels and "clean_models" in shared else [])
        progress(f"noise study: {len(noise_rows)} runs")
        transfer = (_transfer(config, Path(folder), shared["trained"])
                    if config.transfer_k and "trained" in shared else {})
        progress(f"active transfer: {len(transfer)} environments")
        sim = _sim_run(config, Path(folder)) if config.sim_noise is not None else None
        sim_ideal = (_sim_run(config, Path(folder), ideal=True)
                     if config.sim_noise is not None and config.ideal_objects else None)
        if sim is not None:
            progress(f"sim executor: {sim['experiments']} experiments, {sim['reason']}")
        trivial = _baselines(config, Path(folder))
        ceiling = _ceilings(config, Path(folder))
        progress(f"expressibility ceiling: {sum(map(len, ceiling.values()))} "
                 "environment-affordances")
    settings = {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(config).items()}
    return {"config": settings, "seconds": time.perf_counter() - started,
            "pools": {"generated": shared["generated"], "final": shared["final_pools"],
                      "lower_bounds": shared["lower_bounds"]},
            "arms": [asdict(a) for a in arms], "baselines": trivial, "ceilings": ceiling,
            "noise_study": noise_rows, "transfer": transfer, "svm": shared.get("svm"),
            "sim": sim, "sim_ideal": sim_ideal,
            "uncertainty_decrease": _uncertainty_decrease(shared, arms)}


def _uncertainty_decrease(shared: dict[str, Any], arms: Sequence[Arm]) -> dict[str, float]:
    """Per pool, the information-gain arm's fall in effective models, as a share of the
    effective models after observation: (before − after) / before."""
    first = next((a for a in arms if a.strategy == "info_gain"), arms[0] if arms else None)
    if first is None:
        return {}
    final = shared["final_pools"][f"{first.strategy}-{first.seed}"]
    out = {}
    for name, before in shared["generated"].items():
        after = final.get(name, before)["effective"]
        out[name] = (before["effective"] - after) / before["effective"] \
            if before["effective"] > 0 and not math.isnan(after) else 0.0
    return out
