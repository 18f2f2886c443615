"""How deep a JSON text nests, found without parsing it (so without recursion), and the
ASGI gate that refuses a JSON body nested deeper than ``MAX_JSON_DEPTH`` before anything
parses it: Python's ``json`` recurses once per level and fails with ``RecursionError``
(an answer of 500) near 1,000 levels, and the schemas would walk the rest."""

from __future__ import annotations

import re

import numpy as np
from starlette.requests import Request
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.bounds import MAX_JSON_DEPTH

__all__ = ["json_depth", "JsonDepthGate"]

#: A JSON string, escapes included (the loop unrolled: runs of plain characters at C speed).
_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_STEP = np.zeros(256, dtype=np.int8)
_STEP[[ord("["), ord("{")]] = 1
_STEP[[ord("]"), ord("}")]] = -1


def json_depth(raw: bytes) -> int:
    """The deepest nesting of lists and objects in ``raw`` (brackets inside strings do not
    count); for text that is not JSON, an upper bound its parser will refuse anyway.

    >>> json_depth(b'{"a": [1, [2]], "b": "[[["}'), json_depth(b'3'), json_depth(b'[][]')
    (3, 0, 1)
    """
    stripped = _STRING.sub(b"", raw)
    if not stripped:
        return 0
    steps = _STEP[np.frombuffer(stripped, dtype=np.uint8)]
    return int(max(np.cumsum(steps, dtype=np.int32).max(), 0))


def _is_json(scope: Scope) -> bool:
    for name, value in scope["headers"]:
        if name == b"content-type":
            media = value.split(b";", 1)[0].strip().lower()
            return media.endswith(b"json")  # application/json, +json, x-ndjson
    return False


class JsonDepthGate:
    """ASGI middleware: the body of a request that says it is JSON (or NDJSON) is read
    whole (the body limit outside bounds it), its depth checked, and handed on; deeper
    than ``MAX_JSON_DEPTH`` answers 422 naming the field ``body`` and the limit."""

    def __init__(self, app: ASGIApp, limit: int = MAX_JSON_DEPTH) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or not _is_json(scope):
            await self.app(scope, receive, send)
            return
        chunks, more = [], True
        while more:
            message = await receive()
            if message["type"] != "http.request":  # the client went away
                await self.app(scope, _replay([message], receive), send)
                return
            chunks.append(message.get("body", b""))
            more = message.get("more_body", False)
        body = b"".join(chunks)
        # Fewer opening brackets than the limit cannot nest deeper (most bodies): no scan.
        if (body.count(b"[") + body.count(b"{") > self.limit
                and json_depth(body) > self.limit):
            from app.errors import problem

            response = problem(
                422, "Invalid request", f"The JSON body nests lists and objects deeper than "
                f"{self.limit} levels (the limit).", slug="too-deep", field="body",
                request=Request(scope))
            await response(scope, receive, send)
            return
        await self.app(scope, _replay([{"type": "http.request", "body": body,
                                        "more_body": False}], receive), send)


def _replay(messages: list[Message], receive: Receive) -> Receive:
    pending = list(messages)

    async def replayed() -> Message:
        return pending.pop(0) if pending else await receive()
    return replayed
