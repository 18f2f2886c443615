"""The worker process of a learning run: ``python -m app.worker RUN_ID``.

Each step proposes the best experiment, claims it for the run's actor, executes it and
records the outcome through the same services robots use over HTTP (so an outcome is
one transaction, keyed for idempotency). Progress and a heartbeat go to the run row
after every step; a cancel request is honoured between steps. Killing the worker at any
point leaves at most a claimed experiment whose lease runs out.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable

import numpy as np
from sqlalchemy.orm import Session

from app.config import get_settings
from app.schemas.experiments import OutcomeIn, SelectIn
from app.services import experiments as experiment_service
from app.services.runs import HOST
from graph.beliefs import current_universe, load_all
from graph.db import make_engine, make_sessionmaker, retrying
from graph.learning_store import object_codes
from graph.models import Experiment, Run
from graph.repositories.agents import all_affordances
from graph.repositories.common import get_node
from graph.repositories.events import emit
from graph.repositories.experiments import done_count
from graph.repositories.ground_truth import labels_by_case
from graph.repositories.objects import objects_of, properties_of
from graph.types import utcnow
from learning.executors import EXECUTORS, Executor, MissingGroundTruth, TableExecutor
from learning.stopping import StopDecision, should_stop

log = logging.getLogger("akg.worker")
LEASE_SECONDS = 300.0


def _pools(session: Session) -> list[dict]:
    return [{"pool": s.name, "size": s.size, "entropy_bits": s.entropy_bits}
            for loaded in load_all(session).values() for s in loaded.belief.summaries()]


def _finish(session: Session, run: Run, status: str, reason: str, error: str | None = None) -> None:
    run.status = status
    run.error = error
    run.heartbeat_at = utcnow()
    try:
        pools = _pools(session)
    except Exception:  # the result is best effort when the run failed
        pools = []
    run.result = {"reason": reason, "experiments": run.experiments_done, "pools": pools}
    emit(session, "run.finished", run=run.id, status=status, reason=reason,
         experiments=run.experiments_done)
    session.commit()


def _table_executor(session: Session, run: Run):
    presupposes = {a.name: a.presupposes_name for a in all_affordances(session)
                   if a.presupposes_id is not None}
    return TableExecutor(labels_by_case(session, run.environment), run.noise, run.seed,
                         presupposes=presupposes)


def _sim_executor(session: Session, run: Run):
    from sim.bodies import spec_of  # the simulator is loaded only by runs that use it
    from sim.executor import SimExecutor

    objects = session.scalars(objects_of(run.environment)).all()
    return SimExecutor({o.id: spec_of(o.name, properties_of(o), o.attributes or {})
                        for o in objects}, run.noise, run.seed)


def _scene_executor(session: Session, run: Run):
    from app.services.scene_executor import SceneExecutor
    from app.services.surfaces import past_placements
    from sim.bodies import spec_of

    objects = session.scalars(objects_of(run.environment)).all()
    return SceneExecutor({o.id: spec_of(o.name, properties_of(o), o.attributes or {})
                          for o in objects}, run.noise, run.seed,
                         placements=past_placements(session, run.environment))


#: How each executor of ``learning.executors.EXECUTORS`` is built for a run.
EXECUTOR_FACTORIES: dict[str, Callable[[Session, Run], Executor]] = {
    "table": _table_executor, "sim": _sim_executor, "sim-scene": _scene_executor}
assert set(EXECUTOR_FACTORIES) == set(EXECUTORS)


def _executor(session: Session, run: Run) -> Executor:
    return EXECUTOR_FACTORIES[run.executor](session, run)


def _unrunnable(executor: Executor, beliefs, objects) -> dict[str, np.ndarray]:
    """Per affordance, the (tool, affected) indices into ``objects`` of the cases the
    executor cannot carry out (a table with labels for a sample of an environment's pairs
    has none for the rest); none for an executor that runs every case."""
    runs = getattr(executor, "runs", None)
    if runs is None:
        return {}
    ids = [o.id for o in objects]
    out, runnable = {}, False
    for name, belief in beliefs.items():
        cases = ([(t, a) for t in range(len(ids)) for a in range(len(ids)) if t != a]
                 if belief.two_role else [(t, -1) for t in range(len(ids))])
        missing = [(t, a) for t, a in cases
                   if not runs(name, ids[t], None if a < 0 else ids[a])]
        if missing:
            out[name] = np.array(missing, dtype=np.int64)
        if len(missing) < len(cases):
            runnable = True
    if beliefs and objects and not runnable:
        raise MissingGroundTruth(f"no ground truth for any case of {executor.name!r} in "
                                 "this environment", field="executor")
    return out


def _stop(session: Session, run: Run, executor: Executor) -> tuple[StopDecision, dict]:
    """The stopping rule of the learning core, whatever the strategy: a random or linear
    run stops when no experiment could teach ``min_gain`` bits, not when its own pick
    happens to teach little (the strategies are compared on the same rule). Only cases
    the executor can carry out count; returns them too, for the selection."""
    beliefs = {name: item.belief for name, item in load_all(session).items()}
    objects = session.scalars(objects_of(run.environment)).all()
    codes = object_codes(current_universe(session), objects)
    unrunnable = _unrunnable(executor, beliefs, objects)
    exclude = experiment_service.merged(
        experiment_service.exhausted_cases(session, run.environment, objects, run.max_trials),
        unrunnable)
    return should_stop(beliefs, codes, run.min_gain, exclude), unrunnable


def _built_ideal(session: Session, run: Run, decision: StopDecision, executor: Executor,
                 tried: set[tuple]) -> bool:
    """Where the stopping rule would stop, build the ideal object when it would still
    teach the run's ``min_gain`` (``app.services.ideal_objects``): learning goes on while
    an object the simulator can build would teach. The room's own objects come first; a
    request is built once (``tried``). Adds it to the simulated scene; True when built."""
    from app.services.ideal_objects import best_ideal, build_ideal
    from sim.bodies import spec_of

    if not decision.stop:
        return False
    request = best_ideal(session)
    if request is None or request.gain < run.min_gain:
        return False
    made = build_ideal(session=session, environment=run.environment, request=request,
                       seed=run.seed + run.experiments_done, tried=tried,
                       min_gain=run.min_gain)
    for obj in made:
        executor.bodies[obj.id] = spec_of(obj.name, properties_of(obj), obj.attributes or {})
    if made:
        log.info("run %s built %s for %s (%.4f bits)", run.id,
                 ", ".join(o.name for o in made), request.affordance, request.gain)
    return bool(made)


def execute_run(sessions, run_id: int) -> str:
    """Run the loop to its end; returns the final status."""
    with sessions() as session:
        run = session.get(Run, run_id)
        if run is None or run.status not in ("queued", "running"):
            return run.status if run else "missing"
        run.status, run.worker_pid, run.worker_host = "running", os.getpid(), HOST
        run.heartbeat_at = utcnow()
        session.commit()
        executor = _executor(session, run)
    tried: set[tuple] = set()  # ideal requests built, or that the priors could not build
    while True:
        with sessions() as session:
            run = session.get(Run, run_id)
            run.experiments_done = done_count(session, run.id)
            if run.cancel_requested:
                _finish(session, run, "cancelled", "cancelled")
                return "cancelled"
            if run.experiments_done >= run.max_experiments:
                _finish(session, run, "done", "max experiments")
                return "done"
            decision, unrunnable = _stop(session, run, executor)
            if run.ideal_objects and _built_ideal(session, run, decision, executor, tried):
                continue  # the next selection sees the new object
            if decision.stop:
                run.last_gain = decision.best_gain
                _finish(session, run, "done", f"stopping rule: {decision.reason}")
                return "done"
            chosen = experiment_service.select_experiments(
                session=session, run_id=run.id,
                data=SelectIn(environment=run.environment.name, strategy=run.strategy, k=1,
                              seed=run.seed + run.experiments_done,
                              max_trials=run.max_trials), exclude=unrunnable)
            if not chosen:
                run = session.get(Run, run_id)
                _finish(session, run, "done", "stopping rule: the strategy proposes nothing")
                return "done"
            experiment = chosen[0]
            actor = session.get(Run, run_id).actor.name
        with sessions() as session:
            retrying(session, lambda: experiment_service.claim(
                session=session, actor=actor, ttl=LEASE_SECONDS,
                experiment=get_node(session, Experiment, experiment.id, field="experiment_id")))
        execution = executor.execute(experiment.affordance, experiment.tool_id,
                                     experiment.affected_id)
        with sessions() as session:
            retrying(session, lambda: experiment_service.record_outcome(
                session=session,
                experiment=get_node(session, Experiment, experiment.id, field="experiment_id"),
                data=OutcomeIn(actor=actor, success=execution.success, effects=execution.effects),
                key=f"run-{run_id}-experiment-{experiment.id}", snapshots=execution.snapshots))
        with sessions() as session:
            run = session.get(Run, run_id)
            run.experiments_done += 1
            run.last_gain = experiment.gain
            run.heartbeat_at = utcnow()
            run.result = {"reason": "running", "experiments": run.experiments_done,
                          "pools": _pools(session)}
            emit(session, "run.progress", run=run.id, experiments=run.experiments_done,
                 last_gain=run.last_gain, pools=run.result["pools"])
            session.commit()
            pace = run.pace_seconds
        if pace:
            time.sleep(pace)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    run_id = int(args[0])
    settings = get_settings()
    logging.basicConfig(level=settings.log_level.upper())
    engine = make_engine(settings.database_url)
    sessions = make_sessionmaker(engine, immediate=True)
    try:
        status = execute_run(sessions, run_id)
    except Exception as error:  # recorded on the run, then the worker exits non-zero
        log.exception("run %s failed", run_id)
        with sessions() as session:
            run = session.get(Run, run_id)
            if run is not None:
                _finish(session, run, "failed", "error", f"{type(error).__name__}: {error}")
        return 1
    finally:
        engine.dispose()
    log.info("run %s %s", run_id, status)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
