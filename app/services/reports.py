"""The evaluation reports under the reports folder: a report is a folder holding
``report.md`` (and ``report.json`` and its figures). Only those files are served, by
name, so no path outside the folder can be asked for."""

from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

from graph.errors import NodeNotFound

__all__ = ["list_reports", "report_file", "MEDIA_TYPES"]

MEDIA_TYPES = {".md": "text/markdown; charset=utf-8", ".json": "application/json",
               ".png": "image/png", ".svg": "image/svg+xml"}


def _files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir()
                  if p.is_file() and p.suffix in MEDIA_TYPES and not p.name.startswith("."))


def _reports(root: Path) -> dict[str, Path]:
    if not root.is_dir():
        return {}
    return {p.name: p for p in root.iterdir() if p.is_dir() and (p / "report.md").is_file()}


def list_reports(root: Path) -> list[dict]:
    out = []
    for name, folder in _reports(root).items():
        markdown = folder / "report.md"
        first = markdown.read_text(encoding="utf-8").splitlines()[:1]
        title = first[0].lstrip("# ").strip() if first else name
        files = _files(folder)
        out.append({"name": name, "title": title, "files": files,
                    "figures": [f for f in files if f.endswith((".png", ".svg"))],
                    "written_at": datetime.fromtimestamp(markdown.stat().st_mtime,
                                                         tz=timezone.utc)})
    return sorted(out, key=lambda r: (r["written_at"], r["name"]), reverse=True)


def report_file(root: Path, name: str, file: str) -> tuple[Path, str]:
    folder = _reports(root).get(name)
    if folder is None:
        raise NodeNotFound(f"No report {name!r}.", field="name")
    if file not in _files(folder):
        raise NodeNotFound(f"Report {name!r} has no file {file!r}.", field="file")
    return folder / file, MEDIA_TYPES[Path(file).suffix]
