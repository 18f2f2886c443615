"""Route of demonstrations: successful actions shown by a person."""

from __future__ import annotations

from fastapi import APIRouter, status

from app.deps import SessionDep
from app.schemas.actions import ActionRead
from app.schemas.learning import DemonstrationBatch, DemonstrationIn
from app.services import learning as service

router = APIRouter(prefix="/demonstrations", tags=["learning"])


@router.post("", status_code=status.HTTP_201_CREATED,
             summary="Record one demonstration or a batch (all or none) as successful actions")
def record(data: DemonstrationIn | DemonstrationBatch, session: SessionDep) -> list[ActionRead]:
    items = data.items if isinstance(data, DemonstrationBatch) else [data]
    return service.record_demonstrations(session=session, items=items)
