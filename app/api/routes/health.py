"""Liveness (``/health``) and readiness (``/ready``)."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse

from app.auth_gate import GatedRoute
from app.auth import needs
from app.errors import problem
from app.services.health import check_readiness

router = APIRouter(route_class=GatedRoute, tags=["health"])


@router.get("/health", summary="The process is up", openapi_extra=needs("public"))
def health() -> dict[str, str]:
    return {"status": "ok"}


@router.get(
    "/ready", openapi_extra=needs("public"),
    summary="The database is reachable and its schema is at the migrations' head",
    responses={503: {"description": "Not ready", "content": {"application/problem+json": {}}}},
)
def ready(request: Request) -> JSONResponse:
    state = check_readiness(engine=request.app.state.engine)
    if not state.ready:
        return problem(503, "Not ready", state.detail, slug="not-ready", request=request,
                       database=state.database, current=state.current, head=state.head)
    return JSONResponse({"status": "ready", "database": state.database, "revision": state.current})
