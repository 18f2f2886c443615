"""Routes of demonstrations: successful actions shown by a person, given as actions or as
a recorded stream that the perception pipeline segments."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Query, Request, status
from fastapi.exceptions import RequestValidationError

from app.auth_gate import GatedRoute
from app.deps import SessionDep
from app.limits import within_batch
from app.schemas.actions import ActionRead
from app.schemas.common import Name
from app.schemas.learning import DemonstrationBatch, DemonstrationIn
from app.services import learning as service
from app.services import streams

router = APIRouter(route_class=GatedRoute, prefix="/demonstrations", tags=["learning"])


@router.post("", status_code=status.HTTP_201_CREATED,
             summary="Record one demonstration or a batch (all or none) as successful actions")
def record(data: DemonstrationIn | DemonstrationBatch, session: SessionDep,
           request: Request) -> list[ActionRead]:
    items = data.items if isinstance(data, DemonstrationBatch) else [data]
    within_batch(request, len(items))
    return service.record_demonstrations(session=session, items=items)


_STREAM_BODY = {"requestBody": {"required": True, "content": {
    "application/x-ndjson": {"schema": {"type": "string"}},
    "text/csv": {"schema": {"type": "string"}}}}}


async def _text(request: Request) -> str:
    try:
        return (await request.body()).decode("utf-8")
    except UnicodeDecodeError:
        raise RequestValidationError([{"type": "encoding", "loc": ("body",),
                                       "msg": "the stream must be UTF-8 text"}]) from None


@router.post("/stream", status_code=status.HTTP_201_CREATED, openapi_extra=_STREAM_BODY,
             summary="Segment a recorded stream into actions and record them (or dry_run)")
def record_stream(text: Annotated[str, Depends(_text)], session: SessionDep,
                  environment: Annotated[Name, Query()], actor: Annotated[Name, Query()],
                  format: Annotated[Literal["jsonl", "csv"], Query()] = "jsonl",
                  dry_run: bool = False,
                  external_id: Annotated[Name | None, Query(
                      description="The stream's own id: one perceived action gets it, several "
                                  "get <id>#1, <id>#2 ...; sending the stream again is then "
                                  "refused (409 naming external_id), never counted twice.")] = None,
                  ) -> dict[str, Any]:
    """JSON lines or CSV (docs/streams.md); objects are named as in the environment,
    whose stored dimensions the perception pipeline uses."""
    return streams.segment_stream(session=session, environment=environment, actor=actor,
                                  text=text, fmt=format, dry_run=dry_run,
                                  external_id=external_id)
