"""Routes of experiments: select, claim under a lease, next, outcome, snapshots."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Header, Query, Request, Response, status

from starlette.exceptions import HTTPException as StarletteHTTPException

from app.auth_gate import GatedRoute
from app.auth import PrincipalDep, needs
from app.deps import CurrentExperiment, Limit, Offset, SessionDep
from app.schemas.common import Id, Name, Page
from app.schemas.experiments import (
    ClaimIn,
    ClaimNextIn,
    ExperimentRead,
    OutcomeIn,
    OutcomeRead,
    SelectIn,
)
from app.services import experiments as service
from graph.db import retrying

router = APIRouter(route_class=GatedRoute, prefix="/experiments", tags=["experiments"])
IdempotencyKey = Annotated[str | None, Header(alias="Idempotency-Key", min_length=1,
                                              max_length=128, pattern=r"^[\x21-\x7e]+$")]


@router.get("", summary="Experiments, newest first, with their outcome once recorded")
def list_experiments(
    session: SessionDep,
    status: Annotated[Literal["proposed", "claimed", "done", "cancelled"] | None,
                      Query()] = None,
    environment: Annotated[Name | None, Query()] = None,
    run_id: Annotated[Id | None, Query()] = None,
    limit: Limit = 50, offset: Offset = 0,
) -> Page[ExperimentRead]:
    return service.list_experiments(session=session, status=status, environment=environment,
                                    run_id=run_id, limit=limit, offset=offset)


@router.post("/select", status_code=status.HTTP_201_CREATED,
             summary="Rank candidate experiments and store the top k as proposed")
def select(data: SelectIn, session: SessionDep) -> list[ExperimentRead]:
    return service.select_experiments(session=session, data=data)


@router.post("/next", summary="Claim the open experiment of largest gain (204 when none)",
             response_model=ExperimentRead,
             responses={204: {"description": "No open experiment"}},
             openapi_extra=needs("robot"))
def claim_next(data: ClaimNextIn, session: SessionDep, principal: PrincipalDep,
               request: Request, idempotency_key: IdempotencyKey = None) -> Response:
    """With an ``Idempotency-Key``, a retried request gets the same claim."""
    principal.ensure_acts_as(data.actor)
    idempotency_key = principal.idempotency_key(idempotency_key)
    code, body = retrying(session, lambda: service.claim_next(
        session=session, data=data, key=idempotency_key, leases=_leases(request)))
    if body is None:
        return Response(status_code=status.HTTP_204_NO_CONTENT)
    return Response(body, status_code=code, media_type="application/json")


@router.get("/next", include_in_schema=False)
def claim_next_by_get() -> None:
    # An earlier release claimed on GET; a GET must not write, so say where claiming went.
    raise StarletteHTTPException(
        status.HTTP_405_METHOD_NOT_ALLOWED,
        "Claiming the next experiment is POST /experiments/next with a JSON body "
        '{"actor": ..., "ttl_seconds": ...} and an optional Idempotency-Key header.',
        headers={"Allow": "POST"})


@router.get("/{experiment_id}")
def read(experiment: CurrentExperiment) -> ExperimentRead:
    return service.experiment_read(experiment)


@router.post("/{experiment_id}/claim", summary="Take an experiment under a lease",
             openapi_extra=needs("robot"))
def claim(experiment: CurrentExperiment, data: ClaimIn, session: SessionDep,
          principal: PrincipalDep, request: Request) -> ExperimentRead:
    principal.ensure_acts_as(data.actor)
    return retrying(session, lambda: service.claim(
        session=session, experiment=experiment, actor=data.actor, ttl=data.ttl_seconds,
        leases=_leases(request)))


def _leases(request: Request) -> service.Leases:
    settings = request.app.state.settings
    return service.Leases(settings.max_claims_per_actor, settings.max_lease_seconds)


@router.post("/{experiment_id}/outcome", response_model=OutcomeRead,
             summary="Record the outcome: action, posterior update and history in one transaction",
             openapi_extra=needs("robot"))
def outcome(experiment: CurrentExperiment, data: OutcomeIn, session: SessionDep,
            principal: PrincipalDep, idempotency_key: IdempotencyKey = None) -> Response:
    """A robot key posts only as its own actor, for experiments that actor claimed. An
    ``Idempotency-Key`` is the caller's own: another key's use of the same string is
    another request."""
    principal.ensure_acts_as(data.actor)
    idempotency_key = principal.idempotency_key(idempotency_key)
    code, body = retrying(session, lambda: service.record_outcome(
        session=session, experiment=experiment, data=data, key=idempotency_key))
    return Response(body, status_code=code, media_type="application/json")


@router.get("/{experiment_id}/snapshots", summary="Kinds of snapshot an experiment has")
def snapshots(experiment: CurrentExperiment, session: SessionDep) -> dict[str, list[str]]:
    return {"snapshots": service.snapshot_kinds(session=session, experiment=experiment)}


@router.get("/{experiment_id}/snapshots/{kind}", summary="A picture of the scene (PNG)",
            response_class=Response,
            responses={200: {"content": {"image/png": {}}, "description": "PNG picture"}})
def snapshot(experiment: CurrentExperiment, kind: Literal["before", "after"],
             session: SessionDep) -> Response:
    return Response(service.snapshot_png(session=session, experiment=experiment, kind=kind),
                    media_type="image/png")
