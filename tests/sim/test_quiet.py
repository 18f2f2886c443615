"""Bullet's own C output stays off standard output (the CLI's output is parsed)."""

from __future__ import annotations

import subprocess
import sys

import pytest


@pytest.mark.process
def test_loading_the_simulator_prints_nothing():
    script = ("import sim.primitives, sim.bodies\n"
              "from sim.bodies import spec_of\n"
              "from sim.scene import Scene\n"
              "with Scene() as scene: pass\n"
              "print('done')\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, check=True)
    assert run.stdout == b"done\n"
    assert b"pybullet build time" not in run.stderr
