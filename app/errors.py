"""RFC 9457 problem responses: every error the service answers is ``application/problem+json``.

Each root of an exception tree is mapped once here. Bodies carry ``type``, ``title``,
``status``, ``detail``, ``field`` (the offending input, a dotted path such as
``properties.size`` or ``items.3.name``) and, for validation errors, ``errors``: one
entry per problem found. Unexpected errors are logged with the request id and answered
500 without internals.
"""

from __future__ import annotations

import logging
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import IntegrityError, OperationalError
from starlette.exceptions import HTTPException as StarletteHTTPException

from app.bounds import MAX_BODY_BYTES
from app.exceptions import AppError
from graph.db import SQLITE_BUSY_TIMEOUT_MS, TRANSACTION_ATTEMPTS, busy, retryable
from graph.errors import (
    ContradictsAttributes,
    DuplicateNode,
    GraphError,
    ImportRejected,
    InvalidQuery,
    InvalidReference,
    MissingBelief,
    NodeInUse,
    NodeNotFound,
    QueryBusy,
    QueryFailed,
    QueryTimeout,
    QueryTooLarge,
    UnsupportedQuery,
)
from learning.errors import EmptyPool, LearningError, UnknownAffordance

__all__ = [
    "problem",
    "app_error_problem",
    "operational_problem",
    "install_error_handlers",
    "PROBLEM_JSON",
    "REQUEST_ID_HEADER",
    "MAX_BODY_BYTES",
]

log = logging.getLogger("akg.errors")

PROBLEM_JSON = "application/problem+json"
REQUEST_ID_HEADER = "X-Request-ID"


_GRAPH_STATUS: dict[type[GraphError], tuple[int, str]] = {
    NodeNotFound: (404, "not-found"),
    DuplicateNode: (409, "duplicate"),
    NodeInUse: (409, "in-use"),
    MissingBelief: (409, "no-hypotheses"),
    ContradictsAttributes: (422, "value-contradicts-attributes"),
    InvalidReference: (422, "invalid-reference"),
    InvalidQuery: (400, "invalid-query"),
    QueryTimeout: (422, "query-timeout"),
    QueryTooLarge: (422, "query-too-large"),
    QueryFailed: (422, "query-failed"),
    QueryBusy: (503, "query-workers-busy"),
    UnsupportedQuery: (422, "unsupported-cypher"),
    ImportRejected: (422, "import-rejected"),
}
_HTTP_SLUGS = {400: "bad-request", 404: "not-found", 405: "method-not-allowed",
               413: "too-large", 415: "unsupported-media-type"}


def problem(
    status: int,
    title: str,
    detail: str,
    *,
    slug: str,
    field: str | None = None,
    request: Request | None = None,
    headers: dict[str, str] | None = None,
    **extra: Any,
) -> JSONResponse:
    """A problem+json response; ``slug`` names the problem type (``urn:akg:problem:<slug>``)."""
    body: dict[str, Any] = {
        "type": f"urn:akg:problem:{slug}",
        "title": title,
        "status": status,
        "detail": detail,
    }
    if field is not None:
        body["field"] = field
    if request is not None:
        body["instance"] = request.url.path
        request_id = getattr(request.state, "request_id", None)
        if request_id:
            body["request_id"] = request_id
    body.update(extra)
    return JSONResponse(body, status_code=status, media_type=PROBLEM_JSON, headers=headers)


def _field_of(loc: tuple[Any, ...]) -> str:
    parts = list(loc)
    if parts and parts[0] in ("body", "query", "path", "header", "cookie"):
        parts = parts[1:]
    return ".".join(str(p) for p in parts) or "body"


def _on_validation(request: Request, exc: RequestValidationError) -> JSONResponse:
    errors = [
        {"field": "body" if e.get("type") == "json_invalid" else _field_of(tuple(e.get("loc", ()))),
         "location": (e.get("loc") or ["body"])[0],
         "message": e.get("msg", ""), "type": e.get("type", "")}
        for e in exc.errors()
    ]
    first = errors[0] if errors else {"field": "body", "message": "invalid request"}
    detail = f"{first['field']}: {first['message']}"
    if len(errors) > 1:
        detail += f" (and {len(errors) - 1} more)"
    return problem(422, "Invalid request", detail, slug="validation", field=first["field"],
                   request=request, errors=errors)


def _on_graph_error(request: Request, exc: GraphError) -> JSONResponse:
    status, slug = next(
        (pair for cls, pair in _GRAPH_STATUS.items() if isinstance(exc, cls)), (400, "graph")
    )
    retry = exc.extra.get("retry_after")
    headers = {"Retry-After": str(retry)} if retry is not None else None
    return problem(status, exc.title, exc.detail, slug=slug, field=exc.field, request=request,
                   headers=headers, **exc.extra)


def app_error_problem(request: Request, exc: AppError) -> JSONResponse:
    return problem(exc.status, exc.title, exc.detail, slug=exc.slug, field=exc.field,
                   request=request, headers=exc.headers, **exc.extra)


def _on_learning_error(request: Request, exc: LearningError) -> JSONResponse:
    if isinstance(exc, EmptyPool):
        status, slug, title = 409, "empty-pool", "Every hypothesis ruled out"
    elif isinstance(exc, UnknownAffordance):
        status, slug, title = 404, "not-found", "Not found"
    else:
        status, slug, title = 422, "invalid-learning-input", "Invalid learning input"
    return problem(status, title, exc.detail, slug=slug, field=exc.field, request=request)


def _on_http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    detail = exc.detail if isinstance(exc.detail, str) else "Request failed."
    if exc.status_code == 404 and detail == "Not Found":
        detail = f"No route {request.method} {request.url.path}."
    return problem(exc.status_code, _HTTP_SLUGS.get(exc.status_code, "http").replace("-", " ").capitalize(),
                   detail, slug=_HTTP_SLUGS.get(exc.status_code, "http"), request=request,
                   headers=getattr(exc, "headers", None))


def _on_integrity(request: Request, exc: IntegrityError) -> JSONResponse:
    # Services check uniqueness and references first; this answers the race where a
    # concurrent request wrote the same thing between our check and our commit.
    log.warning("integrity conflict request_id=%s: %s", getattr(request.state, "request_id", "-"),
                exc.orig)
    return problem(409, "Conflict", "The change conflicts with data written concurrently; retry.",
                   slug="conflict", request=request)


def operational_problem(request: Request, exc: OperationalError) -> JSONResponse:
    why = retryable(exc)
    if why is not None:  # still aborted after graph.db.retrying ran it again
        log.warning("transaction aborted by a %s, %d times: %s", why, TRANSACTION_ATTEMPTS,
                    exc.orig)
        return problem(503, "Concurrent writes", f"The change was aborted by a {why} with "
                       f"concurrent writers {TRANSACTION_ATTEMPTS} times; nothing was "
                       "written. Retry.", slug="contention", request=request,
                       headers={"Retry-After": "1"})
    if busy(exc):  # SQLite: other writers held the store for the whole busy timeout
        log.warning("SQLite busy for %d ms: %s", SQLITE_BUSY_TIMEOUT_MS, exc.orig)
        return problem(503, "Concurrent writes", f"Other writers held the store (SQLite) for "
                       f"the whole {SQLITE_BUSY_TIMEOUT_MS // 1000} s busy timeout; nothing "
                       "was written. Retry; with several robots writing at once, use "
                       "PostgreSQL (README: Deploying on a lab server).", slug="contention",
                       request=request, headers={"Retry-After": "1"})
    log.error("database unavailable request_id=%s: %s", getattr(request.state, "request_id", "-"),
              exc.orig)
    return problem(503, "Database unavailable", "The database could not be reached; retry later.",
                   slug="unavailable", request=request, headers={"Retry-After": "1"})


def _on_unexpected(request: Request, exc: Exception) -> JSONResponse:
    request_id = getattr(request.state, "request_id", "-")
    log.exception("unexpected error request_id=%s", request_id)
    return problem(500, "Internal error", f"An unexpected error occurred (request id {request_id}).",
                   slug="internal", request=request)


def install_error_handlers(app: FastAPI) -> None:
    """Map each exception root to its problem response (request ids: :mod:`app.middleware`)."""
    app.add_exception_handler(RequestValidationError, _on_validation)  # type: ignore[arg-type]
    app.add_exception_handler(GraphError, _on_graph_error)  # type: ignore[arg-type]
    app.add_exception_handler(AppError, app_error_problem)  # type: ignore[arg-type]
    app.add_exception_handler(LearningError, _on_learning_error)  # type: ignore[arg-type]
    app.add_exception_handler(StarletteHTTPException, _on_http)  # type: ignore[arg-type]
    app.add_exception_handler(IntegrityError, _on_integrity)  # type: ignore[arg-type]
    app.add_exception_handler(OperationalError, operational_problem)  # type: ignore[arg-type]
    app.add_exception_handler(Exception, _on_unexpected)
