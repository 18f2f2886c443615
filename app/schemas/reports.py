"""Schemas of evaluation reports."""

from __future__ import annotations

from datetime import datetime

from app.schemas.common import ReadSchema

__all__ = ["ReportRead"]


class ReportRead(ReadSchema):
    name: str
    title: str
    written_at: datetime
    files: list[str]
    figures: list[str]
