"""The tray's room packed: rectangles that never overlap, fixed ones respected, and plans
whose towers stand in the places packed for them."""

from __future__ import annotations

import itertools

import pytest

from planner.engines import ENGINES
from planner.packing import MARGIN, pack
from planner.task import Item, Layout, Prediction, TrayTask
from planner.tray import plan_tray


def _rect(centre, reach):
    x, y = centre
    return (x - reach[0] - MARGIN, y - reach[2] - MARGIN, x + reach[1] + MARGIN,
            y + reach[3] + MARGIN)


def _apart(a, b) -> bool:
    return a[2] <= b[0] + 1e-9 or b[2] <= a[0] + 1e-9 or a[3] <= b[1] + 1e-9 \
        or b[3] <= a[1] + 1e-9


def _inside(rect, size) -> bool:
    return (rect[0] >= -size[0] / 2 - 1e-9 and rect[2] <= size[0] / 2 + 1e-9
            and rect[1] >= -size[1] / 2 - 1e-9 and rect[3] <= size[1] / 2 + 1e-9)


def test_packed_rectangles_stay_on_the_tray_and_apart():
    size = (0.45, 0.32)
    reaches = {f"o{i}": r for i, r in enumerate([
        (0.06, 0.06, 0.03, 0.03), (0.045, 0.045, 0.102, 0.045), (0.06, 0.06, 0.1, 0.1),
        (0.08, 0.08, 0.138, 0.08), (0.06, 0.06, 0.04, 0.04)])}
    centres = pack(size, reaches)
    assert centres is not None and set(centres) == set(reaches)
    rects = {n: _rect(centres[n], reaches[n]) for n in reaches}
    assert all(_inside(r, size) for r in rects.values())
    assert all(_apart(rects[a], rects[b]) for a, b in itertools.combinations(rects, 2))
    # An asymmetric reach (a rim grasp's outer finger): the object's centre is off the
    # rectangle's centre by half the difference.
    one = pack(size, {"bowl": (0.138, 0.08, 0.08, 0.08)})
    assert one is not None
    assert _inside(_rect(one["bowl"], (0.138, 0.08, 0.08, 0.08)), size)


def test_what_does_not_fit_is_refused_and_fixed_rectangles_are_kept_clear():
    size = (0.40, 0.20)
    square = (0.05, 0.05, 0.05, 0.05)      # 12 × 12 cm with the margins
    assert pack(size, {"a": square, "b": square}) is not None
    assert pack(size, {n: square for n in "abcdefghi"}) is None   # 9 × 144 > 800 cm²
    fixed = {"there": ((0.0, 0.0), (0.04, 0.04, 0.04, 0.04))}
    centres = pack(size, {"a": square, "b": square}, fixed)
    assert centres is not None
    there = _rect((0.0, 0.0), (0.04, 0.04, 0.04, 0.04))
    assert all(_apart(_rect(c, square), there) for c in centres.values())
    # The middle taken (10 cm), 15 cm are left either side: not room for 18 cm.
    assert pack(size, {"wide": (0.08, 0.08, 0.05, 0.05)}, fixed) is None


CUP, BOTTLE, APPLE, HONEY = "Coffee Cup", "Orange Juice Bottle", "Apple", "Honey"
REACH = {CUP: (0.045, 0.045, 0.102, 0.045), BOTTLE: (0.06, 0.06, 0.033, 0.033),
         APPLE: (0.06, 0.06, 0.04, 0.04), HONEY: (0.06, 0.06, 0.03, 0.03)}


def _task(tray, layout=Layout()):
    items = tuple(Item(n, (r[0] + r[1], r[2] + r[3]), reach=r) for n, r in REACH.items())
    p = {}
    for name in REACH:
        p[("carry", name, None)] = Prediction("carry", name, None, 0.9)
        p[("place", name, None)] = Prediction("place", name, None, 0.8)
    p[("insert", BOTTLE, CUP, )] = Prediction("insert", BOTTLE, CUP, 0.7)
    p[("stack", APPLE, HONEY)] = Prediction("stack", APPLE, HONEY, 0.6)
    return TrayTask(items, p, tray=tray, room="packed", layout=layout)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_roomy_tray_takes_every_object_in_its_own_place(engine):
    plan = plan_tray(_task((0.45, 0.32)), engine=engine)
    assert plan.status == "solved" and plan.validated
    places = {s.tool: s.slot_xy for s in plan.steps if s.action == "place"}
    assert set(places) == set(REACH) == set(plan.handled)
    rects = [_rect(xy, REACH[n]) for n, xy in places.items()]
    assert all(_inside(r, (0.45, 0.32)) for r in rects)
    assert all(_apart(a, b) for a, b in itertools.combinations(rects, 2))
    # In two rows, the far one (larger y) is filled first.
    ys = [s.slot_xy[1] for s in plan.steps if s.action == "place"]
    assert len(set(ys)) > 1 and ys == sorted(ys, reverse=True)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_small_tray_builds_the_towers_packed_for_it(engine):
    # 30 × 17 cm: the cup's rectangle (11 × 16.7 cm with its margins, 14 cm wide with the
    # bottle released in it) beside one 14 cm column of the others: not room for all four.
    plan = plan_tray(_task((0.30, 0.17)), engine=engine)
    assert plan.status == "solved" and plan.validated
    rests = [s for s in plan.steps if s.action in ("place", "stack", "insert")]
    assert sorted(s.tool for s in rests) == sorted(plan.handled) == sorted(REACH)
    assert any(s.action in ("stack", "insert") for s in rests)
    assert len(plan.slots) < len(plan.handled)
    # Each tower stands in its rectangle, which holds its widest member.
    below = {s.tool: s.affected for s in rests if s.affected}
    towers = {}
    for s in rests:
        base = s.tool
        while base in below:
            base = below[base]
        towers.setdefault(base, []).append(s.tool)
    where = {s.tool: s.slot_xy for s in rests if s.action == "place"}
    rects = []
    for base, members in towers.items():
        reach = tuple(max(v) for v in zip(*(REACH[m] for m in members)))
        rects.append(_rect(where[base], reach))
    assert all(_inside(r, (0.30, 0.17)) for r in rects)
    assert all(_apart(a, b) for a, b in itertools.combinations(rects, 2))
    # The towers are built one after the other, the farthest from the robot (largest y)
    # first: the arm never comes down behind one it has built.
    order = []
    for s in rests:
        base = s.tool
        while base in below:
            base = below[base]
        if not order or order[-1] != base:
            order.append(base)
    assert len(order) == len(towers)
    assert [where[b][1] for b in order] == sorted((where[b][1] for b in order), reverse=True)


def test_a_replan_packs_around_what_stands_on_the_tray():
    layout = Layout(on_tray=(CUP,), positions={CUP: (0.0, 0.0)})
    plan = plan_tray(_task((0.45, 0.32), layout))
    assert plan.status == "solved"
    cup = _rect((0.0, 0.0), REACH[CUP])
    for step in plan.steps:
        if step.action == "place":
            assert _apart(_rect(step.slot_xy, REACH[step.tool]), cup)
    assert CUP in plan.already and CUP not in plan.handled


def test_a_replan_keeps_clear_of_what_overhangs_a_base_on_the_tray():
    # A 30 cm board rests on the cup in the middle of a 40 × 12 cm tray: its tower takes
    # all but 4 cm either side, too little for a 10 cm rectangle (the cup alone would
    # leave 14 cm).
    items = (Item("cup", (0.09, 0.09)), Item("board", (0.30, 0.10)), Item("box", (0.08, 0.08)))
    layout = Layout(on_tray=("cup",), stacked={"board": "cup"}, positions={"cup": (0.0, 0.0)})
    p = {(a, "box", None): Prediction(a, "box", None, 0.9) for a in ("carry", "place")}
    plan = plan_tray(TrayTask(items, p, tray=(0.40, 0.12), room="packed", layout=layout))
    assert not plan.steps and [o.name for o in plan.left_out] == ["box"]
    assert "no room on the tray" in plan.left_out[0].reason


def test_when_the_area_allows_more_than_packs_the_cuts_are_bounded(monkeypatch):
    """Twelve equal 8 cm squares (with margins) on a 23.5 cm square tray: the area holds
    eight, the packing two by two, and every choice of eight is another set to cut off. The
    integer programme runs at most MAX_CUTS times; then the last choice is thinned until
    it packs (breakfast at trust 0.2 used to run 200 of them, 63 s)."""
    import planner.capacity as capacity

    half = 0.04 - MARGIN
    names = [f"block {k}" for k in range(12)]
    items = tuple(Item(n, (2 * half, 2 * half), reach=(half,) * 4) for n in names)
    p = {}
    for n in names:
        p[("carry", n, None)] = Prediction("carry", n, None, 0.9)
        p[("place", n, None)] = Prediction("place", n, None, 0.8)
    task = TrayTask(items, p, tray=(0.235, 0.235), room="packed", max_tower=1)
    calls = []
    solve = capacity.milp
    monkeypatch.setattr(capacity, "milp", lambda *a, **k: calls.append(1) or solve(*a, **k))
    fit = capacity.fitting(task, names, [], None)
    assert len(calls) <= capacity.MAX_CUTS
    assert len(fit.objects) == 4 and set(fit.towers) == fit.objects
    rects = [_rect(t.centre, t.reach) for t in fit.towers.values()]
    assert all(_inside(r, (0.235, 0.235)) for r in rects)
    assert all(_apart(a, b) for a, b in itertools.combinations(rects, 2))
