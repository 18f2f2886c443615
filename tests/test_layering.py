"""The layering of ARCHITECTURE.md, checked by import-linter (contracts in pyproject.toml)
and, for what import-linter cannot express, by reading the sources."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

from app.config import PROJECT_ROOT

LINT_IMPORTS = shutil.which("lint-imports", path=str(Path(sys.executable).parent))

#: Packages that must stay free of HTTP and ORM-session types.
PURE = ("learning", "planner", "sim")
HTTP_MODULES = ("fastapi", "starlette", "uvicorn")


def test_import_contracts_hold():
    assert LINT_IMPORTS, "import-linter is not installed"
    result = subprocess.run([LINT_IMPORTS], cwd=PROJECT_ROOT, capture_output=True, text=True,
                            check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Contracts: 7 kept, 0 broken" in result.stdout


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_nothing_outside_app_imports_app_or_http():
    for package in ("graph", "migrations", *PURE):
        for path in (PROJECT_ROOT / package).rglob("*.py"):
            used = _imports(path)
            assert "app" not in used, path
            assert not used & set(HTTP_MODULES), (path, used & set(HTTP_MODULES))


def test_pure_packages_know_no_orm_sessions():
    for package in PURE:
        for path in (PROJECT_ROOT / package).rglob("*.py"):
            assert not _imports(path) & {"sqlalchemy", "graph"}, path
