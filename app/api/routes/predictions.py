"""Route of predictions."""

from __future__ import annotations

from fastapi import APIRouter

from app.deps import ReadSessionDep
from app.schemas.predictions import PredictIn, PredictRead
from app.services import predictions as service

router = APIRouter(tags=["learning"])


@router.post("/predictions", summary="Certainty, label and explanation per object and pair")
def predict(data: PredictIn, session: ReadSessionDep) -> PredictRead:
    return service.predict(session=session, data=data)
