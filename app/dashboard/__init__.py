"""The web dashboard: static pages served at ``/dashboard/`` that read only the public REST
API and the event stream (what they show, a script can get too). Plain HTML, CSS and
JavaScript with no build step and no third-party code: charts and graphs are drawn as SVG."""

from __future__ import annotations

from pathlib import Path

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

__all__ = ["STATIC", "mount"]

STATIC = Path(__file__).resolve().parent / "static"


def mount(app: FastAPI) -> None:
    """Serve the dashboard at ``/dashboard/``."""
    app.mount("/dashboard", StaticFiles(directory=STATIC, html=True), name="dashboard")
