"""Grasps steered along an approach direction (sim.grasps.aimed, sim.primitives.take) and
the approach densities fitted from grasp trials (sim/grasp_trials.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pybullet as pb
import pytest

from sim.bodies import bodies_of
from sim.grasp_trials import Trial, densities, try_approach
from sim.grasps import aimed, candidates
from sim.scene import TABLE_TOP
from tests.conftest import DATA_DIR


def _breakfast():
    return bodies_of(json.loads((DATA_DIR / "environments" / "breakfast.json").read_text())
                     ["objects"])


def test_an_aimed_grasp_comes_along_its_approach_and_closes_across_the_same_side():
    butter = _breakfast()["Butter"]
    position = (0.62, -0.22, TABLE_TOP + butter.dimensions[2] / 2)
    base = candidates(butter, position, TABLE_TOP)[0]
    tilt = math.radians(25)
    approach = (math.sin(tilt), 0.0, -math.cos(tilt))
    grasp = aimed(butter, position, TABLE_TOP, [2 * v for v in approach])   # normalised
    matrix = np.array(pb.getMatrixFromQuaternion(grasp.orientation)).reshape(3, 3)
    assert np.allclose(matrix[:, 0], approach, atol=1e-9)            # the tool's x: approach
    base_matrix = np.array(pb.getMatrixFromQuaternion(base.orientation)).reshape(3, 3)
    assert abs(np.dot(matrix[:, 1], base_matrix[:, 1])) > 0.999       # the same closing side
    assert grasp.position == base.position and grasp.width == base.width
    assert np.allclose(grasp.pre(), np.asarray(base.position) - 0.10 * np.asarray(approach))
    # Straight down is the geometric grasp itself.
    down = aimed(butter, position, TABLE_TOP, (0.0, 0.0, -1.0))
    assert np.allclose(np.array(pb.getMatrixFromQuaternion(down.orientation)),
                       np.array(pb.getMatrixFromQuaternion(base.orientation)), atol=1e-9)
    # Along the closing axis there is no way to close: no grasp.
    assert aimed(butter, position, TABLE_TOP, tuple(base_matrix[:, 1])) is None


def test_a_reachable_approach_is_the_one_the_grasp_takes():
    butter = _breakfast()["Butter"]
    tilt = math.radians(20)
    approach = (math.sin(tilt), 0.0, -math.cos(tilt))
    steered = try_approach(butter, 0, np.array([approach]))
    assert steered.steered and steered.success, steered
    assert np.allclose(steered.used, approach, atol=1e-4)
    plain = try_approach(butter, 0, None)
    assert plain.used == (0.0, 0.0, -1.0) and plain.requested is None and not plain.steered


def test_densities_are_fitted_to_successful_steered_trials_per_shape():
    down = (0.0, 0.0, -1.0)
    tilted = (0.2, 0.0, -0.98)
    trials = [Trial("cuboid", "a", 0, down, down, True, None),
              Trial("cuboid", "a", 1, tilted, tilted, True, None),
              Trial("cuboid", "a", 2, (1.0, 0.0, 0.0), (1.0, 0.0, 0.0), False, "missed"),
              Trial("sphere", "b", 0, tilted, down, True, None)]      # fell back: not fitted
    fitted = densities(trials)
    assert set(fitted) == {"cuboid"} and fitted["cuboid"].count == 2
    assert fitted["cuboid"].mean[2] < -0.99
