"""Routes of the read-only Cypher endpoint."""

from __future__ import annotations

from fastapi import APIRouter, Request

from app.auth_gate import GatedRoute
from app.auth import needs
from app.schemas.cypher import CypherIn, CypherRead, ProjectionRead
from app.services import cypher as service

router = APIRouter(route_class=GatedRoute, prefix="/cypher", tags=["graph"])


@router.post("", summary="Answer a read-only Cypher query over the knowledge graph",
             openapi_extra=needs("read"),
             description="Answered from a projection of the store into embedded Ladybug, "
                         "opened read-only in a sandboxed query worker process; `as_of` "
                         "names the snapshot. Writes, file access, settings and unbounded "
                         "variable-length patterns answer 400; a query out of time, too "
                         "large (nesting, operators, parameters) or that ends its worker "
                         "answers 422; with every worker busy, 503 with Retry-After. "
                         "`EXPLAIN` / `PROFILE` return the plan.")
def query(data: CypherIn, request: Request) -> CypherRead:
    return CypherRead.model_validate(service.run_query(state=request.app.state, data=data))


@router.get("", summary="The projection: its snapshot, sizes and bounds")
def status(request: Request) -> ProjectionRead:
    return ProjectionRead.model_validate(service.projection_status(state=request.app.state))
