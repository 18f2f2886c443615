"""Who the caller is: the key's name, scopes and actor (the dashboard's log-in checks a
key with it)."""

from __future__ import annotations

from fastapi import APIRouter, Request

from app.auth_gate import GatedRoute
from app.auth import PrincipalDep, needs
from app.schemas.auth import WhoAmI

router = APIRouter(route_class=GatedRoute, prefix="/auth", tags=["auth"])


@router.get("/me", summary="The caller: key name, scopes (with what they imply), actor",
            openapi_extra=needs("read"))
def me(principal: PrincipalDep, request: Request) -> WhoAmI:
    return WhoAmI(name=principal.name, authenticated=principal.key_id is not None,
                  scopes=sorted(principal.scopes), actor=principal.actor,
                  read_access=request.app.state.settings.read_access)
