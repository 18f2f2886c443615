"""Every ``akg`` command line the README and docs/reference.md show parses and runs, and the client commands keep
the terminal free of per-request log lines."""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess

import pytest
from sqlalchemy.orm import sessionmaker
from typer.testing import CliRunner

import app.cli
import app.cli_http
import app.config
from app.cli import cli
from app.config import PROJECT_ROOT, Settings
from app.migrate import upgrade
from app.services.bundled_data import load_bundled_data
from graph.db import make_engine
from tests.app.servers import AKG, headers_for, servers
from tests.conftest import DATA_DIR

README = PROJECT_ROOT / "README.md"
REFERENCE = PROJECT_ROOT / "docs" / "reference.md"
#: Run against a live server by their own tests (tests/app/test_demo.py).
LIVE = {"demo"}


def readme_command_lines() -> list[str]:
    """The ``akg ...`` lines of the README's and the reference's code blocks, comments
    dropped; an optional part shown in brackets is kept, without its brackets."""
    # The reference's command list first: it begins with ``akg migrate``.
    text = REFERENCE.read_text() + "\n" + README.read_text()
    blocks = re.findall(r"^```[^\n]*\n(.*?)^```", text, flags=re.M | re.S)
    lines = []
    for block in blocks:
        for line in block.splitlines():
            line = line.split("#", 1)[0].strip()
            line = line.replace("[", "").replace("]", "")
            if line.startswith("akg ") and line not in lines:   # each line once
                lines.append(line)
    return lines


def test_the_readme_shows_the_commands_this_test_runs():
    commands = [shlex.split(line)[1] for line in readme_command_lines()]
    assert {"migrate", "load-data", "serve", "select", "claim", "outcome", "predict",
            "run"} <= set(commands)
    assert "akg select --environment toy -k 3" in readme_command_lines()


class _Service:
    """Stands in for the running service at the outer HTTP boundary (``cli_http._call``):
    the commands' options are parsed and their bodies built for real; the service answers
    canned values shaped as the API's."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, str, dict]] = []

    def __call__(self, url, method, path, *, retries=0, **kwargs):
        self.calls.append((method, path, kwargs))
        if path == "/runs":
            return {"id": 1}
        if path.startswith("/runs/"):
            return {"id": 1, "status": "done", "experiments_done": 0, "last_gain": None,
                    "result": {"reason": "stopping rule", "pools": []}}
        if path == "/predictions":
            return {"threshold": 0.33, "affordances": []}
        if path.endswith("/outcome") or path == "/hypotheses/generate":
            return {"pools": []}
        if path == "/experiments/select":
            return []
        if path == "/cypher":
            return {"columns": ["o.name"], "rows": [["Red Cube"]], "truncated": False,
                    "as_of": {"version": 1, "store": "x", "built_at": "now"},
                    "elapsed_ms": 1.0}
        if path == "/equivalences":
            return {"records": 4, "score": -10.0, "edges": [["action", "final_x"]],
                    "theta": 0.85, "configurations": [], "pairs": []}
        if method == "GET" and path == "/objects" and \
                (kwargs.get("params") or {}).get("environment") == "breakfast":
            return {"items": [{"id": 7, "name": "Butter", "properties": {
                "size": "small", "weight": "light", "color": "yellow", "material": "organic",
                "rigidity": "soft", "concavity": "none", "surface": "smooth",
                "shape": "cuboid", "height": "raised"},
                "attributes": {"dimensions_m": [0.08, 0.06, 0.04], "mass_kg": 0.25}}],
                "total": 1}
        if method == "GET" and path.split("?")[0] in ("/environments", "/objects",
                                                      "/affordances", "/actors", "/actions"):
            return {"items": [], "total": 0}
        if method == "POST" and path in ("/environments", "/objects", "/affordances",
                                         "/actors", "/actions"):
            return {"id": 1}
        if path == "/plans":
            return {"id": 1, "status": "solved", "planner": kwargs["json"]["planner"],
                    "seconds": 0.4, "steps": [], "slots": [[0.0, 0.0]], "validated": True,
                    "left_out": [], "reasons": [], "pddl": "/plans/1/pddl"}
        return None  # /experiments/next with no open experiment


@pytest.fixture
def offline(monkeypatch, tmp_path):
    """Local commands on a scratch SQLite database and a scratch copy of data/ (calibrate
    writes into it); the simulator's long runs (performing demonstrations, measuring ground
    truth: minutes) and uvicorn's serve loop replaced by recorders, so that their option
    parsing and set-up run for real."""
    data = tmp_path / "data"
    shutil.copytree(DATA_DIR, data, ignore=shutil.ignore_patterns("streams"))
    monkeypatch.chdir(tmp_path)  # files the commands write (akg export) land here
    settings = Settings(database_url=f"sqlite:///{tmp_path / 'akg.db'}", data_dir=data,
                        local_key_file=tmp_path / "var" / "local-admin.key")
    # every command reads the settings through app.config when it runs
    monkeypatch.setattr(app.config, "get_settings", lambda: settings)
    service = _Service()
    monkeypatch.setattr(app.cli_http, "_call", service)
    ran: dict[str, dict] = {}
    monkeypatch.setattr("uvicorn.run", lambda *a, **kw: ran.setdefault("serve", kw))
    monkeypatch.setattr("sim.demonstrator.demonstrate",
                        lambda bodies, demos, folder, seed: ran.setdefault("demonstrate", {
                            "demonstrations": len(demos)}) and [])
    monkeypatch.setattr("sim.equivalence_trials.run",
                        lambda name, **kw: ran.setdefault("trials", {"experiment": name,
                                                                     **kw}) and [])
    monkeypatch.setattr("sim.grasp_trials.explore",
                        lambda specs, trials, seed=0, **kw: ran.setdefault("grasps", {
                            "objects": [s.name for s in specs], "trials": trials}) and [])
    monkeypatch.setattr("sim.calibration.calibrate",
                        lambda bodies, **kw: ran.setdefault("calibrate", kw) and [])
    # The evaluation study (a minute or more; tests/app/test_study.py runs it on a tiny
    # world) and its report, recorded: the command's options and set-up run for real.
    monkeypatch.setattr("app.study.run_study",
                        lambda config, **kw: ran.setdefault("evaluate", {"config": config}))
    monkeypatch.setattr("app.study_report.write_report",
                        lambda report, folder: ran.setdefault("report", {"folder": folder})
                        and folder / "report.md")
    return service, ran, data


def test_every_readme_command_line_runs(offline):
    service, ran, data = offline
    runner = CliRunner()
    for line in readme_command_lines():
        if shlex.split(line)[1] in LIVE:
            continue
        result = runner.invoke(cli, shlex.split(line)[1:], catch_exceptions=False)
        assert result.exit_code == 0, f"{line!r} exited {result.exit_code}:\n{result.output}"
    assert ran["serve"]["host"] and ran["serve"]["port"]
    assert ran["demonstrate"]["demonstrations"] > 0
    assert ran["calibrate"]["trials"] == 3 and ran["calibrate"]["workers"] == 2
    assert ran["grasps"] == {"objects": ["Butter"], "trials": 16}
    assert (data / "ground_truth" / "toy.json").exists()
    assert ran["evaluate"]["config"].training == "toy"
    assert ran["evaluate"]["config"].targets[-1] == "toy"
    bodies = {path: kw.get("json") for _, path, kw in service.calls}
    assert bodies["/experiments/select"]["k"] == 3
    assert bodies["/experiments/1/outcome"] == {"actor": "pr2", "success": False}
    assert bodies["/predictions"]["environment"] == "breakfast"
    assert bodies["/runs"]["environment"] == "toy"
    assert bodies["/plans"]["environment"] == "breakfast" and bodies["/plans"]["partial"]
    assert bodies["/cypher"]["parameters"] == {"env": "toy"}
    assert bodies["/equivalences"]["effect"] == {"variable": "final_x", "lower": 0.7,
                                                 "upper": 0.74}
    assert ran["trials"]["experiment"] == "push_pull"
    assert json.loads((data.parent / "akg.json").read_text())["format"] == "akg"


def test_k_has_a_short_and_a_long_form(offline):
    service, _, _ = offline
    runner = CliRunner()
    for flag in ("-k", "--k"):
        result = runner.invoke(cli, ["select", "--environment", "toy", flag, "2"])
        assert result.exit_code == 0, result.output
    assert [kw["json"]["k"] for _, _, kw in service.calls] == [2, 2]


@pytest.mark.process
def test_client_commands_log_requests_only_when_asked(tmp_path):
    """A real server and the console script: by default the table is the whole output;
    ``--verbose`` or AKG_LOG_LEVEL=debug shows httpx2's line per request."""
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    engine = make_engine(url)
    upgrade(engine)
    with sessionmaker(bind=engine)() as session:
        load_bundled_data(session=session, data_dir=DATA_DIR)
    engine.dispose()
    env = {k: v for k, v in os.environ.items() if k not in ("AKG_LOG_LEVEL", "AKG_URL")}

    def akg(*args: str, **extra: str) -> str:
        result = subprocess.run([AKG, *args], env={**env, **extra}, capture_output=True,
                                text=True, timeout=60, check=False, cwd=tmp_path)
        assert result.returncode == 0, result.stdout + result.stderr
        return result.stdout + result.stderr

    with servers(url, count=1) as [base]:
        env["AKG_API_KEY"] = headers_for(base)["Authorization"].removeprefix("Bearer ")
        quiet = akg("generate", "--affordance", "carry", "--url", base)
        assert "consistent" in quiet and "HTTP Request" not in quiet
        assert "HTTP Request: POST" in akg("--verbose", "generate", "--affordance", "carry",
                                           "--url", base)
        assert "HTTP Request: POST" in akg("generate", "--affordance", "carry", "--url", base,
                                           AKG_LOG_LEVEL="debug")
