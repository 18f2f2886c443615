"""An attempt's outcome from what perception saw, and the physical reason of a failure.

Success is perception's verdict alone (:mod:`learning.perception` reads the recorded
stream), checked against the contacts at the end: a place must settle within
``PLACE_TOLERANCE`` of the target; a stack or insert must end touching the affected
object and neither the table nor the floor (perception reads bounding boxes, and a tool
that fell beside a ball can sit inside the ball's box, under its bulge).

A failure also gets one physical reason (``effects["failure"]``), from the grasp and the
poses, never from a label:

| reason | what happened |
|---|---|
| ``too_wide`` | no grasp fits the 9 cm opening (:mod:`sim.grasps`) |
| ``too_thin`` | lying flat, lower than the fingertips can pinch (:mod:`sim.grasps`) |
| ``unreachable`` | the arm cannot reach any grasp that fits |
| ``missed`` | the pads did not close on the object, and perception saw no action with it |
| ``too_heavy`` | held, but the load is over the 1.8 kg payload: put down again |
| ``slipped`` | held, then lost before it was let go |
| ``rolled_off`` | let go, then rolled (turned more than 1 rad) off the support or the target |
| ``fell_off`` | let go on the affected object, ended beside it without rolling |
| ``fell_in`` | stacked onto an opening, ended inside it |
| ``did_not_fit`` | inserted, came to rest on the opening instead of in it |
| ``no_opening`` | inserted into a solid body: it rests on it (inside its bounding box only because the solid is round or lumpy) |
| ``tipped`` | let go, ended tilted (not upright) |
| ``off_target`` | placed upright, settled too far from the target |
| ``not_done`` | anything else perception did not see as the action |

The executors add one reason no judge gives: ``not_attempted``, for a step refused before
anything moved (no room on the tray, no free spot on the table). It is evidence about no
model (:data:`learning.presupposition.NOT_ATTEMPTED`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from learning.perception import Segment

__all__ = ["judge", "REASONS", "PLACE_TOLERANCE", "ROLLED"]

PLACE_TOLERANCE = 0.05
#: Turned more than this (rad) between the release and the end: it rolled.
ROLLED = 1.0
REASONS = ("too_wide", "too_thin", "unreachable", "missed", "too_heavy", "slipped", "rolled_off",
           "fell_off", "fell_in", "did_not_fit", "no_opening", "tipped", "off_target", "not_done")


def turned(q0: Sequence[float], q1: Sequence[float]) -> float:
    """Angle (rad) between two orientations (quaternions x, y, z, w)."""
    dot = abs(float(np.dot(q0, q1)))
    return 2 * math.acos(min(1.0, dot))


def judge(affordance: str, tool: str, affected: str | None, segments: list[Segment],
          final: Mapping[str, tuple[np.ndarray, np.ndarray]], contacts: list[list[str]],
          target_xy: Sequence[float], *, hold_failure: str | None, grasped: bool,
          released: tuple[bool, np.ndarray] | None, hollow: bool = True
          ) -> tuple[bool, str, str | None]:
    """(success, reason in words, physical failure reason or None).

    ``released``: whether the tool was still held when the gripper opened, and its
    orientation then (None for a carry, or when it was never let go). ``hollow``: the
    affected body was built with an opening (the simulator's geometry, not a label)."""
    if hold_failure is not None:
        return False, {"too_wide": "no grasp fits the gripper's opening",
                       "too_thin": "too thin for the fingertips to pinch",
                       "unreachable": "no grasp within the arm's reach",
                       "too_heavy": "over the arm's payload"}[hold_failure], hold_failure
    mine = [s for s in segments if s.tool == tool]
    if not grasped and not any(s.action is not None for s in mine):
        # The pads' check at the close is a moment; an object perception saw carried was
        # held all the same (wedged between the fingertips), and is judged by what it saw.
        return False, "the pads did not close on the tool", "missed"
    touching = {b for pair in contacts if tool in pair for b in pair if b != tool}
    if affordance != "carry" and released is not None and not released[0]:
        return False, "lost from the gripper before it was let go", "slipped"
    rolled = released is not None and turned(released[1], final[tool][1]) > ROLLED
    if not mine:
        return False, "the tool never moved with the gripper", "slipped"
    last = mine[-1]
    words = None
    if last.action != affordance:
        why = last.evidence.get("failed") if last.evidence else None
        words = f"perceived {last.action or 'no action'}" + (f" ({why})" if why else "")
    elif affected is not None and last.affected != affected:
        words = f"perceived {affordance} with {last.affected}, not {affected}"
    if affordance == "carry":
        if words is None:
            return True, "perceived carry", None
        return False, words, "slipped" if "gripper" not in touching else "not_done"
    if affordance == "place" and words is None:
        miss = float(np.linalg.norm(final[tool][0][:2] - np.asarray(target_xy)))
        if miss <= PLACE_TOLERANCE:
            return True, "perceived place", None
        return False, f"settled {miss:.3f} m from the target", \
            "rolled_off" if rolled else "off_target"
    if affordance == "place":
        return False, words, "rolled_off" if rolled else (
            "tipped" if words and "upright" in words else "not_done")
    assert affected is not None
    if words is None:
        if affected not in touching:
            words = f"perceived {affordance} but not touching {affected}"
        elif touching & {"table", "floor"}:
            words = f"perceived {affordance} but touching the " \
                    f"{sorted(touching & {'table', 'floor'})[0]}"
        elif affordance == "insert" and not hollow:
            return False, "perceived insert, but it rests on a solid body", "no_opening"
        else:
            return True, f"perceived {affordance}", None
    down = bool(touching & {"table", "floor"}) or affected not in touching
    if last.action == "insert" and affordance == "stack" and last.affected == affected:
        reason = "fell_in"
    elif last.action == "stack" and affordance == "insert" and last.affected == affected:
        reason = "did_not_fit"
    elif down:
        reason = "rolled_off" if rolled else "fell_off"
    elif words and "upright" in words:
        reason = "tipped"
    else:
        reason = "not_done"
    return False, words, reason
