"""Route of the live event stream (Server-Sent Events), fed by the process's one poll of
the events table (:mod:`app.event_feed`)."""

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
from starlette.background import BackgroundTask

from app.auth_gate import GatedRoute
from app.auth import PrincipalDep, identity_of, still_valid
from app.event_feed import Row
from app.schemas.common import MAX_ID
from graph.repositories.events import KINDS

router = APIRouter(route_class=GatedRoute, tags=["events"])
Kind = Literal[KINDS]  # type: ignore[valid-type]
#: A send that a client has not taken for this long ends its stream (a reader that stopped
#: reading holds a connection and a buffer, nothing more).
SEND_TIMEOUT_SECONDS = 30.0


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
    responses={200: {"content": {"text/event-stream": {}}},
               429: {"description": "This client has AKG_MAX_EVENT_STREAMS_PER_CLIENT open"},
               503: {"description": "This process has AKG_MAX_EVENT_STREAMS open"}},
)
async def events(
    request: Request,
    principal: PrincipalDep,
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
    streams the same sequence; reconnect with ``Last-Event-ID`` to miss nothing. A stream
    opened with a key ends when the key is revoked (within AKG_KEY_CACHE_SECONDS)."""
    start = int(last_event_id) if last_event_id is not None else after
    feed = request.app.state.event_feed
    identity = identity_of(request, principal)
    settings = request.app.state.settings
    subscriber = await feed.open(identity, kind, max_streams=settings.max_event_streams,
                                 max_per_client=settings.max_event_streams_per_client)
    recheck = max(settings.key_cache_seconds, 1.0)

    def event(row: Row) -> ServerSentEvent:
        event_id, event_kind, payload, at = row
        return ServerSentEvent(json.dumps({**payload, "at": at}), event=event_kind,
                               id=str(event_id))

    async def stream() -> AsyncIterator[ServerSentEvent]:
        cursor, sent = start, 0
        checked = idle_since = time.monotonic()
        try:
            while cursor < subscriber.live_from:  # what it missed, from the database
                rows = await anyio.to_thread.run_sync(feed.backlog, cursor,
                                                      subscriber.live_from, kind)
                if not rows:
                    break
                for row in rows:
                    cursor = row[0]
                    yield event(row)
                    sent += 1
                    if limit is not None and sent >= limit:
                        return
                idle_since = time.monotonic()
            while not subscriber.overflowed:
                row = await subscriber.next(timeout=min(recheck, wait or recheck))
                now = time.monotonic()
                if principal.key_id is not None and now - checked >= recheck:
                    if not await still_valid(request):
                        return
                    checked = now
                if row is None:
                    if wait is not None and now - idle_since >= wait:
                        return
                    continue
                if row[0] <= cursor:
                    continue
                cursor, idle_since = row[0], now
                yield event(row)
                sent += 1
                if limit is not None and sent >= limit:
                    return
        finally:
            with anyio.CancelScope(shield=True):  # also when the client went away
                await feed.leave(subscriber)

    # The generator closes its place when it ends; the background task, if it never ran.
    return EventSourceResponse(stream(), ping=15, send_timeout=SEND_TIMEOUT_SECONDS,
                               background=BackgroundTask(feed.close, subscriber))
