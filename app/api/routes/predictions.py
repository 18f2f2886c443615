"""Route of predictions."""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, Request, Response
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError
from sqlalchemy.exc import DBAPIError
from starlette.concurrency import run_in_threadpool

from app.auth_gate import GatedRoute
from app.auth import needs
from app.openapi import request_body
from app.schemas.predictions import PredictIn, PredictRead
from app.services import predictions as service

router = APIRouter(route_class=GatedRoute, tags=["learning"])


def _compute(request: Request, body: bytes, digest: bytes) -> bytes:
    with request.app.state.sessionmaker() as session:
        try:
            return service.compute_answer(
                session=session, body=body, digest=digest,
                max_objects=request.app.state.settings.max_batch_items,
                max_ranked_pairs=request.app.state.settings.max_ranked_pairs)
        except ValidationError as error:
            raise RequestValidationError(
                [{**e, "loc": ("body", *e["loc"])} for e in error.errors(include_url=False)]
            ) from None


#: Answers being computed, by (body digest, state the request saw): concurrent requests
#: for one question after one change wait for one computation instead of each making it
#: (after an outcome, every reader's next request misses the cache at once).
_FLIGHTS: dict[tuple, asyncio.Future] = {}


@router.post("/predictions", summary="Certainty, label and explanation per object and pair",
             response_model=PredictRead, openapi_extra=needs("read", **request_body(PredictIn)))
async def predict(request: Request) -> Response:
    # Dashboards and robots ask the same question again and again. The body is read raw
    # and a repeated one is answered from the cache after one small indexed query, run
    # here on the event loop (they cost less than a hop to the thread pool); anything else
    # is validated against PredictIn and computed in the thread pool, once per question
    # and state however many ask at the same time.
    body = await request.body()
    digest = service.body_digest(body)
    answer, seen = _check_cache(request.app.state, digest)
    if answer is None:
        answer = await _computed(request, body, digest, (digest, seen))
    return Response(answer, media_type="application/json")


def _check_cache(state, digest: bytes) -> tuple[bytes | None, tuple | None]:
    """The cache check, on the event loop. SQLite: a connection from the pool (a local
    file, nothing to ping). PostgreSQL: one connection kept per process in autocommit (no
    transaction left open, each query sees what is committed), so a hit costs one round
    trip, not a pool checkout with its liveness ping as well; if it breaks, the request
    is computed instead and the next one opens a new connection."""
    engine = state.engine
    if engine.dialect.name == "sqlite":
        with engine.connect() as connection:
            return service.cached_answer(db=connection, digest=digest)
    connection = getattr(state, "cache_connection", None)
    if connection is None or connection.closed or connection.invalidated:
        connection = engine.connect().execution_options(isolation_level="AUTOCOMMIT")
        state.cache_connection = connection
    try:
        return service.cached_answer(db=connection, digest=digest)
    except DBAPIError:
        connection.invalidate()
        state.cache_connection = None
        return None, None


async def _computed(request: Request, body: bytes, digest: bytes, key: tuple) -> bytes:
    flight = _FLIGHTS.get(key)
    if flight is not None:
        # The computation started after this request read the state, so it answers
        # for that state or a newer one.
        return await asyncio.shield(flight)
    flight = asyncio.get_running_loop().create_future()
    _FLIGHTS[key] = flight
    try:
        answer = await run_in_threadpool(_compute, request, body, digest)
    except Exception as error:
        flight.set_exception(error)
        flight.exception()  # retrieved here: no warning when nobody else waited
        raise
    except BaseException:
        flight.cancel()
        raise
    else:
        flight.set_result(answer)
        return answer
    finally:
        del _FLIGHTS[key]
