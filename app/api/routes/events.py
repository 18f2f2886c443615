"""Route of the live event stream (Server-Sent Events)."""

from __future__ import annotations

import json
import time
from collections.abc import AsyncIterator
from typing import Annotated, Literal

import anyio
from fastapi import APIRouter, Header, Query, Request
from pydantic import AfterValidator
from pydantic_core import PydanticCustomError
from sse_starlette.sse import EventSourceResponse, ServerSentEvent

from app.schemas.common import MAX_ID
from graph.repositories.events import KINDS, events_after

router = APIRouter(tags=["events"])
Kind = Literal[KINDS]  # type: ignore[valid-type]
POLL_SECONDS = 0.5


def _event_id(value: str | None) -> str | None:
    # Checked before the stream starts: a larger id overflows the backends' integer columns
    # and would abort a stream already answered 200.
    if value is not None and int(value) > MAX_ID:
        raise PydanticCustomError("less_than_equal", "Input should be less than or equal to "
                                  "{le}", {"le": MAX_ID})
    return value


@router.get(
    "/events",
    summary="Server-Sent Events: experiments proposed / claimed / outcome, pools changed, runs",
    response_class=EventSourceResponse,
    responses={200: {"content": {"text/event-stream": {}}}},
)
async def events(
    request: Request,
    after: Annotated[int, Query(ge=0, le=MAX_ID, description="Send events after this id.")] = 0,
    kind: Annotated[list[Kind], Query(description="Only these kinds (repeatable).")] = [],  # noqa: B006
    limit: Annotated[int | None, Query(ge=1, le=100_000,
                                       description="Close after this many events.")] = None,
    wait: Annotated[float | None, Query(gt=0, le=3600,
                                        description="Close after this many idle seconds.")] = None,
    last_event_id: Annotated[str | None, Header(alias="Last-Event-ID", max_length=20,
                                                pattern=r"^[0-9]+$",
                                                description="Resume after this event id "
                                                f"(at most {MAX_ID})."),
                             AfterValidator(_event_id)] = None,
) -> EventSourceResponse:
    """Events are rows written with the changes they report, so every server process
    streams the same sequence; reconnect with ``Last-Event-ID`` to miss nothing."""
    start = int(last_event_id) if last_event_id is not None else after
    sessions = request.app.state.sessionmaker

    def fetch(cursor: int):
        with sessions() as session:
            return [(e.id, e.kind, e.payload, e.at.isoformat())
                    for e in events_after(session, cursor, kinds=kind)]

    async def stream() -> AsyncIterator[ServerSentEvent]:
        cursor, sent, idle_since = start, 0, time.monotonic()
        while not await request.is_disconnected():
            rows = await anyio.to_thread.run_sync(fetch, cursor)
            for event_id, event_kind, payload, at in rows:
                cursor = event_id
                yield ServerSentEvent(json.dumps({**payload, "at": at}), event=event_kind,
                                      id=str(event_id))
                sent += 1
                if limit is not None and sent >= limit:
                    return
            if rows:
                idle_since = time.monotonic()
            elif wait is not None and time.monotonic() - idle_since >= wait:
                return
            await anyio.sleep(POLL_SECONDS)

    return EventSourceResponse(stream(), ping=15)
