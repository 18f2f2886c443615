"""The service root: sends people to the API docs until the dashboard exists."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import RedirectResponse

router = APIRouter()


@router.get("/", include_in_schema=False)
def home() -> RedirectResponse:
    # 307, not 301/308: the dashboard will take this address, so browsers must not cache it.
    return RedirectResponse("/docs", status_code=307)
