"""Route of predictions."""

from __future__ import annotations

from fastapi import APIRouter, Response

from app.deps import ReadSessionDep
from app.schemas.predictions import PredictIn, PredictRead
from app.services import predictions as service

router = APIRouter(tags=["learning"])


@router.post("/predictions", summary="Certainty, label and explanation per object and pair",
             response_model=PredictRead)
def predict(data: PredictIn, session: ReadSessionDep) -> Response:
    return Response(service.predict_json(session=session, data=data),
                    media_type="application/json")
