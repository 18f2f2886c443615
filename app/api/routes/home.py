"""The service root: sends people to the dashboard (the API docs are at ``/docs``)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import RedirectResponse

from app.auth_gate import GatedRoute
from app.auth import needs

router = APIRouter(route_class=GatedRoute)


@router.get("/", include_in_schema=False, openapi_extra=needs("public"))
def home() -> RedirectResponse:
    # 307, not 301/308: browsers must not cache where the root sends them.
    return RedirectResponse("/dashboard/", status_code=307)
