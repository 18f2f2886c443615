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

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.config import get_settings
from app.schemas.experiments import OutcomeIn, SelectIn
from app.services import experiments as experiment_service
from app.services.beliefs import load_all
from app.services.evaluation import labels_by_id
from app.services.runs import HOST
from graph.db import make_engine, make_sessionmaker
from graph.models import Experiment, Object, Run
from graph.repositories.objects import properties_of
from graph.repositories.events import emit
from graph.types import utcnow
from learning.executors import TableExecutor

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


def _executor(session: Session, run: Run):
    if run.executor == "sim":
        from sim.bodies import spec_of  # the simulator is loaded only by runs that use it
        from sim.executor import SimExecutor

        objects = session.scalars(select(Object).where(Object.environment_id == run.environment_id))
        return SimExecutor({o.id: spec_of(o.name, properties_of(o), o.attributes or {})
                            for o in objects}, run.noise, run.seed)
    return TableExecutor(labels_by_id(session, run.environment), run.noise, run.seed)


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
    while True:
        with sessions() as session:
            run = session.get(Run, run_id)
            run.experiments_done = session.scalar(
                select(func.count()).select_from(Experiment)
                .where(Experiment.run_id == run.id, Experiment.status == "done")) or 0
            if run.cancel_requested:
                _finish(session, run, "cancelled", "cancelled")
                return "cancelled"
            if run.experiments_done >= run.max_experiments:
                _finish(session, run, "done", "max experiments")
                return "done"
            chosen = experiment_service.select_experiments(
                session=session, run_id=run.id,
                data=SelectIn(environment=run.environment.name, strategy=run.strategy, k=1,
                              seed=run.seed + run.experiments_done))
            if not chosen or chosen[0].gain < run.min_gain:
                run = session.get(Run, run_id)
                run.last_gain = chosen[0].gain if chosen else None
                _finish(session, run, "done", "stopping rule: best gain below min_gain")
                return "done"
            experiment = chosen[0]
            actor = session.get(Run, run_id).actor.name
        with sessions() as session:
            experiment_service.claim(session=session, experiment_id=experiment.id, actor=actor,
                                     ttl=LEASE_SECONDS)
        execution = executor.execute(experiment.affordance, experiment.tool_id,
                                     experiment.affected_id)
        with sessions() as session:
            experiment_service.record_outcome(
                session=session, experiment_id=experiment.id,
                data=OutcomeIn(actor=actor, success=execution.success, effects=execution.effects),
                key=f"run-{run_id}-experiment-{experiment.id}", snapshots=execution.snapshots)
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
