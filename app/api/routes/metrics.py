"""Prometheus metrics of the service and the store (``GET /metrics``, :mod:`app.metrics`)."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response

from app.auth_gate import GatedRoute
from app.metrics import CONTENT_TYPE

router = APIRouter(route_class=GatedRoute, tags=["health"])


@router.get("/metrics", summary="Prometheus metrics: requests, experiments, outcomes, pools, "
            "runs, the Cypher projection's lag", response_class=Response,
            responses={200: {"content": {CONTENT_TYPE: {}},
                             "description": "Prometheus text exposition format"}})
def metrics(request: Request) -> Response:
    return Response(request.app.state.metrics.render(), media_type=CONTENT_TYPE)
