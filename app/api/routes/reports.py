"""Routes of the evaluation reports that ``akg evaluate`` writes (``AKG_REPORTS_DIR``)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Request
from fastapi.responses import FileResponse

from app.auth_gate import GatedRoute
from app.schemas.reports import ReportRead
from app.services import reports as service

router = APIRouter(route_class=GatedRoute, prefix="/reports", tags=["evaluation"])
#: A report folder's or file's own name: no separators, so no path outside the folder.
FileName = Annotated[str, Path(pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$", max_length=200)]


@router.get("", summary="The evaluation reports, newest first")
def list_reports(request: Request) -> list[ReportRead]:
    return service.list_reports(request.app.state.settings.reports_dir)


@router.get("/{name}/{file}", summary="A report's file: report.md, report.json or a figure",
            response_class=FileResponse)
def report_file(name: FileName, file: FileName, request: Request) -> FileResponse:
    path, media_type = service.report_file(request.app.state.settings.reports_dir, name, file)
    return FileResponse(path, media_type=media_type)
