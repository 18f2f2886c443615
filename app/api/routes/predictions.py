"""Route of predictions."""

from __future__ import annotations

from fastapi import APIRouter, Request, Response
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError
from starlette.concurrency import run_in_threadpool

from app.openapi import request_body
from app.schemas.predictions import PredictIn, PredictRead
from app.services import predictions as service

router = APIRouter(tags=["learning"])


def _compute(request: Request, body: bytes, digest: bytes) -> bytes:
    with request.app.state.sessionmaker() as session:
        try:
            return service.compute_answer(session=session, body=body, digest=digest)
        except ValidationError as error:
            raise RequestValidationError(
                [{**e, "loc": ("body", *e["loc"])} for e in error.errors(include_url=False)]
            ) from None


@router.post("/predictions", summary="Certainty, label and explanation per object and pair",
             response_model=PredictRead, openapi_extra=request_body(PredictIn))
async def predict(request: Request) -> Response:
    # Dashboards and robots ask the same question again and again. The body is read raw
    # and a repeated one is answered from the cache after three small indexed reads, run
    # here on the event loop (they cost less than a hop to the thread pool); anything else
    # is validated against PredictIn and computed in the thread pool.
    body = await request.body()
    digest = service.body_digest(body)
    with request.app.state.engine.connect() as connection:
        answer = service.cached_answer(db=connection, digest=digest)
    if answer is None:
        answer = await run_in_threadpool(_compute, request, body, digest)
    return Response(answer, media_type="application/json")
