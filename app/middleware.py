"""Request tagging as plain ASGI middleware (no per-request task or body copy).

Every request gets an id (the client's ``X-Request-ID`` if it is short and printable, else
a fresh one), kept in ``request.state.request_id`` for problem bodies and logs and echoed
in the response header. Bodies whose declared length is above the limit are refused with
413 before anything reads them.
"""

from __future__ import annotations

import uuid
from typing import Any

from starlette.requests import Request
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.errors import MAX_BODY_BYTES, REQUEST_ID_HEADER, problem

__all__ = ["RequestIdMiddleware"]

_HEADER = REQUEST_ID_HEADER.lower().encode()


def _header(scope: Scope, name: bytes) -> bytes | None:
    for key, value in scope["headers"]:
        if key == name:
            return value
    return None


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

        async def tagged(message: Message) -> None:
            if message["type"] == "http.response.start":
                message["headers"] = [*message.get("headers", ()), tag]
            await send(message)

        length = (_header(scope, b"content-length") or b"0").decode("latin-1")
        if not length.isdigit() or int(length) > MAX_BODY_BYTES:
            too_large = length.isdigit()
            response = problem(
                413 if too_large else 400,
                "Request too large" if too_large else "Bad request",
                f"Bodies are limited to {MAX_BODY_BYTES} bytes." if too_large
                else "Content-Length is not a number.",
                slug="too-large" if too_large else "bad-request",
                field="body", request=Request(scope))
            await response(scope, receive, tagged)
            return
        await self.app(scope, receive, tagged)
