"""The benchmarks (never run as tests for their figures) answer ``--help`` without
measuring anything, and the learning core's ``--quick`` run works end to end."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from app.config import PROJECT_ROOT

pytestmark = pytest.mark.process

BENCHES = sorted(path.name for path in (PROJECT_ROOT / "bench").glob("*.py"))


def _bench(name: str, *args: str, timeout: float) -> tuple[subprocess.CompletedProcess, float]:
    start = time.monotonic()
    result = subprocess.run([sys.executable, str(PROJECT_ROOT / "bench" / name), *args],
                            capture_output=True, text=True, timeout=timeout, check=False,
                            cwd=PROJECT_ROOT)
    return result, time.monotonic() - start


@pytest.mark.parametrize("name", BENCHES)
def test_help_exits_at_once(name):
    result, _ = _bench(name, "--help", timeout=60)
    assert result.returncode == 0, result.stderr
    # The usage and nothing else: no figure was printed.
    assert result.stdout.startswith("usage:") and "--quick" in result.stdout
    assert not any(figure in result.stdout for figure in ("Single-role pools", "[sqlite]",
                                                          "experiments  wall median"))


def test_learning_core_quick_runs():
    result, _ = _bench("learning_core.py", "--quick", timeout=120)
    assert result.returncode == 0, result.stderr
    for heading in ("Single-role pools", "Two-role pools", "ideal stack pair"):
        assert heading in result.stdout
