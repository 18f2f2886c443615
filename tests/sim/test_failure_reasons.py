"""Every failure has a physical reason, stated in the attempt's ``effects["failure"]``: one
test per reason on the real PR2 model, and the things a PR2 does pick up (a bar lying on
the table, a bowl by its rim, a test tube at its side) are carried."""

from __future__ import annotations

import pytest

from sim.judge import REASONS
from sim.primitives import attempt
from sim.scene import Scene


def _run(affordance, tool, affected=None, seeds=(0, 1)):
    return [attempt(affordance, tool, affected, seed=k, noise=0.01) for k in seeds]


@pytest.mark.parametrize("name, grasp", [("Drumstick", "top"), ("Toy Bowl", "rim"),
                                         ("Cereal Bowl", "rim"), ("Mortar", "rim"),
                                         ("Test Tube", "side"), ("Cereal Box", "top"),
                                         ("Rubber Duck", "top")])
def test_what_a_pr2_picks_up_is_carried(spec, name, grasp):
    for result in _run("carry", spec(name)):
        assert result.success, result.reason
        assert result.effects["grasp"] == grasp and result.effects["failure"] is None


def test_a_bar_lying_flat_is_pinched_and_carried(spec):
    from sim.bodies import spec_of
    bar = spec_of("Bar", {"shape": "cuboid", "surface": "medium"},
                  {"dimensions_m": [0.2, 0.03, 0.028], "mass_kg": 0.05})
    for result in _run("carry", bar):
        assert result.success and result.effects["grasp"] == "pinch", result.reason


def test_over_the_payload_the_arm_reads_the_load_and_puts_it_down(spec):
    for result in _run("carry", spec("Metal Block")):
        assert not result.success and result.effects["failure"] == "too_heavy"
        assert result.effects["load_kg"] == pytest.approx(1.95, abs=0.1)
        assert ["Metal Block", "table"] in result.effects["contacts"]
    # the same block within the payload (and rough, so that it does not slip) is lifted
    from sim.bodies import spec_of
    within = spec_of("Block", {"shape": "cuboid", "surface": "rough"},
                     {"dimensions_m": [0.1, 0.05, 0.05], "mass_kg": 1.2})
    result = attempt("carry", within, seed=0, noise=0.01)
    assert result.effects["failure"] != "too_heavy"
    assert result.effects["load_kg"] == pytest.approx(1.2, abs=0.1)


@pytest.mark.parametrize("name, reason", [("Honey Wheat", "too_wide"), ("Beach Ball", "too_wide"),
                                          ("Spatula", "too_thin"), ("Stirring Rod", "too_thin")])
def test_what_no_grasp_fits_fails_before_the_arm_moves(spec, name, reason):
    result = attempt("carry", spec(name), seed=0, noise=0.01)
    assert not result.success and result.effects["failure"] == reason
    assert result.effects["displacement_m"][name] < 0.005


def test_a_ball_rolls_off_a_cube(spec):
    results = _run("stack", spec("Tennis Ball"), spec("Red Cube"), seeds=(0, 1, 2))
    assert not any(r.success for r in results)
    assert "rolled_off" in [r.effects["failure"] for r in results]


def test_a_ball_placed_on_the_table_rolls_away_and_a_cube_stays(spec):
    assert not any(r.success for r in _run("place", spec("Tennis Ball")))
    assert all(r.success for r in _run("place", spec("Red Cube")))


def test_a_cube_stacked_onto_an_open_box_falls_in(spec):
    for result in _run("stack", spec("Blue Cube"), spec("Toy Box")):
        assert not result.success and result.effects["failure"] == "fell_in"


def test_a_block_longer_than_a_cups_opening_does_not_fit_into_it(spec):
    result = attempt("insert", spec("Green Block"), spec("Stacking Cup"), seed=0, noise=0.01)
    assert not result.success and result.effects["failure"] == "did_not_fit"


def test_a_rim_held_container_is_placed_with_its_centre_on_the_target(spec):
    for result in _run("place", spec("Toy Box")):
        assert result.success and result.effects["grasp"] == "rim", result.reason


def test_a_grasp_out_of_reach_is_unreachable(spec):
    from sim.grasps import candidates
    from sim.primitives import _reach
    from sim.scene import TABLE_TOP
    with Scene() as scene:
        far = candidates(spec("Red Cube"), (1.6, 0.0, TABLE_TOP + 0.025), TABLE_TOP)[0]
        assert _reach(scene.robot, far) is None
        near = candidates(spec("Red Cube"), (0.62, -0.22, TABLE_TOP + 0.025), TABLE_TOP)[0]
        assert _reach(scene.robot, near) is not None


def test_reasons_are_from_the_documented_list(spec):
    for result in _run("insert", spec("Red Cube"), spec("Petri Dish"), seeds=(0,)):
        assert result.effects["failure"] in REASONS


def test_resting_on_a_solid_is_not_an_insert(spec):
    """A tennis ball let go over a block can end touching only the block in a way
    perception, reading bounding boxes, calls an insert; a solid has no opening to be
    inside."""
    result = attempt("insert", spec("Tennis Ball"), spec("Green Block"), seed=1, noise=0.01)
    assert not result.success and result.effects["failure"] == "no_opening", result.reason


def test_an_irregular_thing_rests_on_its_base_and_is_placed(spec):
    """A rubber duck (an irregular convex outline with a base) is held across its middle
    and stays where it is put instead of rolling away on its lowest lump."""
    for result in _run("place", spec("Rubber Duck")):
        assert result.success, result.reason


def test_a_ring_with_an_opening_is_refused_not_built_as_a_cup():
    """A torus's opening goes through it; the simulator would build a floor (a cup that a
    ball 'inserts' into), so it refuses: not attempted, evidence about no model, and no
    calibration of a room that holds one."""
    from sim.bodies import bodies_of
    from sim.calibration import calibrate

    ring, ball = bodies_of([
        {"name": "Ring", "properties": {"shape": "torus", "concavity": "medium"},
         "attributes": {"dimensions_m": [0.12, 0.12, 0.03], "mass_kg": 0.1}},
        {"name": "Ball", "properties": {"shape": "sphere"},
         "attributes": {"dimensions_m": [0.04, 0.04, 0.04], "mass_kg": 0.05}}]).values()
    result = attempt("insert", ball, ring, seed=0)
    assert not result.success and result.effects["failure"] == "not_attempted"
    assert "Ring" in result.reason and "through" in result.reason
    with pytest.raises(ValueError, match="cannot calibrate.*Ring"):
        calibrate({"Ring": ring, "Ball": ball}, trials=1)
