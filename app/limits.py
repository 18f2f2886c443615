"""Limits on what one request may ask for, from the settings (``max_batch_items``,
``max_page_size``); each refusal is a 422 problem naming the field and the setting."""

from __future__ import annotations

from fastapi import Request

from app.exceptions import LimitExceeded

__all__ = ["within_batch", "page_size_within_limit"]


def within_batch(request: Request, count: int, *, field: str = "items") -> None:
    """Refuse a batch of more than ``max_batch_items``."""
    limit = request.app.state.settings.max_batch_items
    if count > limit:
        raise LimitExceeded(f"{count} items in one request; at most {limit} "
                            "(AKG_MAX_BATCH_ITEMS).", field=field)


def page_size_within_limit(request: Request) -> None:
    """App-wide: a listing's ``limit`` of more than ``max_page_size`` is refused (its own
    bounds are checked by the route's parameter)."""
    asked = request.query_params.get("limit")
    if asked is None or not asked.isdigit():
        return
    limit = request.app.state.settings.max_page_size
    if int(asked) > limit:
        raise LimitExceeded(f"Pages hold at most {limit} rows (AKG_MAX_PAGE_SIZE).",
                            field="limit")
