"""Grasp candidates from geometry alone (no simulation): which grasps an object gets and
in which order, within the gripper's opening."""

from __future__ import annotations

import pytest

from sim.bodies import spec_of
from sim.grasps import FITS, MIN_PINCH, candidates
from sim.scene import TABLE_TOP


def _kinds(dimensions, **values):
    spec = spec_of("thing", {"shape": "cuboid", **values}, {"dimensions_m": dimensions,
                                                           "mass_kg": 0.1})
    centre = (0.62, -0.22, TABLE_TOP + dimensions[2] / 2)
    return [g.kind for g in candidates(spec, centre, TABLE_TOP)], candidates(spec, centre,
                                                                             TABLE_TOP)


def test_a_block_that_fits_is_grasped_from_above_across_its_narrower_side():
    kinds, grasps = _kinds([0.16, 0.06, 0.06])
    assert kinds == ["top"] and grasps[0].width == pytest.approx(0.06)
    # the pads 2.5 cm below the top
    assert grasps[0].position[2] == pytest.approx(TABLE_TOP + 0.06 - 0.025)


def test_a_flat_bar_is_pinched_low_and_a_too_thin_one_gets_no_grasp():
    kinds, grasps = _kinds([0.2, 0.03, 0.025])
    assert kinds == ["pinch"] and grasps[0].position[2] < TABLE_TOP + 0.025
    assert _kinds([0.18, 0.02, MIN_PINCH - 0.002])[0] == []


def test_a_tall_thin_tube_is_held_at_its_side_first_and_a_tall_bottle_from_the_top():
    assert _kinds([0.016, 0.016, 0.15], shape="cylinder")[0] == ["side", "top"]
    assert _kinds([0.065, 0.065, 0.2], shape="cylinder")[0] == ["top", "side"]


def test_a_bowl_wider_than_the_hand_is_held_by_its_rim_and_a_plate_is_not():
    kinds, grasps = _kinds([0.16, 0.16, 0.07], shape="cylinder", concavity="medium")
    assert kinds == ["rim"]
    assert grasps[0].position[0] == pytest.approx(0.62 - 0.08 + 0.001)  # the near wall (2 mm)
    assert _kinds([0.18, 0.18, 0.02], shape="disc", concavity="low")[0] == []
    assert _kinds([0.12, 0.12, 0.3], shape="cylinder")[0] == []          # no rim, too wide


def test_every_grasp_closes_within_the_opening():
    for dims in ([0.05, 0.05, 0.05], [0.085, 0.2, 0.1], [0.02, 0.2, 0.03]):
        assert all(g.width <= FITS for g in _kinds(dims)[1])


def test_the_hand_at_release_reaches_past_a_narrow_object_and_past_a_bowls_near_wall():
    from sim.grasps import FINGER_TIP, hand_footprint
    from sim.limits import GRIPPER_OPENING

    fingers = GRIPPER_OPENING / 2 + FINGER_TIP
    # A 16 x 6 cm block, grasped from above across its 6 cm: the open fingers reach past
    # it along y only.
    block = spec_of("block", {"shape": "cuboid"}, {"dimensions_m": [0.16, 0.06, 0.06]})
    assert hand_footprint(block) == pytest.approx((0.08, 0.08, fingers, fingers))
    # Turned the other way, the fingers open along x.
    turned = spec_of("block", {"shape": "cuboid"}, {"dimensions_m": [0.06, 0.16, 0.06]})
    assert hand_footprint(turned) == pytest.approx((fingers, fingers, 0.08, 0.08))
    # A bowl held by its near rim: the outer finger reaches past the near wall (towards
    # the robot, −x), nothing past the others.
    bowl = spec_of("bowl", {"shape": "cylinder", "concavity": "medium"},
                   {"dimensions_m": [0.16, 0.16, 0.07]})
    back, ahead, left, right = hand_footprint(bowl)
    assert back > 0.08 + 0.03 and (ahead, left, right) == pytest.approx((0.08, 0.08, 0.08))
    # Too wide to grasp: only the body.
    crate = spec_of("crate", {"shape": "cuboid"}, {"dimensions_m": [0.3, 0.3, 0.2]})
    assert hand_footprint(crate) == pytest.approx((0.15, 0.15, 0.15, 0.15))
