"""Routes of hypothesis pools: generation, pools, models, learning curves."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Path, Query

from app.auth_gate import GatedRoute
from app.deps import Limit, Offset, SessionDep
from app.schemas.common import Name, Page
from app.schemas.learning import GenerateIn, GenerateRead, HistoryPoint, ModelRead, PoolRead
from app.services import learning as service

router = APIRouter(route_class=GatedRoute, tags=["learning"])
Role = Annotated[Literal["tool", "affected", "relation"], Path()]


@router.post("/hypotheses/generate",
             summary="Generate pools from the demonstrations, replaying every recorded outcome")
def generate(data: GenerateIn, session: SessionDep) -> GenerateRead:
    return service.generate(session=session, data=data)


@router.get("/pools")
def list_pools(session: SessionDep) -> list[PoolRead]:
    return service.list_pools(session=session)


@router.get("/pools/{affordance}/{role}/models", summary="A pool's models, heaviest first")
def list_models(affordance: Annotated[Name, Path()], role: Role, session: SessionDep,
                limit: Limit = 50, offset: Offset = 0,
                history: Annotated[bool, Query(description="Add each model's weight history "
                                               "(replays the evidence).")] = False,
                ) -> Page[ModelRead]:
    items, total = service.list_models(session=session, affordance=affordance, role=role,
                                       limit=limit, offset=offset, history=history)
    return Page(items=items, total=total, limit=limit, offset=offset)


@router.get("/pools/{affordance}/{role}/history", summary="The pool's learning curve")
def history(affordance: Annotated[Name, Path()], role: Role,
            session: SessionDep) -> list[HistoryPoint]:
    return service.pool_history(session=session, affordance=affordance, role=role)
