"""Routes of ground-truth labels and evaluations."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from app.auth_gate import GatedRoute
from app.auth import needs
from app.deps import ReadSessionDep, SessionDep
from app.schemas.common import Name
from app.schemas.evaluation import EvaluateIn, EvaluateRead, GroundTruthIn, LabelRead
from app.services import evaluation as service

router = APIRouter(route_class=GatedRoute, tags=["evaluation"])


@router.put("/ground-truth", summary="Insert or replace labels of an environment's objects")
def store(data: GroundTruthIn, session: SessionDep) -> dict[str, int]:
    return {"written": service.store_labels(session=session, data=data)}


@router.get("/ground-truth")
def list_labels(environment: Annotated[Name, Query()], session: SessionDep) -> list[LabelRead]:
    return service.list_labels(session=session, environment=environment)


@router.post("/evaluations", summary="Accuracy of predictions against ground-truth labels",
             openapi_extra=needs("read"))
def evaluate(data: EvaluateIn, session: ReadSessionDep) -> EvaluateRead:
    return service.evaluate(session=session, data=data)
