"""Routes of export and import."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter, Query, Request, status
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import WriteSessionDep
from app.services import interchange as service

router = APIRouter(route_class=GatedRoute, tags=["graph"])


@router.get("/export", summary="The knowledge graph as akg JSON, GraphML, Neo4j CSV or Cypher",
            response_class=StreamingResponse,
            responses={200: {"content": {t: {} for t in set(service.MEDIA_TYPES.values())}}},
            description="`json`: every table of the store, restorable with `POST /import`. "
                        "`graphml` (networkx), `neo4j-csv` (a zip for `neo4j-admin database "
                        "import full`, with its command in `import.sh`) and `cypher` (CREATE "
                        "statements; `dialect=ladybug` adds the table definitions) are the "
                        "graph the Cypher endpoint answers from. Streamed.")
def export(request: Request,
           format: Literal["json", "graphml", "neo4j-csv", "cypher"] = Query("json"),
           dialect: Literal["neo4j", "ladybug"] = Query(
               "neo4j", description="cypher only: the target database.")) -> StreamingResponse:
    chunks = service.export_chunks(state=request.app.state, kind=format, dialect=dialect)
    filename = service.FILENAMES[format]
    return StreamingResponse(chunks, media_type=service.MEDIA_TYPES[format],
                             headers={"Content-Disposition": f'attachment; filename="{filename}"'})


@router.post("/import", status_code=status.HTTP_201_CREATED,
             summary="Restore an akg JSON export into an empty store",
             description="The store must be migrated and hold no rows (409 otherwise); the "
                         "export must be of the same schema revision (422). Bodies are "
                         "limited to 16 MiB: `akg import FILE` has no limit.",
             openapi_extra=needs("admin", requestBody={"required": True, "content": {
                 "application/json": {"schema": {"type": "object"}}}}))
async def import_(request: Request, session: WriteSessionDep) -> dict[str, int]:
    body = await request.body()
    return await run_in_threadpool(service.restore, session=session,
                                   source=body.decode("utf-8", "replace"))
