"""Routes of background learning runs."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Query, Request, status

from app.auth_gate import GatedRoute
from app.auth import Principal, PrincipalDep
from app.deps import CurrentRun, Limit, Offset, SessionDep
from app.schemas.common import Page
from app.schemas.runs import RunIn, RunRead
from app.services import runs as service
from graph.models import Run

router = APIRouter(route_class=GatedRoute, prefix="/runs", tags=["runs"])


def _start(request: Request, session: SessionDep, run: Run) -> RunRead:
    state = request.app.state
    return service.start_run(session=session, run=run, launch=state.launch_worker,
                             database_url=state.settings.database_url)


def _admission(request: Request, principal: Principal) -> service.Admission:
    settings = request.app.state.settings
    return service.Admission(max_active=settings.max_active_runs,
                             per_key=settings.max_runs_per_key, key_id=principal.key_id)


_REFUSED = {429: {"description": "As many runs are active as AKG_MAX_ACTIVE_RUNS allows, "
                                 "or this key's AKG_MAX_RUNS_PER_KEY (problem+json with "
                                 "`active`, and `Retry-After`)."}}


@router.post("", status_code=status.HTTP_202_ACCEPTED, responses=_REFUSED,
             summary="Start the learning loop in a background worker process")
def create(data: RunIn, request: Request, session: SessionDep,
           principal: PrincipalDep) -> RunRead:
    return _start(request, session, service.create_run(
        session=session, data=data, admission=_admission(request, principal)))


RunStatus = Literal["queued", "running", "done", "cancelled", "interrupted", "failed"]


@router.get("", summary="Runs, newest first")
def list_runs(session: SessionDep, status: Annotated[RunStatus | None, Query()] = None,
              limit: Limit = 50, offset: Offset = 0) -> Page[RunRead]:
    return service.list_runs(session=session, status=status, limit=limit, offset=offset)


@router.get("/{run_id}", summary="Progress and result of a run")
def read(run: CurrentRun, session: SessionDep) -> RunRead:
    return service.read_run(session=session, run=run)


@router.post("/{run_id}/cancel")
def cancel(run: CurrentRun, session: SessionDep) -> RunRead:
    return service.cancel_run(session=session, run=run)


@router.post("/{run_id}/resume", status_code=status.HTTP_202_ACCEPTED, responses=_REFUSED,
             summary="Resume an interrupted run")
def resume(run: CurrentRun, request: Request, session: SessionDep,
           principal: PrincipalDep) -> RunRead:
    return _start(request, session, service.resume_run(
        session=session, run=run, admission=_admission(request, principal)))
