"""Occupancy grids, signed distance fields, the heuristic and the learned place density
(learning/placement.py), on layouts whose values are worked out by hand."""

import math

import numpy as np
import pytest

from learning.errors import InvalidParameter
from learning.placement import (
    Footprint,
    PlaceDensity,
    choose,
    fits,
    heuristic,
    surface_map,
    valid_rate,
)


def test_an_empty_square_surface_is_valid_everywhere_and_its_field_grows_inwards():
    # 4 × 4 cells of 1 cm: the ring of edge cells is half a cell from the surface's edge,
    # the four inner ones a cell and a half.
    grid = surface_map((0.04, 0.04), [], 0.01)
    assert grid.valid.all()
    expected = -0.01 * np.array([[0.5, 0.5, 0.5, 0.5],
                                 [0.5, 1.5, 1.5, 0.5],
                                 [0.5, 1.5, 1.5, 0.5],
                                 [0.5, 0.5, 0.5, 0.5]])
    np.testing.assert_allclose(grid.sdf, expected, atol=1e-12)


def test_one_object_in_the_centre_is_invalid_and_the_field_is_signed_around_it():
    # 5 × 5 cells; a 1 cm square in the middle covers the centre cell only.
    grid = surface_map((0.05, 0.05), [Footprint((0.0, 0.0), (0.005, 0.005))], 0.01)
    expected_valid = np.ones((5, 5), bool)
    expected_valid[2, 2] = False
    np.testing.assert_array_equal(grid.valid, expected_valid)
    assert grid.sdf[2, 2] == pytest.approx(0.005)           # half a cell to its edge
    assert grid.sdf[2, 1] == pytest.approx(-0.005)          # beside it
    assert grid.sdf[1, 1] == pytest.approx(-(math.sqrt(2) - 0.5) * 0.01)   # diagonal
    assert grid.sdf[0, 0] == pytest.approx(-0.005)          # at the surface's corner
    assert (grid.sdf[grid.valid] < 0).all() and (grid.sdf[~grid.valid] > 0).all()


def test_a_larger_object_leaves_a_ring_and_its_inside_is_far_from_the_boundary():
    # 7 × 7 cells, a 5 × 5 cm object in the middle: the outer ring alone is valid.
    grid = surface_map((0.07, 0.07), [Footprint((0.0, 0.0), (0.025, 0.025))], 0.01)
    assert grid.valid.sum() == 24
    assert grid.sdf[3, 3] == pytest.approx(0.025)    # three cells in, less half a cell
    assert grid.sdf[2, 3] == pytest.approx(0.015)
    assert grid.sdf[0, 3] == pytest.approx(-0.005)


def test_a_full_surface_has_no_valid_cell_and_no_boundary():
    grid = surface_map((0.03, 0.02), [Footprint((0.0, 0.0), (0.02, 0.02))], 0.01)
    assert grid.shape == (2, 3)
    assert not grid.valid.any()
    assert np.isinf(grid.sdf).all() and (grid.sdf > 0).all()
    assert heuristic(grid, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0)) is None


def test_a_round_footprint_covers_its_disc_not_its_square():
    grid = surface_map((0.09, 0.09), [Footprint((0.0, 0.0), (0.03, 0.03), round=True)], 0.01)
    assert not grid.valid[4, 4] and not grid.valid[4, 7]        # centre, 3 cm out
    assert grid.valid[1, 1]                                     # the square's corner is free


def test_fits_needs_every_cell_under_the_rectangle_valid():
    grid = surface_map((0.10, 0.10), [], 0.01)
    mask = fits(grid, (0.02, 0.02, 0.02, 0.02))
    # A 4 cm square overlaps 5 cells each way: its centre is at least 2.5 cm from the edge.
    assert mask.sum() == 36 and mask[2:8, 2:8].all()
    # An off-centre reach (a rim grasp's finger on −x) shifts the room the other way.
    shifted = fits(grid, (0.04, 0.0, 0.0, 0.0))
    assert not shifted[:, :4].any() and shifted[:, 4:].all()
    with pytest.raises(InvalidParameter) as err:
        fits(grid, (-0.01, 0, 0, 0))
    assert err.value.field == "reach"


def test_the_heuristic_takes_the_fitting_point_nearest_the_hand():
    # A 20 × 10 cm surface with an object in its −x half: the hand at the −x edge.
    grid = surface_map((0.20, 0.10), [Footprint((-0.05, 0.0), (0.05, 0.05))], 0.01)
    point = heuristic(grid, (0.02, 0.02, 0.02, 0.02), (-0.10, 0.0))
    # The nearest free column whose 5 cells clear the object (which ends at x = 0): x = 0.025.
    assert point == pytest.approx((0.025, -0.005), abs=1e-9) or \
        point == pytest.approx((0.025, 0.005), abs=1e-9)
    assert heuristic(grid, (0.2, 0.2, 0.2, 0.2), (0.0, 0.0)) is None


def test_the_learned_density_puts_no_mass_in_invalid_cells():
    rng = np.random.default_rng(0)
    # Past placements clustered where an object now stands.
    past = rng.normal((0.05, 0.0), 0.01, size=(30, 2))
    grid = surface_map((0.30, 0.20), [Footprint((0.05, 0.0), (0.03, 0.03))], 0.01)
    reach = (0.02, 0.02, 0.02, 0.02)
    placement = choose(grid, reach, (-0.15, 0.0), past)
    assert placement.method == "learned"
    assert placement.density[~placement.mask].sum() == 0.0
    assert placement.density[~grid.valid].sum() == 0.0
    assert placement.density.sum() == pytest.approx(1.0)
    cell = grid.cell(placement.point)
    assert placement.mask[cell]
    # The most likely point where it fits is beside the occupied cluster, not the hand's.
    assert abs(placement.point[0] - 0.05) < 0.08 and placement.point != heuristic(
        grid, reach, (-0.15, 0.0))


def test_the_learned_density_finds_the_modes_of_past_placements():
    rng = np.random.default_rng(1)
    past = np.concatenate([rng.normal((-0.08, 0.04), 0.01, size=(20, 2)),
                           rng.normal((0.08, -0.04), 0.01, size=(20, 2))])
    model = PlaceDensity.fit(past)
    assert model.components == 2
    assert sorted(model.means[:, 0].round(2).tolist()) == pytest.approx([-0.08, 0.08], abs=0.01)
    placement = choose(surface_map((0.30, 0.20)), (0.01,) * 4, (0.0, -0.1), past)
    assert placement.method == "learned"
    assert min(np.hypot(*(np.asarray(placement.point) - m)) for m in model.means) < 0.015


def test_with_no_past_placements_it_falls_back_to_the_heuristic():
    grid = surface_map((0.30, 0.20), [Footprint((0.0, 0.0), (0.03, 0.03))], 0.01)
    reach = (0.02, 0.02, 0.02, 0.02)
    for past in ([], [(0.1, 0.05)], [(0.1, 0.05), (0.1, 0.04)]):
        placement = choose(grid, reach, (-0.15, -0.1), past)
        assert placement.method == "heuristic"
        assert placement.point == heuristic(grid, reach, (-0.15, -0.1))
        assert placement.density is None


def test_algorithm_1_counts_points_on_the_surface_and_outside_the_objects():
    objects = [Footprint((0.0, 0.0), (0.05, 0.05))]
    points = [(0.0, 0.0), (0.08, 0.0), (0.2, 0.0), (-0.12, 0.07)]
    # In the object, free, off the surface, free.
    assert valid_rate(points, (0.30, 0.20), objects) == pytest.approx(0.5)
    # With a 4 cm square footprint, (0.08, 0) still clears the object (it ends at 0.05).
    assert valid_rate(points, (0.30, 0.20), objects, reach=(0.02,) * 4) == pytest.approx(0.5)
    assert valid_rate(points, (0.30, 0.20), objects, reach=(0.04,) * 4) == pytest.approx(0.0)
    assert math.isnan(valid_rate([], (0.3, 0.2), objects))


def test_bad_resolutions_and_sizes_name_their_field():
    for bad in (0.0, 0.5, -1):
        with pytest.raises(InvalidParameter) as err:
            surface_map((0.3, 0.2), [], bad)
        assert err.value.field == "resolution"
    with pytest.raises(InvalidParameter) as err:
        surface_map((0.0, 0.2))
    assert err.value.field == "size"


def test_fits_is_exact_beside_a_disc_and_cell_by_cell_for_a_bare_grid():
    from learning.placement import SurfaceMap

    disc = surface_map((0.2, 0.2), [Footprint((0.0, 0.0), (0.05, 0.05), round=True)], 0.01)
    mask = fits(disc, (0.02,) * 4)
    # A 4 cm square centred at (5.5, 5.5) cm reaches (3.5, 3.5) cm: 4.95 cm from the disc's
    # centre, inside its 5 cm radius; at (6.5, 6.5) cm its corner is 6.4 cm away.
    assert not mask[disc.cell((0.055, 0.055))] and mask[disc.cell((0.065, 0.065))]
    # Beside the disc along an axis it fits where the square's side clears the radius.
    assert mask[disc.cell((0.075, 0.005))] and not mask[disc.cell((0.065, 0.005))]
    bare = SurfaceMap(disc.size, disc.resolution, disc.valid, disc.sdf)
    cells = fits(bare, (0.02,) * 4)
    assert not cells[disc.cell((0.055, 0.055))] and cells[disc.cell((0.065, 0.065))]
