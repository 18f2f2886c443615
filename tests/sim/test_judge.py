"""The judge's rules on perception's segments (no simulator: the segments, poses and
contacts are given as perception and the scene would report them)."""

from __future__ import annotations

import numpy as np

from learning.perception import Segment
from sim.judge import judge

UPRIGHT = np.array([0.0, 0.0, 0.0, 1.0])


def _stack(segments, grasped):
    final = {"Banana": (np.array([0.6, 0.1, 0.8]), UPRIGHT),
             "Cereal Box": (np.array([0.6, 0.1, 0.7]), UPRIGHT)}
    return judge("stack", "Banana", "Cereal Box", segments, final,
                 [["Banana", "Cereal Box"]], (0.6, 0.1), hold_failure=None,
                 grasped=grasped, released=(True, UPRIGHT))


def test_a_tool_perception_saw_stacked_is_not_missed_though_the_pads_check_failed():
    # A banana wedged between the fingertips: the pads' check at the close says not held,
    # but perception saw it carried and stacked.
    seen = [Segment(1.0, 4.0, "Banana", "Cereal Box", "stack", "gripper")]
    assert _stack(seen, grasped=False) == (True, "perceived stack", None)
    # Without any action perceived, a failed check is a miss.
    nothing = [Segment(1.0, 4.0, "Banana", None, None, "gripper")]
    assert _stack(nothing, grasped=False)[2] == "missed"
    assert _stack([], grasped=False)[2] == "missed"
