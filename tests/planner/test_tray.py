"""The tray planner on a catalog of small problems whose answers are known by hand."""

from __future__ import annotations

from dataclasses import replace

import pytest

from learning.errors import InvalidParameter
from planner.engines import ENGINES, parse_pddl, solve
from planner.slots import slot_centres
from planner.task import Item, Layout, Prediction, TrayTask, select
from planner.tray import plan_tray

CUP, BOTTLE, APPLE, HONEY, BREAD = "Coffee Cup", "Orange Juice Bottle", "Apple", "Honey", "Bread"
FOOTPRINTS = {CUP: (0.09, 0.09), BOTTLE: (0.065, 0.065), APPLE: (0.08, 0.08),
              HONEY: (0.06, 0.06), BREAD: (0.3, 0.12)}


def predictions(**pairs: float) -> dict:
    """Everything but the bread carried and placed; ``pairs`` like ``stack=...``."""
    out = {}

    def add(affordance, tool, affected, certainty, why=""):
        out[(affordance, tool, affected)] = Prediction(affordance, tool, affected, certainty, why)

    for name in (CUP, BOTTLE, APPLE, HONEY):
        add("carry", name, None, 0.9)
        add("place", name, None, 0.8)
    add("carry", BREAD, None, 0.05, "size=large is rejected by 95% of model weight")
    add("place", BREAD, None, 0.05)
    add("insert", BOTTLE, CUP, pairs.get("insert", 0.7))
    add("stack", APPLE, HONEY, pairs.get("stack", 0.5))
    return out


def task(slots=None, trust=0.33, **kwargs) -> TrayTask:
    items = tuple(Item(n, fp) for n, fp in FOOTPRINTS.items())
    return TrayTask(items, predictions(**kwargs.pop("pairs", {})), trust=trust, slots=slots,
                    **kwargs)


def actions(plan):
    return [(s.action, s.tool, s.affected) for s in plan.steps]


@pytest.mark.parametrize("engine", ENGINES)
def test_enough_slots_places_everything_it_can_handle_and_explains_the_bread(engine):
    plan = plan_tray(task(), engine=engine)
    assert plan.status == "solved" and plan.validated
    assert sorted(plan.handled) == sorted([CUP, BOTTLE, APPLE, HONEY])
    assert {s.tool for s in plan.steps if s.action == "place"} == set(plan.handled)
    [bread] = plan.left_out
    assert bread.name == BREAD and "size=large is rejected by 95% of model weight" in bread.reason
    assert "below the trust 0.33" in bread.reason and bread.cause == "carry"


@pytest.mark.parametrize("engine", ENGINES)
def test_two_slots_force_the_stack_and_the_insert(engine):
    plan = plan_tray(task(slots=2), engine=engine)
    assert plan.status == "solved" and plan.validated
    assert ("stack", APPLE, HONEY) in actions(plan)
    assert ("insert", BOTTLE, CUP) in actions(plan)
    placed = [s for s in plan.steps if s.action == "place"]
    assert sorted(s.tool for s in placed) == sorted([CUP, HONEY])
    assert len({s.slot for s in placed}) == 2
    # Every step names the prediction it relies on, with its certainty.
    for step in plan.steps:
        [p] = step.relies_on
        expected = {"pick": "carry", "carry": "carry"}.get(step.action, step.action)
        assert p.affordance == expected and p.tool == step.tool and 0 <= p.certainty <= 1
    stack = next(s for s in plan.steps if s.action == "stack")
    assert stack.relies_on[0].certainty == 0.5 and stack.relies_on[0].affected == HONEY
    # A base is on the tray before anything goes onto it.
    order = actions(plan)
    assert order.index(("place", HONEY, None)) < order.index(("stack", APPLE, HONEY))
    assert order.index(("place", CUP, None)) < order.index(("insert", BOTTLE, CUP))


@pytest.mark.parametrize("engine", ENGINES)
def test_one_slot_for_everything_is_unsolvable_and_says_why(engine):
    plan = plan_tray(task(slots=1, partial=False), engine=engine)
    assert plan.status == "unsolvable" and not plan.steps
    assert any("can rest only directly on the tray" in r and "1 free slot" in r
               for r in plan.reasons)


@pytest.mark.parametrize("engine", ENGINES)
def test_one_slot_takes_the_largest_set_that_fits_and_leaves_the_rest_for_want_of_room(engine):
    plan = plan_tray(task(slots=1), engine=engine)
    assert plan.status == "solved" and plan.validated
    # Two towers of two would need two slots: the cup with the bottle inside (0.8 + 0.7)
    # outweighs the honey with the apple on it (0.8 + 0.5).
    assert sorted(plan.handled) == sorted([CUP, BOTTLE])
    assert ("insert", BOTTLE, CUP) in actions(plan)
    left = {o.name: o.reason for o in plan.left_out}
    assert set(left) == {BREAD, HONEY, APPLE}
    assert left[APPLE].startswith("no room on the tray: the 1 free slot")
    assert {o.name: o.cause for o in plan.left_out} == {BREAD: "carry", HONEY: "room",
                                                       APPLE: "room"}
    assert "stack on Honey" in left[APPLE] and "place in a free slot" in left[APPLE]


def _chain(max_tower=3, **certainties) -> TrayTask:
    """Three blocks; only the bottom one can be placed; stacks given by ``a_on_b=...``."""
    items = tuple(Item(n, (0.05, 0.05)) for n in "abc")
    preds = {(a, n, None): Prediction(a, n, None, 0.9 if a == "carry" or n == "a" else 0.0)
             for n in "abc" for a in ("carry", "place")}
    for key, c in certainties.items():
        tool, _, base = key.split("_")
        preds[("stack", tool, base)] = Prediction("stack", tool, base, c)
    return TrayTask(items, preds, slots=1, max_tower=max_tower)


def test_a_tower_on_one_slot_and_no_tower_without_a_slot():
    plan = plan_tray(_chain(b_on_a=0.9, c_on_b=0.9))
    assert plan.status == "solved" and sorted(plan.handled) == ["a", "b", "c"]
    assert [s for s in actions(plan) if s[0] == "stack"] == [("stack", "b", "a"),
                                                             ("stack", "c", "b")]
    # b and c could rest on each other, but nothing holds them up: a cycle is no tower.
    plan = plan_tray(_chain(b_on_c=0.9, c_on_b=0.9))
    assert plan.handled == ("a",) and {o.name for o in plan.left_out} == {"b", "c"}
    # Two objects want the one top: the more certain stack wins.
    plan = plan_tray(_chain(b_on_a=0.5, c_on_a=0.8))
    assert sorted(plan.handled) == ["a", "c"]


@pytest.mark.parametrize("engine", ENGINES)
def test_towers_stay_within_max_tower(engine):
    # By default two objects a tower: the predictions are of one object on another that
    # rests on the table, so c does not go onto b on a.
    plan = plan_tray(_chain(max_tower=2, b_on_a=0.9, c_on_b=0.9), engine=engine)
    assert plan.status == "solved" and plan.validated and sorted(plan.handled) == ["a", "b"]
    [c] = plan.left_out
    assert c.name == "c" and "in towers of at most 2 objects" in c.reason
    # Even when every object is required, the search cannot stack above the top level.
    chain = _chain(max_tower=2, b_on_a=0.9, c_on_b=0.9)
    strict = plan_tray(replace(chain, partial=False), engine=engine)
    assert strict.status == "unsolvable"
    # A tower already two high on the tray takes nothing more.
    layout = Layout(on_tray=("a",), stacked={"b": "a"})
    plan = plan_tray(replace(chain, layout=layout), engine=engine)
    assert plan.steps == [] and [o.name for o in plan.left_out] == ["c"]
    with pytest.raises(InvalidParameter):
        TrayTask((), {}, max_tower=0)


def test_trust_decides_the_predicates():
    # The stack vote is 0.5: trusted at 0.33, not at 0.6, so two slots no longer suffice.
    assert plan_tray(task(slots=2, trust=0.6, partial=False)).status == "unsolvable"
    plan = plan_tray(task(slots=3, trust=0.6))
    assert plan.status == "solved" and ("stack", APPLE, HONEY) not in actions(plan)


def test_an_object_that_can_only_be_stacked_needs_its_base_handled():
    preds = predictions()
    preds[("place", APPLE, None)] = Prediction("place", APPLE, None, 0.1)
    preds[("carry", HONEY, None)] = Prediction("carry", HONEY, None, 0.1)   # the base stays
    items = tuple(Item(n, fp) for n, fp in FOOTPRINTS.items())
    selection = select(TrayTask(items, preds))
    left = {o.name: o.reason for o in selection.left_out}
    assert set(left) == {BREAD, HONEY, APPLE}
    assert "nothing it could be stacked on or inserted into" in left[APPLE]
    assert {o.name: o.cause for o in selection.left_out} == {BREAD: "carry", HONEY: "carry",
                                                            APPLE: "place"}


def test_blocked_actions_are_not_planned():
    blocked = frozenset({("stack", APPLE, HONEY)})
    plan = plan_tray(task(slots=3, blocked=blocked))
    assert plan.status == "solved" and ("stack", APPLE, HONEY) not in actions(plan)
    assert plan_tray(task(slots=2, blocked=blocked, partial=False)).status == "unsolvable"


def test_replanning_starts_from_the_observed_layout():
    # The cup is already on the tray with the bottle in it; the apple fell off the table.
    layout = Layout(on_tray=(CUP,), inside={BOTTLE: CUP}, away=(APPLE,))
    plan = plan_tray(task(slots=2, layout=layout))
    assert plan.status == "solved"
    assert set(plan.already) == {CUP, BOTTLE}
    assert {o.name: o.cause for o in plan.left_out} == {BREAD: "carry", APPLE: "away"}
    assert actions(plan) == [("pick", HONEY, None), ("carry", HONEY, None),
                             ("place", HONEY, None)]
    assert plan.steps[-1].slot == 1          # slot 0 holds the cup


def test_nothing_to_do_is_a_valid_empty_plan():
    layout = Layout(on_tray=(CUP, HONEY), inside={BOTTLE: CUP}, stacked={APPLE: HONEY})
    plan = plan_tray(task(slots=2, layout=layout))
    assert plan.status == "solved" and plan.steps == [] and plan.validated


@pytest.mark.parametrize("engine", ENGINES)
def test_the_pddl_parses_back_and_solves_to_a_valid_plan(engine):
    plan = plan_tray(task(slots=2))
    problem = parse_pddl(plan.domain_pddl, plan.problem_pddl)
    solution = solve(problem, engine=engine)
    assert solution.status == "solved" and solution.validated
    steps = {(action, args[:2]) for action, args in solution.actions}
    assert ("stack", ("apple", "honey")) in steps
    assert ("insert", ("orange-juice-bottle", "coffee-cup")) in steps


def _big(n: int) -> TrayTask:
    items = tuple(Item(f"block {i}", (0.05, 0.05)) for i in range(n))
    preds = {}
    for i in range(n):
        preds[("carry", f"block {i}", None)] = Prediction("carry", f"block {i}", None, 0.9)
        preds[("place", f"block {i}", None)] = Prediction("place", f"block {i}", None, 0.9)
        for j in range(n):
            if i != j:
                preds[("stack", f"block {i}", f"block {j}")] = Prediction(
                    "stack", f"block {i}", f"block {j}", 0.9)
    return TrayTask(items, preds, slots=3)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_planner_out_of_time_answers_timeout(engine):
    plan = plan_tray(_big(40), engine=engine, timeout=0.01)
    assert plan.status == "timeout" and not plan.steps
    assert "within 0.01 s" in plan.reasons[0]


def test_derived_slots_fit_the_largest_placeable_footprint():
    tray = (0.45, 0.32)
    # 9 cm × 9 cm objects: 11 cm cells (1 cm margin all round), 4 × 2 on the tray.
    assert len(slot_centres(tray, [Item("a", (0.09, 0.09))])) == 8
    # A 20 × 16 cm bowl next to them: 22 × 18 cm cells, 2 × 1.
    centres = slot_centres(tray, [Item("a", (0.09, 0.09)), Item("b", (0.16, 0.2))])
    assert len(centres) == 2
    assert all(abs(x) + 0.11 <= 0.225 + 1e-9 and abs(y) + 0.09 <= 0.16 + 1e-9
               for x, y in centres)
    assert len(slot_centres(tray, [], 5)) == 5 and slot_centres(tray, [], 0) == []
