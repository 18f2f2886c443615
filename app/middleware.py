"""Request tagging, the access log and metrics, and the body limit as plain ASGI
middleware (no per-request task or body copy).

Every request gets an id (the client's ``X-Request-ID`` if it is short and printable, else
a fresh one), kept in ``request.state.request_id`` for problem bodies and in
:data:`app.logs.REQUEST_ID` for every log line written while it is answered, and echoed
in the response header. When it has been answered, one access line is logged and the
app's metrics (:mod:`app.metrics`) count it by route template and status. Bodies whose declared length is above the limit are refused with
413 before anything reads them; bodies without a length (``Transfer-Encoding: chunked``)
are counted while they are read and refused with 413 as soon as they pass the limit, so
no more than the limit is ever held.
"""

from __future__ import annotations

import time
import uuid
from typing import Any

from starlette.requests import Request
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.errors import MAX_BODY_BYTES, REQUEST_ID_HEADER, problem
from app.logs import ACCESS, REQUEST_ID

__all__ = ["RequestIdMiddleware"]

_HEADER = REQUEST_ID_HEADER.lower().encode()


class _BodyTooLarge(Exception):
    """Raised to the app by ``receive`` once the body passes the limit; the middleware answers."""


def _header(scope: Scope, name: bytes) -> bytes | None:
    for key, value in scope["headers"]:
        if key == name:
            return value
    return None


def _body_limit(scope: Scope) -> int:
    """The app's ``max_body_bytes`` (its settings), else the default."""
    settings = getattr(getattr(scope.get("app"), "state", None), "settings", None)
    return getattr(settings, "max_body_bytes", MAX_BODY_BYTES)


def _too_large(scope: Scope):
    return problem(413, "Request too large",
                   f"Bodies are limited to {_body_limit(scope)} bytes (AKG_MAX_BODY_BYTES).",
                   slug="too-large", field="body", request=Request(scope))


class RequestIdMiddleware:
    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        incoming = (_header(scope, _HEADER) or b"").decode("latin-1")
        request_id = (incoming if 0 < len(incoming) <= 64 and incoming.isprintable()
                      else uuid.uuid4().hex)
        state: dict[str, Any] = scope.setdefault("state", {})
        state["request_id"] = request_id
        tag = (_HEADER, request_id.encode("latin-1"))
        token = REQUEST_ID.set(request_id)
        started = time.perf_counter()
        answered = {"status": 500}

        async def tagged(message: Message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = [*message.get("headers", ()), tag]
                answered["status"] = message["status"]
            await send(message)

        try:
            await self._answer(scope, receive, tagged)
        finally:
            _record(scope, answered["status"], time.perf_counter() - started)
            REQUEST_ID.reset(token)

    async def _answer(self, scope: Scope, receive: Receive, tagged: Send) -> None:
        limit = _body_limit(scope)
        length = (_header(scope, b"content-length") or b"0").decode("latin-1")
        if not length.isdigit() or int(length) > limit:
            if length.isdigit():
                response = _too_large(scope)
            else:
                response = problem(400, "Bad request", "Content-Length is not a number.",
                                   slug="bad-request", field="body", request=Request(scope))
            await response(scope, receive, tagged)
            return

        received, refused, started = 0, False, False

        async def limited() -> Message:
            # A declared length was checked above; a chunked body is counted as it arrives.
            nonlocal received, refused
            if refused:
                raise _BodyTooLarge
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    refused = True
                    raise _BodyTooLarge
            return message

        async def answer(message: Message) -> None:
            nonlocal started
            if refused and not started:
                return  # the app's reaction to the refused body; the 413 below replaces it
            started = started or message["type"] == "http.response.start"
            await tagged(message)

        try:
            await self.app(scope, limited, answer)
        except Exception:
            if not refused:
                raise
        if refused and not started:
            await _too_large(scope)(scope, receive, tagged)


def _record(scope: Scope, status: int, seconds: float) -> None:
    """The access line and the metrics of one answered request."""
    route = getattr(scope.get("route"), "path", None) or "unmatched"
    app = scope.get("app")
    metrics = getattr(getattr(app, "state", None), "metrics", None)
    if metrics is not None:
        metrics.observe(scope["method"], route, status, seconds)
    ACCESS.info("%s %s %d %.1f ms", scope["method"], scope["path"], status, seconds * 1000,
                extra={"method": scope["method"], "path": scope["path"], "route": route,
                       "status": status, "duration_ms": round(seconds * 1000, 3)})
