"""Paper 000's actions on the simulated PR2 and their measured effects (the real PR2 model
and PyBullet; nothing is stubbed)."""

from __future__ import annotations

import pytest

from learning.errors import InvalidParameter
from sim.bodies import BodySpec
from sim.equivalence_trials import TOY, run
from sim.interactions import GRASPING, interact
from sim.robot import PR2
from sim.scene import Scene

RIGHT = ("pr2", "pr2-right-arm")
LEFT = ("pr2-left", "pr2-left-arm-no-gripper")
XY = (0.60, -0.05)


@pytest.mark.parametrize(("actor", "action", "axis", "sign"), [
    (RIGHT, "push", 0, +1), (RIGHT, "pull", 0, -1), (RIGHT, "move_aside", 1, +1),
    (LEFT, "poke", 0, +1), (LEFT, "side_push", 1, +1), (LEFT, "push", 0, +1),
])
def test_each_action_moves_the_object_its_way(actor, action, axis, sign):
    result = interact(*actor, action, TOY, XY, distance=0.08, perception_sd=0.0)
    assert result.failure is None
    start = XY[axis]
    final = result.effects["final_x" if axis == 0 else "final_y"]
    other = result.effects["final_y" if axis == 0 else "final_x"]
    assert sign * (final - start) > 0.05          # moved most of the 8 cm its way
    assert abs(other - XY[1 - axis]) < 0.02       # and little across
    assert result.effects["final_z"] == pytest.approx(0.625 + 0.04, abs=0.005)  # upright


def test_the_arm_without_a_gripper_cannot_grasp():
    for action in GRASPING:
        with pytest.raises(InvalidParameter) as raised:
            interact(*LEFT, action, TOY, XY)
        assert raised.value.field == "action"
    with Scene(side="l", gripper=False) as scene:
        robot = scene.robot
        body = scene.add(TOY, (0.6, 0.1))
        assert not robot.close(body)
        assert robot.opening() == pytest.approx(0.09)
        # the fingers are fixed in the model, not held open by a motor
        assert not set(robot.fingers) & set(robot.movable)


def test_the_left_arm_mirrors_the_right():
    with Scene() as right, Scene(side="l", gripper=False) as left:
        r, l_ = right.robot.tool_pose()[0], left.robot.tool_pose()[0]
    assert l_ == pytest.approx([r[0], -r[1], r[2]], abs=1e-6)
    assert isinstance(right.robot, PR2)


def test_the_mark_is_seen_only_when_uncovered():
    kept = interact(*RIGHT, "push", TOY, XY, mark=True, distance=0.01, perception_sd=0.0)
    shown, unoccluded = kept.effects["mark_pixels"]
    assert unoccluded > 50 and shown < unoccluded / 2 and not kept.effects["mark_visible"]
    moved = interact(*RIGHT, "move_aside", TOY, XY, mark=True, distance=0.12)
    assert moved.effects["mark_visible"]
    assert moved.effects["mark_pixels"][0] == moved.effects["mark_pixels"][1]


def test_a_push_out_of_reach_is_refused_before_the_arm_moves():
    far = interact(*RIGHT, "push", TOY, (0.80, -0.05), distance=0.15, perception_sd=0.0)
    assert far.failure == "unreachable"
    assert far.effects["displacement_m"] < 0.005


def test_a_wide_box_is_not_pulled_but_pushed():
    wide = BodySpec("crate", (0.14, 0.14, 0.10), 0.4, "cube", 0.0, 0.0, 0.7, None,
                    (0.5, 0.5, 0.5, 1.0))
    pulled = interact(*RIGHT, "pull", wide, XY, distance=0.06)
    assert pulled.failure == "too_wide" and pulled.effects["displacement_m"] < 0.01
    pushed = interact(*RIGHT, "push", wide, XY, distance=0.06, perception_sd=0.0)
    assert pushed.failure is None and pushed.effects["displacement_m"] > 0.04


def test_push_and_pull_bring_the_toy_near_the_target():
    records = run("push_pull", trials=3, seed=1)
    by_action = {a: [r.effects["final_x"] for r in records if r.action == a]
                 for a in ("push", "pull")}
    for action, xs in by_action.items():
        assert all(abs(x - 0.72) < 0.04 for x in xs), (action, xs)
    assert all("object_x_start" in r.features for r in records)
