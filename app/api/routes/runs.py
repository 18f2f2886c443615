"""Routes of background learning runs."""

from __future__ import annotations

from fastapi import APIRouter, Request, status

from app.deps import PathId, SessionDep
from app.schemas.runs import RunIn, RunRead
from app.services import runs as service

router = APIRouter(prefix="/runs", tags=["runs"])


def _start(request: Request, session, run) -> RunRead:
    launch = request.app.state.launch_worker
    run.worker_pid = launch(request.app.state.settings.database_url, run.id)
    run.worker_host = service.HOST
    session.commit()
    return service.run_read(run)


def _max_active(request: Request) -> int:
    return request.app.state.settings.max_active_runs


_REFUSED = {429: {"description": "As many runs are active as AKG_MAX_ACTIVE_RUNS allows "
                                 "(problem+json with `active`, and `Retry-After`)."}}


@router.post("", status_code=status.HTTP_202_ACCEPTED, responses=_REFUSED,
             summary="Start the learning loop in a background worker process")
def create(data: RunIn, request: Request, session: SessionDep) -> RunRead:
    return _start(request, session, service.create_run(session=session, data=data,
                                                       max_active=_max_active(request)))


@router.get("/{run_id}", summary="Progress and result of a run")
def read(run_id: PathId, session: SessionDep) -> RunRead:
    return service.read_run(session=session, run_id=run_id)


@router.post("/{run_id}/cancel")
def cancel(run_id: PathId, session: SessionDep) -> RunRead:
    return service.cancel_run(session=session, run_id=run_id)


@router.post("/{run_id}/resume", status_code=status.HTTP_202_ACCEPTED, responses=_REFUSED,
             summary="Resume an interrupted run")
def resume(run_id: PathId, request: Request, session: SessionDep) -> RunRead:
    return _start(request, session, service.resume_run(session=session, run_id=run_id,
                                                       max_active=_max_active(request)))
