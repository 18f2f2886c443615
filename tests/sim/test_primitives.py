"""The primitives on the real PR2 model: each succeeds on an object that physically affords
it and fails on one that does not, by physics and perception alone; colour never changes
an outcome; the same seed gives the same outcome."""

from __future__ import annotations

import pytest

from sim.bodies import COLOURS
from sim.primitives import attempt

CASES = [
    ("carry", "Red Cube", None, True),          # small and light
    ("carry", "Metal Block", None, False),      # 1.95 kg: above the arm's payload
    ("carry", "Beach Ball", None, False),       # 0.3 m: does not fit the 0.09 m gripper
    ("carry", "Honey Wheat", None, False),      # 0.12 m across and no rim to hold
    ("carry", "Drumstick", None, True),         # 3 cm high, lying on the table
    ("carry", "Sponge", None, True),            # soft: gives under the squeeze, not through
    ("place", "Red Cube", None, True),
    ("place", "Beach Ball", None, False),
    ("stack", "Red Cube", "Blue Cube", True),   # a cube on a cube
    ("stack", "Red Cube", "Tennis Ball", False),  # a cube on a ball tips off
    ("insert", "Red Cube", "Stacking Cup", True),
    ("insert", "Red Cube", "Petri Dish", False),  # a flat plate has no cavity to end in
]


@pytest.mark.parametrize("affordance, tool, affected, expected", CASES,
                         ids=[f"{a}-{t}-{b or ''}" for a, t, b, _ in CASES])
def test_primitive_outcomes_follow_physics(affordance, tool, affected, expected, spec):
    result = attempt(affordance, spec(tool), spec(affected) if affected else None)
    assert result.success is expected, result.reason
    perceived = [s.action for s in result.segments if s.tool == tool]
    assert (perceived[-1:] == [affordance]) is expected
    # The contact facts at the end agree with the outcome.
    touching = {tuple(pair) for pair in result.effects["contacts"]}
    if expected:
        held_by = {"carry": "gripper", "place": "table"}.get(affordance, affected)
        assert tuple(sorted((tool, held_by))) in touching, touching
    if expected and affordance == "stack":
        assert tuple(sorted((tool, "table"))) not in touching, touching


def test_colour_never_changes_an_outcome(spec):
    streams = {}
    for colour in COLOURS:
        result = attempt("carry", spec("Red Cube", color=colour), seed=1, noise=0.01)
        assert result.success, (colour, result.reason)
        streams[colour] = result.stream.samples
    first = next(iter(streams.values()))
    assert all(samples == first for samples in streams.values())


def test_the_same_seed_gives_the_same_outcome_and_pose_noise_varies_it(spec):
    a = attempt("stack", spec("Red Cube"), spec("Blue Cube"), seed=7, noise=0.02)
    b = attempt("stack", spec("Red Cube"), spec("Blue Cube"), seed=7, noise=0.02)
    c = attempt("stack", spec("Red Cube"), spec("Blue Cube"), seed=8, noise=0.02)
    assert a.stream.samples == b.stream.samples and a.success == b.success
    assert c.stream.samples[0].poses != a.stream.samples[0].poses


def test_snapshots_are_png_pictures(spec):
    result = attempt("carry", spec("Red Cube"), snapshots=True)
    for picture in (result.before_png, result.after_png):
        assert picture is not None and picture.startswith(b"\x89PNG\r\n\x1a\n")
        assert int.from_bytes(picture[16:20], "big") == 320  # IHDR width
    assert result.before_png != result.after_png


def test_a_tool_beside_a_ball_is_not_inserted_into_it(spec):
    """Released over the beach ball, the cube falls and sits under its bulge, inside the
    ball's bounding box: perception alone calls that an insert; on the table and not in
    the ball, it is not one."""
    result = attempt("insert", spec("Red Cube"), spec("Beach Ball"), seed=1, noise=0.01)
    assert [(s.action, s.affected) for s in result.segments if s.tool == "Red Cube"][-1] == (
        "insert", "Beach Ball")
    assert not result.success and result.reason.startswith("perceived insert but")
    assert (["Red Cube", "table"] in result.effects["contacts"]
            or ["Red Cube", "floor"] in result.effects["contacts"])
    assert result.effects["failure"] in ("fell_off", "rolled_off")


def test_nothing_is_inserted_into_a_container_filled_to_the_rim(objects):
    """Issue 37, part 5: a full container was built empty, so a cube "inserted" into a jar
    of rice. With ``filled`` it is built solid to its outline: the cube rests on the
    contents, which is no insert, while the same cup empty takes it."""
    from sim.bodies import spec_of

    cup = objects["Stacking Cup"]
    empty = spec_of("Stacking Cup", cup["properties"], cup["attributes"])
    full = spec_of("Stacking Cup", cup["properties"], {**cup["attributes"], "filled": True})
    assert empty.depth > 0 and full.depth == 0
    cube = spec_of("Red Cube", objects["Red Cube"]["properties"], objects["Red Cube"]["attributes"])
    assert attempt("insert", cube, empty).success
    result = attempt("insert", cube, full)
    assert not result.success, result.reason
