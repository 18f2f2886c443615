"""The command line starts fast (issue 35): importing it, and the help of every command,
load none of the web stack, the database layer, numpy or the simulator; an HTTP command
loads its client and the settings, and still nothing of the service. Each check runs in
a fresh interpreter and reads its ``sys.modules`` (what was imported, not how long it
took)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.process

#: What a command imports only when it needs it.
SERVICE = ("fastapi", "starlette", "uvicorn", "sqlalchemy", "alembic", "numpy", "scipy",
           "sklearn", "pybullet", "unified_planning", "ladybug", "app.main", "app.services")
#: What the HTTP commands need, and `akg --help` does not.
CLIENT = ("httpx2", "pydantic_settings")


def _loaded_after(code: str) -> list[str]:
    """The packages of SERVICE and CLIENT that ``code`` imports in a fresh interpreter."""
    probe = (f"{code}\nimport json, sys\n"
             f"print(json.dumps(sorted(m for m in {SERVICE + CLIENT!r} if m in sys.modules)))")
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=60, check=False)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.splitlines()[-1])


def test_importing_the_cli_loads_nothing_of_the_service_and_no_client():
    assert _loaded_after("import app.cli") == []


def test_akg_help_loads_nothing_of_the_service_and_no_client():
    code = """
from typer.testing import CliRunner
from app.cli import cli
result = CliRunner().invoke(cli, ["--help"])
assert result.exit_code == 0 and "Usage" in result.output, result.output
"""
    assert _loaded_after(code) == []


def test_the_help_of_every_command_loads_nothing_of_the_service():
    # (the settings, yes: the options' callback reads the log level before a command's help)
    code = """
from typer.main import get_command
from typer.testing import CliRunner
from app.cli import cli
group = get_command(cli)
runner = CliRunner()
names = [[name] for name in group.commands]
names += [[name, sub] for name, command in group.commands.items()
          for sub in getattr(command, "commands", {})]
assert len(names) > 20, names
for words in names:
    result = runner.invoke(cli, [*words, "--help"])
    assert result.exit_code == 0 and "Usage" in result.output, (words, result.output)
"""
    assert _loaded_after(code) in ([], ["pydantic_settings"])


def test_an_http_command_loads_its_client_and_the_settings_and_nothing_of_the_service():
    code = """
from typer.testing import CliRunner
from app.cli import cli
result = CliRunner().invoke(cli, ["generate", "--url", "http://127.0.0.1:9"],
                            env={"AKG_API_KEY": "akg_none"})
assert result.exit_code == 2 and "cannot reach" in result.output, result.output
"""
    assert _loaded_after(code) == list(CLIENT)
