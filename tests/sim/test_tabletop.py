"""The persistent table (:mod:`sim.tabletop`): a held object travels to its target above
whatever stands along the way, so carrying one thing does not knock another over."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim.bodies import bodies_of
from sim.tabletop import BACK_X, ROW2_X, ROW_DEPTH, ROW_X, TRAY_XY, Tabletop
from tests.conftest import DATA_DIR



#: What breakfast's tray plan handles (the front rows of the table), the rest stands behind.
HANDLED = ("Cereal Box", "Apple", "Honey", "Orange Juice Bottle", "Coffee Cup", "Banana",
           "Butter", "Cereal Bowl")


def _breakfast():
    specs = bodies_of(json.loads((DATA_DIR / "environments" / "breakfast.json").read_text())
                      ["objects"])
    return specs, specs.pop("Tray")


def test_what_stands_along_the_way_is_found_and_what_does_not_is_not():
    specs, tray = _breakfast()
    with Tabletop(list(specs.values()), tray, reachable=HANDLED, snapshots=False) as table:
        scene = table.scene
        box = scene.pose("Cereal Box")[0][:2]
        banana = scene.pose("Banana")[0][:2]
        # A straight line through the box finds it; one 40 cm to its side does not.
        assert "Cereal Box" in table._along(box - [0.0, 0.3], box + [0.0, 0.3], "Banana")
        aside = box + np.array([-0.4, 0.0])
        assert "Cereal Box" not in table._along(aside - [0.0, 0.1], aside + [0.0, 0.1], "Banana")
        assert "Banana" not in table._along(banana, banana + [0.0, 0.3], "Banana")  # itself


def test_carrying_to_the_tray_leaves_the_tall_box_beside_it_standing():
    """Breakfast's plan with the ground truth as beliefs starts by placing the banana and the
    juice bottle on the tray. The hand used to come down to its carrying height beside the
    tray, where the 30 cm cereal box stands, and swept the box onto the tray on its way."""
    specs, tray = _breakfast()
    with Tabletop(list(specs.values()), tray, reachable=HANDLED, snapshots=False) as table:
        scene = table.scene
        before = scene.pose("Cereal Box")[0]
        for name, slot in (("Banana", (0.09, 0.0)), ("Orange Juice Bottle", (-0.09, 0.0))):
            outcome = table.perform("place", name, slot_xy=slot)
            assert outcome.success, outcome.reason
        assert float(np.linalg.norm(scene.pose("Cereal Box")[0] - before)) < 0.01
        seen = table.observe()
        assert {"Banana", "Orange Juice Bottle"} <= set(seen["on_tray"])
        # Where they stand, in the tray's frame (what a replan packs around): near their
        # slots (the opening fingers' push moves a released object a few centimetres).
        for name, slot in (("Banana", (0.09, 0.0)), ("Orange Juice Bottle", (-0.09, 0.0))):
            assert float(np.hypot(*np.subtract(seen["positions"][name], slot))) < 0.05


def test_a_bowl_stacked_on_a_bottle_is_seen_on_it_not_around_it():
    """The juice bottle's top is inside the cereal bowl's bounding box once the bowl rests
    on it; the observation used to report the bottle inside the bowl (and not on the
    tray)."""
    specs, tray = _breakfast()
    # The first steps of breakfast's plan with the ground truth as beliefs (towers of two,
    # bench/planner.py --execute), its four objects in the front rows.
    handled = ("Orange Juice Bottle", "Honey", "Cereal Bowl", "Butter")
    with Tabletop(list(specs.values()), tray, reachable=handled, snapshots=False) as table:
        for name, slot in (("Orange Juice Bottle", (-0.09, 0.0)), ("Honey", (0.09, 0.0))):
            outcome = table.perform("place", name, slot_xy=slot)
            assert outcome.success, outcome.reason
        outcome = table.perform("stack", "Cereal Bowl", "Orange Juice Bottle")
        assert outcome.success, outcome.reason
        seen = table.observe()
        assert "Orange Juice Bottle" in seen["on_tray"]
        assert seen["stacked"].get("Cereal Bowl") == "Orange Juice Bottle"
        assert "Orange Juice Bottle" not in seen["inside"]


def test_what_a_replan_may_take_up_stands_within_reach_and_moves_nothing_the_plan_handles():
    """A plan's left-out objects (no room, or only stackable) are laid out within reach
    where the front rows have room: a replan that takes one up used to reach for it across
    the tray, in the back row. They never push what the plan handles out of reach."""
    specs, tray = _breakfast()
    handled = ("Orange Juice Bottle", "Honey", "Cereal Bowl", "Butter")
    spare = ("Banana", "Coffee Cup", "Apple")
    with Tabletop(list(specs.values()), tray, reachable=handled, snapshots=False) as table:
        alone = dict(table.positions)
    with Tabletop(list(specs.values()), tray, reachable=handled, spare=spare,
                  snapshots=False) as table:
        laid = dict(table.positions)
    assert all(alone[n][0] < BACK_X and laid[n][0] < BACK_X for n in handled)
    assert all(alone[n][0] >= BACK_X for n in spare)
    assert all(laid[n][0] < BACK_X for n in spare)
    # What is neither handled nor spare stays scenery in the back row.
    assert laid["Honey Wheat"][0] >= BACK_X


def test_along_the_table_the_heights_rise_with_y():
    """The right arm's forearm comes down on the −y side of what the hand takes or where it
    puts it: the butter with the 30 cm cereal box 11 cm to its −y side was missed (the
    forearm met the box), and the box beside the tray's −y edge was swept over by the bowl
    placed on the tray there."""
    specs, tray = _breakfast()
    handled = ("Orange Juice Bottle", "Honey", "Cereal Bowl", "Butter", "Cereal Box")
    with Tabletop(list(specs.values()), tray, reachable=handled, snapshots=False) as table:
        row = sorted((y, specs[n].dimensions[2]) for n, (x, y) in table.positions.items()
                     if n in handled and x == ROW_X)
        assert len(row) == len(handled) and [h for _, h in row] == sorted(h for _, h in row)
        outcome = table.perform("place", "Butter", slot_xy=(0.09, 0.0))
        assert outcome.success, outcome.reason


def test_the_second_row_keeps_behind_the_front_rows_shallow_objects_and_away_from_the_tray():
    """Toy's red cube, laid out behind the 30 cm beach ball (whose footprint reaches back
    into the second row), was not grasped; nothing stands behind the tray either."""
    specs = bodies_of(json.loads((DATA_DIR / "environments" / "toy.json").read_text())
                      ["objects"])
    for with_tray in (False, True):
        with Tabletop(list(specs.values()), reachable=list(specs), with_tray=with_tray,
                      snapshots=False) as table:
            laid = table.positions
            front = [n for n, (x, _) in laid.items() if x == ROW_X]
            second = [n for n, (x, _) in laid.items() if x == ROW2_X]
            assert front and second
            for n in second:
                y, half = laid[n][1], specs[n].dimensions[1] / 2
                assert specs[n].dimensions[0] <= ROW_DEPTH
                for m in front:
                    if specs[m].dimensions[0] > ROW_DEPTH:
                        assert abs(laid[m][1] - y) >= half + specs[m].dimensions[1] / 2
                if with_tray:
                    assert abs(y - TRAY_XY[1]) >= table.tray_half[1] + half
