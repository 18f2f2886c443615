"""The executor puts things down where the placement maps say (sim/surfaces.py,
Tabletop.place_point): on a crowded tray, objects placed one after another land on the
tray without overlapping what is already there, and a planned slot that something now
occupies is given up for a free point."""

from __future__ import annotations

import itertools

import numpy as np
import pybullet as pb
import pytest

from sim.surfaces import map_of
from sim.tabletop import Tabletop
from tests.sim.test_tabletop import HANDLED, _breakfast




def _overlaps(table, names) -> list[tuple[str, str, float]]:
    """Pairs of ``names`` whose bodies interpenetrate by more than the contact solver's
    few millimetres, or that rest one on the other (boxes of round bodies may overlap at
    their corners while the bodies stand apart, so the bodies are asked)."""
    scene = table.scene
    out = []
    for a, b in itertools.combinations(names, 2):
        points = pb.getClosestPoints(scene.bodies[a], scene.bodies[b], 0.0,
                                     physicsClientId=scene.client)
        depth = min((p[8] for p in points), default=0.0)
        if depth < -0.003:
            out.append((a, b, depth))
    seen = table.observe()
    out += [(a, b, 0.0) for a, b in {**seen["stacked"], **seen["inside"]}.items()
            if a in names and b in names]
    return out


@pytest.mark.slow
def test_the_tray_task_fills_a_crowded_tray_without_overlap():
    """The tray task's places: slots packed as the planner packs them (each object's reach
    with the open hand, plus margins), each checked against the tray's map before the
    release, executed one after the other on the simulated PR2."""
    from planner.packing import pack
    from sim.grasps import hand_footprint
    from sim.tabletop import tray_frame

    specs, tray = _breakfast()
    size = (max(tray.dimensions[:2]), min(tray.dimensions[:2]))
    # As many as pack, in this order (the planner's choice keeps the largest set too).
    order: tuple[str, ...] = ()
    for name in ("Cereal Bowl", "Honey", "Butter", "Coffee Cup", "Apple", "Banana",
                 "Orange Juice Bottle"):
        trial = (*order, name)
        if pack(size, {n: tray_frame(hand_footprint(specs[n])) for n in trial}) is not None:
            order = trial
    slots = pack(size, {n: tray_frame(hand_footprint(specs[n])) for n in order})
    assert len(order) >= 5
    with Tabletop(list(specs.values()), tray, reachable=HANDLED, snapshots=False) as table:
        placed = []
        for name in order:
            before = map_of(table, "tray", exclude=(name,))[1].valid.sum()
            outcome = table.perform("place", name, slot_xy=slots[name])
            assert outcome.success, (name, outcome.reason)
            assert outcome.effects["placement"]["method"] == "planned"
            placed.append(name)
            assert set(placed) <= set(table.observe()["on_tray"])
            assert map_of(table, "tray")[1].valid.sum() < before     # the tray fills up
            assert _overlaps(table, placed) == []
        # Crowded: the bodies alone cover over a quarter of the tray, and with the room
        # each release needs for the open hand the packing has no place for one more.
        assert map_of(table, "tray")[1].valid.mean() < 0.75
        # One more, sent to a slot that is taken (a plan made before the tray filled):
        # nothing fits, so it is not picked up, and nothing on the tray is knocked over.
        extra = next(n for n in ("Orange Juice Bottle", "Banana", "Apple", "Coffee Cup")
                     if n not in order)
        poses = {n: table.scene.pose(n)[0] for n in placed}
        outcome = table.perform("place", extra, slot_xy=slots[order[0]])
        assert outcome.effects["placement"]["method"] == "no_room", outcome.effects
        assert not outcome.success and outcome.failure == "not_attempted"
        assert not outcome.effects["grasped"]
        assert all(np.linalg.norm(np.subtract(table.scene.pose(n)[0], poses[n])) < 0.005
                   for n in placed)


def test_without_a_slot_the_executor_finds_room_or_picks_nothing_up():
    specs, tray = _breakfast()
    with Tabletop(list(specs.values()), tray, reachable=HANDLED, snapshots=False) as table:
        placed = []
        for name in ("Cereal Bowl", "Honey", "Butter"):
            outcome = table.perform("place", name)
            if outcome.effects["placement"]["method"] == "no_room":
                # Nothing fits: refused before the grasp, the object left where it stood.
                assert not outcome.success and outcome.failure == "not_attempted"
                assert not outcome.effects["grasped"]
                continue
            assert outcome.effects["placement"]["method"] == "heuristic"
            assert outcome.success, (name, outcome.reason)
            placed.append(name)
            assert _overlaps(table, placed) == []
        assert len(placed) >= 2


def test_a_planned_slot_something_now_occupies_is_given_up_for_a_free_point():
    specs, tray = _breakfast()
    with Tabletop(list(specs.values()), tray, reachable=HANDLED, snapshots=False) as table:
        first = table.perform("place", "Butter", slot_xy=(0.0, 0.0))
        assert first.success and first.effects["placement"]["method"] == "planned"
        # A plan made before the butter was there sends the honey to the same slot.
        second = table.perform("place", "Honey", slot_xy=(0.0, 0.0))
        placement = second.effects["placement"]
        assert placement["method"] == "heuristic" and placement["instead_of"] == [0.0, 0.0]
        assert second.success, second.reason
        assert _overlaps(table, ["Butter", "Honey"]) == []
        assert {"Butter", "Honey"} <= set(table.observe()["on_tray"])
        assert second.effects["surface"] == "tray" and len(second.effects["placed_at"]) == 2


def test_a_put_down_on_the_table_goes_where_past_placements_of_its_shape_went():
    specs, tray = _breakfast()
    # Past successful placements of cuboids on the table, near world (0.64, 0.45) (the table
    # frame's origin is at world (0.95, 0)).
    from learning.placement import fits
    from sim.surfaces import reach_of
    from sim.tabletop import REACH_BAND

    rng = np.random.default_rng(0)
    with Tabletop(list(specs.values()), tray, reachable=HANDLED, snapshots=False) as table:
        nearest = table.place_point("Butter", "table", away=0.15, band=REACH_BAND)
        assert nearest["method"] == "heuristic" and nearest["placements"] == 0
        here = table.scene.pose("Butter")[0][:2]
        assert 0.15 <= np.hypot(*(np.asarray(nearest["world"]) - here)) < 0.25
        # A free point far from that one, within the band: where cuboids went before.
        surface, grid = map_of(table, "table", exclude=("Butter",))
        x, y = grid.centres()
        wx, wy = surface.centre[0] + x, surface.centre[1] + y
        room = fits(grid, reach_of(table.specs["Butter"], surface)) & \
            (wx >= REACH_BAND[0]) & (wx <= REACH_BAND[1]) & \
            (np.hypot(wx - nearest["world"][0], wy - nearest["world"][1]) > 0.1) & \
            (np.hypot(wx - here[0], wy - here[1]) > 0.2)
        assert room.any()
        j, i = np.argwhere(room)[len(np.argwhere(room)) // 2]
        target = (float(x[j, i]), float(y[j, i]))
        table.placements[("table", "cuboid")] = [
            tuple(p) for p in rng.normal(target, 0.005, size=(10, 2))]
        learned = table.place_point("Butter", "table", away=0.15, band=REACH_BAND)
        assert learned["method"] == "learned" and learned["placements"] == 10
        assert np.hypot(learned["point"][0] - target[0], learned["point"][1] - target[1]) < 0.02
