"""Background learning runs: created here, executed by a worker process (``app.worker``).

A run's settings, progress and result are rows, so a run outlives the process that
started it: a run whose worker stopped beating is marked ``interrupted`` (when a server
starts, and whenever the run is read) and can be resumed.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from datetime import timedelta

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.exceptions import InvalidSetting, TooManyRuns
from app.schemas.common import Page
from app.schemas.runs import RunIn, RunRead
from graph.errors import NodeInUse
from graph.models import Actor, Environment, Run
from graph.repositories import runs as repo
from graph.repositories.common import get_node_by_name, page
from graph.repositories.experiments import done_count
from graph.types import utcnow
from learning.executors import MAX_POSE_NOISE

__all__ = ["Admission", "run_read", "list_runs", "create_run", "launch_worker", "start_run", "read_run", "cancel_run",
           "resume_run", "mark_stale_runs", "worker_gone", "STALE_SECONDS", "HOST",
           "RETRY_AFTER_SECONDS",
           "Launcher"]

#: A running run whose worker has not beaten for this long is taken as interrupted.
STALE_SECONDS = float(os.environ.get("AKG_RUN_STALE_SECONDS", "15"))
HOST = socket.gethostname()
#: What a refused client is told to wait before asking again (s).
RETRY_AFTER_SECONDS = 30


def run_read(run: Run) -> RunRead:
    return RunRead(id=run.id, environment=run.environment.name, actor=run.actor.name,
                   strategy=run.strategy, executor=run.executor,
                   max_experiments=run.max_experiments, min_gain=run.min_gain,
                   max_trials=run.max_trials, noise=run.noise,
                   seed=run.seed, ideal_objects=run.ideal_objects, status=run.status, cancel_requested=run.cancel_requested,
                   experiments_done=run.experiments_done, last_gain=run.last_gain,
                   result=run.result, error=run.error, created_at=run.created_at,
                   updated_at=run.updated_at)


@dataclass(frozen=True)
class Admission:
    """How many runs may be active at once, in all and per API key (``key_id`` is the
    caller's, None from the command line)."""

    max_active: int
    per_key: int | None = None
    key_id: int | None = None


def _check_capacity(session: Session, admission: Admission) -> None:
    """Refuse one more active run when ``max_active`` are queued or running (or ``per_key``
    of the caller's key): each starts a worker process (~100 MB). Runs whose worker died
    are marked interrupted first, so they do not hold a place."""
    mark_stale_runs(session=session)
    repo.lock_admission(session)
    active = repo.active_ids(session)
    if len(active) >= admission.max_active:
        raise TooManyRuns(
            f"{len(active)} runs are active (runs {', '.join(map(str, active))}), the most "
            f"AKG_MAX_ACTIVE_RUNS allows ({admission.max_active}); retry when one has "
            "finished, or cancel one.", active=active, retry_after=RETRY_AFTER_SECONDS)
    if admission.key_id is None or admission.per_key is None:
        return
    mine = repo.active_ids(session, api_key_id=admission.key_id)
    if len(mine) >= admission.per_key:
        raise TooManyRuns(
            f"This key has {len(mine)} active runs (runs {', '.join(map(str, mine))}), the "
            f"most AKG_MAX_RUNS_PER_KEY allows ({admission.per_key}); retry when one has "
            "finished, or cancel one.", active=mine, retry_after=RETRY_AFTER_SECONDS)


def create_run(*, session: Session, data: RunIn, admission: Admission) -> Run:
    if data.executor in ("sim", "sim-scene") and data.noise > MAX_POSE_NOISE:
        raise InvalidSetting(f"the sim executor's noise is a pose noise of at most "
                             f"{MAX_POSE_NOISE} m", field="noise")
    if data.ideal_objects and data.executor != "sim":
        raise InvalidSetting("only the sim executor builds ideal objects: the table executor "
                             "has no ground truth for an object it did not store, and the "
                             "sim-scene executor keeps one scene whose layout it plans",
                             field="ideal_objects")
    environment = get_node_by_name(session, Environment, data.environment, field="environment")
    actor = get_node_by_name(session, Actor, data.actor, field="actor")
    _check_capacity(session, admission)
    run = Run(environment=environment, actor=actor, strategy=data.strategy,
              api_key_id=admission.key_id,
              executor=data.executor, max_experiments=data.max_experiments,
              min_gain=data.min_gain, max_trials=data.max_trials, noise=data.noise,
              seed=data.seed, ideal_objects=data.ideal_objects,
              pace_seconds=data.pace_seconds, heartbeat_at=utcnow())
    session.add(run)
    session.commit()
    return run


def launch_worker(database_url: str, run_id: int) -> int:
    """Start the worker process of a run; returns its pid."""
    env = {**os.environ, "AKG_DATABASE_URL": database_url}
    process = subprocess.Popen([sys.executable, "-m", "app.worker", str(run_id)], env=env,
                               stdin=subprocess.DEVNULL, start_new_session=True)
    return process.pid


#: Starts the worker process of a run (database URL, run id) and returns its pid:
#: :func:`launch_worker`, or a stand-in where no process may start (in-process tests).
Launcher = Callable[[str, int], int]


def start_run(*, session: Session, run: Run, launch: Launcher, database_url: str) -> RunRead:
    """Launch the worker of a created or resumed run and record where it runs; commits."""
    run.worker_pid = launch(database_url, run.id)
    run.worker_host = HOST
    session.commit()
    return run_read(run)


def worker_gone(row, stale_seconds: float = STALE_SECONDS) -> bool:
    """Whether the worker of ``row`` (a run or a plan execution: ``worker_pid``,
    ``worker_host``, ``heartbeat_at``) has stopped: its process is gone on this host, or,
    elsewhere, it has not beaten for ``stale_seconds``."""
    if row.worker_pid and row.worker_host == HOST:
        try:
            os.kill(row.worker_pid, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            return False
        # A zombie child of this process still answers kill(0); it has exited all the same.
        try:
            waited, _ = os.waitpid(row.worker_pid, os.WNOHANG)
            return waited == row.worker_pid
        except ChildProcessError:
            pass
    beat = row.heartbeat_at
    return beat is None or utcnow() - beat > timedelta(seconds=stale_seconds)


def mark_stale_runs(*, session: Session) -> int:
    """Mark active runs whose worker is gone as interrupted; returns how many."""
    count = 0
    for run in repo.active_runs(session):
        if worker_gone(run):
            run.status = "interrupted"
            run.error = "the worker stopped before the run finished; POST /runs/{id}/resume"
            count += 1
    session.commit()
    return count


def list_runs(*, session: Session, status: str | None, limit: int, offset: int
              ) -> Page[RunRead]:
    """Runs, newest first (workers that died marked interrupted first)."""
    mark_stale_runs(session=session)
    stmt = select(Run).order_by(Run.id.desc())
    if status is not None:
        stmt = stmt.where(Run.status == status)
    rows, total = page(session, stmt, limit=limit, offset=offset)
    items = []
    for run in rows:
        run.experiments_done = done_count(session, run.id)
        items.append(run_read(run))
    return Page(items=items, total=total, limit=limit, offset=offset)


def read_run(*, session: Session, run: Run) -> RunRead:
    """A run as it stands (marked interrupted first if its worker died)."""
    if run.status in repo.ACTIVE and worker_gone(run):
        mark_stale_runs(session=session)
        session.refresh(run)
    run.experiments_done = done_count(session, run.id)
    return run_read(run)


def cancel_run(*, session: Session, run: Run) -> RunRead:
    """Ask a run to stop: a running worker stops between steps; others stop now."""
    if run.status not in repo.ACTIVE + ("interrupted",):
        raise NodeInUse(f"Run {run.id} is {run.status}.", field="run_id")
    run.cancel_requested = True
    if run.status != "running":
        run.status = "cancelled"
    session.commit()
    return run_read(run)


def resume_run(*, session: Session, run: Run, admission: Admission) -> Run:
    """Queue an interrupted run again (its worker is started by :func:`start_run`); it
    counts against the key that resumed it."""
    if run.status != "interrupted":
        raise NodeInUse(f"Run {run.id} is {run.status}; only an interrupted run resumes.",
                        field="run_id")
    _check_capacity(session, admission)
    if admission.key_id is not None:
        run.api_key_id = admission.key_id
    run.status, run.error, run.heartbeat_at = "queued", None, utcnow()
    session.commit()
    return run
