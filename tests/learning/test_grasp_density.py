"""The von Mises–Fisher density of approach directions (learning/grasp_density.py)."""

import math

import numpy as np
import pytest
from scipy.stats import vonmises_fisher

from learning.errors import InvalidParameter
from learning.grasp_density import KAPPA_MAX, fit, uniform_hemisphere


@pytest.mark.parametrize("kappa", [5.0, 20.0, 100.0])
def test_the_fit_recovers_a_known_mean_direction_and_concentration(kappa):
    mean = np.array([0.3, -0.2, -0.9])
    mean /= np.linalg.norm(mean)
    samples = vonmises_fisher(mean, kappa).rvs(4000, random_state=np.random.default_rng(3))
    density = fit(samples)
    angle = math.degrees(math.acos(min(1.0, float(np.dot(density.mean, mean)))))
    assert angle < 1.5
    assert density.kappa == pytest.approx(kappa, rel=0.08)
    assert density.count == 4000


def test_samples_drawn_from_a_fit_fit_back_to_it():
    density = fit(vonmises_fisher([0, 0, -1], 30.0).rvs(500, random_state=1))
    again = fit(density.sample(3000, np.random.default_rng(2)))
    assert np.dot(again.mean, density.mean) > 0.999
    assert again.kappa == pytest.approx(density.kappa, rel=0.1)


def test_equal_directions_are_a_point_mass_and_none_is_no_density():
    density = fit([[0, 0, -2.0]] * 4)          # normalised first
    assert density.mean == pytest.approx((0, 0, -1))
    assert density.kappa == KAPPA_MAX
    assert density.spread_degrees() < 2
    assert fit([]) is None


def test_directions_that_cancel_or_are_zero_are_refused():
    for bad in ([[0, 0, 1], [0, 0, -1]], [[0, 0, 0]], [[math.nan, 0, 1]]):
        with pytest.raises(InvalidParameter) as err:
            fit(bad)
        assert err.value.field == "directions"


def test_the_uniform_cap_stays_within_its_tilt():
    directions = uniform_hemisphere(2000, np.random.default_rng(0), max_tilt=60)
    tilt = np.degrees(np.arccos(-directions[:, 2]))
    assert tilt.max() <= 60 + 1e-9 and np.allclose(np.linalg.norm(directions, axis=1), 1)
    # Uniform on the cap: half the area lies within acos((1 + cos 60°) / 2).
    assert np.mean(tilt < math.degrees(math.acos(0.75))) == pytest.approx(0.5, abs=0.04)
