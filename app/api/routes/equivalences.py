"""Route of affordance equivalences (paper 000)."""

from __future__ import annotations

from fastapi import APIRouter

from app.auth import needs
from app.deps import ReadSessionDep
from app.schemas.equivalences import EquivalenceIn, EquivalenceRead
from app.services import equivalences as service

router = APIRouter(tags=["learning"])


@router.post("/equivalences",
             summary="Which (actor, action, object) configurations reach an effect, and how "
                     "they are equivalent",
             openapi_extra=needs("read"))
def find(data: EquivalenceIn, session: ReadSessionDep) -> EquivalenceRead:
    """Learns a Bayesian network over the selected actions (hill climbing with the MDL
    score), asks it P(effect | actor, action, object) for every observed configuration,
    and classifies each pair above ``theta`` by paper 000's Tables 1 and 2."""
    return service.find_equivalences(session=session, data=data)
