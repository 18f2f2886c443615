"""The route class of every API route: the caller is admitted (:func:`app.auth.admit`:
who it is, its rate limit, the route's scope) after routing but **before the body is read
or parsed**, then a JSON body is checked for depth. An anonymous caller on a route that
needs a key gets 401 whatever its body holds; an unknown key 401 from the key cache (a
flood of them counted by address); a caller over its limit 429. Bodies of callers without
a key, on the routes open to them, are capped at ``max_anonymous_body_bytes``.

Why a route class and not ASGI middleware: the scope a request needs is its route's, known
once it is routed, and FastAPI routes included routers through classes that are not its
public API; ``route_class`` is. A flood from a known key over its limit is refused before
routing all the same (:class:`app.auth.RateLimitGate`)."""

from __future__ import annotations

from collections.abc import Callable, Coroutine
from typing import Any

from fastapi.routing import APIRoute
from starlette.requests import Request
from starlette.responses import Response

from app.auth import SCOPE_EXTENSION, admit, default_scope
from app.bounds import MAX_JSON_DEPTH
from app.exceptions import BodyTooDeep, BodyTooLarge
from app.json_depth import json_depth

__all__ = ["GatedRoute"]

_BODY_METHODS = frozenset({"POST", "PUT", "PATCH"})


class GatedRoute(APIRoute):
    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()
        declared = (self.openapi_extra or {}).get(SCOPE_EXTENSION)

        async def gated(request: Request) -> Response:
            principal = await admit(request, declared or default_scope(request.method))
            request.state.principal = principal
            if request.method in _BODY_METHODS:
                await _checked_body(request, anonymous=principal.key_id is None)
            return await handler(request)
        return gated


async def _checked_body(request: Request, *, anonymous: bool) -> None:
    """Read the body (within the anonymous cap for a caller without a key) and refuse a
    JSON one nested deeper than ``MAX_JSON_DEPTH``; the route reads it again from memory."""
    limit = request.app.state.settings.max_anonymous_body_bytes if anonymous else None
    if limit is not None:
        declared = request.headers.get("content-length", "")
        if declared.isdigit() and int(declared) > limit:
            raise _too_large(limit)
        chunks, size = [], 0
        async for chunk in request.stream():
            size += len(chunk)
            if size > limit:
                raise _too_large(limit)
            chunks.append(chunk)
        request._body = b"".join(chunks)  # Starlette's cache of the body, read once
    media = request.headers.get("content-type", "").split(";", 1)[0].strip().lower()
    if media.endswith("json"):  # application/json, +json, x-ndjson
        body = await request.body()
        # Fewer opening brackets than the limit cannot nest deeper (most bodies): no scan.
        if (body.count(b"[") + body.count(b"{") > MAX_JSON_DEPTH
                and json_depth(body) > MAX_JSON_DEPTH):
            raise BodyTooDeep(f"The JSON body nests lists and objects deeper than "
                              f"{MAX_JSON_DEPTH} levels (the limit).")


def _too_large(limit: int) -> BodyTooLarge:
    return BodyTooLarge(f"Bodies sent without a key are limited to {limit} bytes "
                        "(AKG_MAX_ANONYMOUS_BODY_BYTES).")
