"""The README followed literally on a clean checkout (issue 19): a copy of the repository's
files in a temporary directory, its two set-up commands (the run command until the
service answers, the test command on one test file, both with a bounded time), then the
tour's ``akg demo --executor table`` against that service, and its summary checked.

The copy is of the files git knows (committed, or new and not ignored), so no ``.venv``,
database or key of this checkout comes along: the run command installs from nothing."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess

import pytest

from app.config import PROJECT_ROOT
from tests.app.servers import free_port, wait_until_answers

pytestmark = [pytest.mark.process, pytest.mark.slow]

README = PROJECT_ROOT / "README.md"
INSTALL_SECONDS = 900


def _first_block() -> list[str]:
    """The commands of the README's first code block, comments dropped."""
    block = re.search(r"^```sh\n(.*?)^```", README.read_text(), re.M | re.S).group(1)
    return [line.split("#", 1)[0].strip() for line in block.splitlines() if line.strip()]


def _tour_table_command() -> list[str]:
    """The tour's demo with the table executor, as the README writes it."""
    for line in README.read_text().splitlines():
        command = line.split("#", 1)[0].strip()
        if command.startswith(".venv/bin/akg demo") and "--executor table" in command:
            return shlex.split(command)
    raise AssertionError("the README's tour shows no `akg demo --executor table`")


def _checkout(into) -> None:
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others",
                            "--exclude-standard"], cwd=PROJECT_ROOT, capture_output=True,
                           check=True).stdout.decode().split("\0")
    for name in filter(None, files):
        source = PROJECT_ROOT / name
        if source.is_file():
            (into / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, into / name)


def test_the_readme_on_a_clean_checkout(tmp_path):
    commands = _first_block()
    assert commands == ["make run", "make test"], commands
    repo = tmp_path / "akg"
    _checkout(repo)
    assert not (repo / ".venv").exists() and not (repo / "var").exists()
    port = free_port()
    # Only what a newcomer's shell would have: no setting of this checkout's tests.
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("AKG_", "PYTEST_", "VIRTUAL_ENV"))}
    env["PATH"] = os.pathsep.join(p for p in env["PATH"].split(os.pathsep)
                                  if not p.startswith(str(PROJECT_ROOT)))
    log = open(tmp_path / "run.log", "w")
    run = subprocess.Popen(shlex.split(commands[0]), cwd=repo, stdout=log,
                           stderr=subprocess.STDOUT, start_new_session=True,
                           env={**env, "AKG_PORT": str(port)})
    base = f"http://127.0.0.1:{port}"
    try:
        wait_until_answers(base, run, lambda: (tmp_path / "run.log").read_text()[-4000:],
                           seconds=INSTALL_SECONDS)
        said = (tmp_path / "run.log").read_text()
        assert "created the local admin key" in said and (repo / "var" / "akg.db").is_file()

        tested = subprocess.run([*shlex.split(commands[1]),
                                 "PYTEST_ARGS=-q -p no:cacheprovider tests/test_layering.py"],
                                cwd=repo, env=env, capture_output=True, text=True,
                                timeout=600, check=False)
        assert tested.returncode == 0, tested.stdout[-4000:] + tested.stderr[-4000:]
        assert "passed" in tested.stdout

        demo = subprocess.run(_tour_table_command(), cwd=repo, capture_output=True,
                              text=True, timeout=600, check=False,
                              env={**env, "AKG_URL": base, "COLUMNS": "120"})
        assert demo.returncode == 0, demo.stdout[-6000:] + demo.stderr[-4000:]
        summary = demo.stdout[demo.stdout.index("Summary"):]
        pools = re.search(r"pools reduced\s+(\d+) of (\d+): ([\d.]+) -> ([\d.]+) bits", summary)
        assert pools and int(pools[1]) == int(pools[2]) == 8, summary
        assert float(pools[4]) < float(pools[3])
        assert re.search(r"predictions\s+13 objects of breakfast x 4 affordances predicted",
                         summary), summary
        assert re.search(r"plan\s+plan \d+ solved, \d+ steps, validated", summary), summary
        assert f"{base}/dashboard/" in summary and "var/demo/plan-" in summary
        assert any((repo / "var" / "demo").glob("plan-*-domain.pddl"))
    finally:
        os.killpg(run.pid, signal.SIGTERM)
        try:
            run.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(run.pid, signal.SIGKILL)
        log.close()
