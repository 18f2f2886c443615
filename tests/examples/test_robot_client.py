"""The example robot client, run as a process against a real server process."""

from __future__ import annotations

import subprocess
import sys

import httpx2 as httpx
import pytest

from app.config import PROJECT_ROOT
from tests.app.servers import akg, servers

pytestmark = pytest.mark.slow


def test_the_robot_client_claims_runs_and_posts_outcomes(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=1) as [base]:
        assert httpx.post(f"{base}/hypotheses/generate", json={}, timeout=60).status_code == 200
        run = subprocess.run([sys.executable, str(PROJECT_ROOT / "examples" / "robot_client.py"),
                              "--url", base, "--environment", "toy", "--max", "2", "--propose"],
                             capture_output=True, text=True, timeout=600, cwd=PROJECT_ROOT)
        assert run.returncode == 0, run.stderr
        assert "2 experiments run by pr2" in run.stdout
        actions = httpx.get(f"{base}/actions", params={"source": "experiment",
                                                       "limit": 100}).json()["items"]
        assert len(actions) == 2 and all(a["effects"]["executor"] == "sim" for a in actions)
