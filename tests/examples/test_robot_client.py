"""The example robot client, run as a process against a real server process."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import httpx2 as httpx
import pytest

from app.config import PROJECT_ROOT
from tests.app.servers import akg, headers_for, servers

pytestmark = pytest.mark.process


def test_the_robot_client_claims_runs_and_posts_outcomes(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    # The robot's own key: it claims and posts outcomes as pr2, and nothing else.
    made = akg("keys", "create", "pr2-robot", "--scope", "robot", "--actor", "pr2", "--json",
               url=url)
    robot = json.loads(made.stdout)["secret"]
    with servers(url, count=1) as [base]:
        admin = headers_for(base)
        assert httpx.post(f"{base}/hypotheses/generate", headers=admin, json={},
                          timeout=60).status_code == 200

        def client(*args: str) -> subprocess.CompletedProcess[str]:
            return subprocess.run(
                [sys.executable, str(PROJECT_ROOT / "examples" / "robot_client.py"), "--url",
                 base, "--environment", "toy", *args], capture_output=True, text=True,
                timeout=600, cwd=PROJECT_ROOT, env={**os.environ, "AKG_API_KEY": robot})

        # Proposing experiments is a write: a robot key may not.
        refused = client("--max", "1", "--propose")
        assert refused.returncode == 1 and "403" in refused.stderr, refused.stderr
        assert httpx.post(f"{base}/experiments/select", headers=admin, json={
            "environment": "toy", "k": 2}).status_code == 201
        run = client("--max", "2")
        assert run.returncode == 0, run.stderr
        assert "2 experiments run by pr2" in run.stdout
        actions = httpx.get(f"{base}/actions", params={"source": "experiment",
                                                       "limit": 100}).json()["items"]
        assert len(actions) == 2 and all(a["effects"]["executor"] == "sim" for a in actions)
