"""The tray domain and problem in unified-planning, from a :class:`planner.task.TrayTask`.

Types: ``item``, ``container - item`` (anything the robot is trusted to insert something
into), ``surface`` (the table and the tray), ``slot`` (a free cell of the tray).

Fluents: ``on ?o ?s`` (resting on a surface), ``on-tray ?o`` (on the tray, stacked on
something on it, or inside something on it: the goal), ``holding ?o``, ``hand-empty``,
``carried ?o`` (held over the tray), ``clear ?o`` (nothing on or in it), ``empty ?c``,
``slot-free ?s``, ``stacked ?t ?a``, ``in ?t ?c``; and the learned predicates, static:
``can-carry ?o``, ``can-place ?o``, ``can-stack ?t ?a``, ``can-insert ?t ?c``, true where
the vote reaches the task's trust; and ``fits ?o ?s``, static: the slot has room for it
(every free slot for every object with equal cells; with the tray's room packed, each slot
is the place packed for one tower's base, and a stack or an insert onto a tower's object
is kept only for the objects packed into that tower).

Actions: ``pick ?o`` (from the table), ``carry ?o`` (to the tray; needs ``can-carry``),
``place ?o ?s`` (into a free slot; ``can-place``), ``stack ?t ?a`` (onto a clear object on
the tray; ``can-stack``), ``insert ?t ?c`` (into an empty container on the tray;
``can-insert``). Positive preconditions only (STRIPS with types), so every PDDL planner
accepts the domain.

Towers of at most ``max_tower`` objects (the task's): objects ``level-0`` ... of type
``level``, ``at-level ?o ?l`` (a placed object is at ``level-0``) and the static
``next-level ?l ?m``; stack and insert take the affected object's level and the next one
(``stack ?t ?a ?l ?m``), so nothing goes above the top level. Without a limit the domain
has no levels.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from unified_planning.shortcuts import (
    BoolType,
    Fluent,
    InstantaneousAction,
    Object,
    Problem,
    UserType,
)

from planner.engines import serialised
from planner.task import PAIR_AFFORDANCES, Selection, TrayTask, select

__all__ = ["Built", "build", "pddl_name"]

_ITEM = UserType("item")
_CONTAINER = UserType("container", _ITEM)
_SURFACE = UserType("surface")
_SLOT = UserType("slot")
_LEVEL = UserType("level")


def _fluents() -> dict[str, Fluent]:
    o, t, a, c, s = ("o", _ITEM), ("t", _ITEM), ("a", _ITEM), ("c", _CONTAINER), ("s", _SLOT)
    spec = {
        "on": [o, ("s", _SURFACE)], "on-tray": [o], "holding": [o], "hand-empty": [],
        "carried": [o], "clear": [o], "empty": [c], "slot-free": [s], "stacked": [t, a],
        "in": [t, c], "can-carry": [o], "can-place": [o], "can-stack": [t, a],
        "can-insert": [t, c], "at-level": [o, ("l", _LEVEL)],
        "next-level": [("l", _LEVEL), ("m", _LEVEL)], "fits": [o, s]}
    return {name: Fluent(name, BoolType(), **dict(params)) for name, params in spec.items()}


def _actions(f: dict[str, Fluent], table: Object, tray: Object,
             ground: Object | None = None) -> list[InstantaneousAction]:
    """The five actions; with ``ground`` (the lowest level), towers count levels."""
    pick = InstantaneousAction("pick", o=_ITEM)
    o = pick.parameter("o")
    for pre in (f["hand-empty"](), f["on"](o, table), f["clear"](o)):
        pick.add_precondition(pre)
    pick.add_effect(f["holding"](o), True)
    pick.add_effect(f["hand-empty"](), False)
    pick.add_effect(f["on"](o, table), False)

    carry = InstantaneousAction("carry", o=_ITEM)
    o = carry.parameter("o")
    carry.add_precondition(f["holding"](o))
    carry.add_precondition(f["can-carry"](o))
    carry.add_effect(f["carried"](o), True)

    def release(action, obj):
        action.add_precondition(f["carried"](obj))
        action.add_effect(f["carried"](obj), False)
        action.add_effect(f["holding"](obj), False)
        action.add_effect(f["hand-empty"](), True)
        action.add_effect(f["on-tray"](obj), True)

    place = InstantaneousAction("place", o=_ITEM, s=_SLOT)
    o, s = place.parameter("o"), place.parameter("s")
    release(place, o)
    place.add_precondition(f["can-place"](o))
    place.add_precondition(f["slot-free"](s))
    place.add_precondition(f["fits"](o, s))
    place.add_effect(f["slot-free"](s), False)
    place.add_effect(f["on"](o, tray), True)
    if ground is not None:
        place.add_effect(f["at-level"](o, ground), True)

    def rise(action, upper, lower):
        """One level above ``lower``: only when there is a level above it."""
        if ground is None:
            return
        l, m = action.parameter("l"), action.parameter("m")
        action.add_precondition(f["at-level"](lower, l))
        action.add_precondition(f["next-level"](l, m))
        action.add_effect(f["at-level"](upper, m), True)

    rising = {} if ground is None else {"l": _LEVEL, "m": _LEVEL}
    stack = InstantaneousAction("stack", t=_ITEM, a=_ITEM, **rising)
    t, a = stack.parameter("t"), stack.parameter("a")
    release(stack, t)
    for pre in (f["can-stack"](t, a), f["on-tray"](a), f["clear"](a)):
        stack.add_precondition(pre)
    stack.add_effect(f["stacked"](t, a), True)
    stack.add_effect(f["clear"](a), False)
    rise(stack, t, a)

    insert = InstantaneousAction("insert", t=_ITEM, c=_CONTAINER, **rising)
    t, c = insert.parameter("t"), insert.parameter("c")
    release(insert, t)
    for pre in (f["can-insert"](t, c), f["on-tray"](c), f["empty"](c), f["clear"](c)):
        insert.add_precondition(pre)
    insert.add_effect(f["in"](t, c), True)
    insert.add_effect(f["empty"](c), False)
    insert.add_effect(f["clear"](c), False)
    insert.add_effect(f["clear"](t), False)
    rise(insert, t, c)
    return [pick, carry, place, stack, insert]


def pddl_name(name: str, taken: set[str]) -> str:
    """A PDDL identifier for an object name (lower case, letters, digits and hyphens)."""
    base = re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "object"
    if not base[0].isalpha():
        base = f"o-{base}"
    candidate, n = base, 2
    while candidate in taken or candidate in _RESERVED:
        candidate, n = f"{base}-{n}", n + 1
    taken.add(candidate)
    return candidate


_RESERVED = {"table", "tray", "object", "either", "and", "or", "not"}


@dataclass
class Built:
    """The problem and how its objects map to the task's."""

    problem: Problem
    selection: Selection
    names: dict[str, str]          # PDDL object name -> task object name (items)
    slots: list[tuple[float, float]]
    slot_names: list[str]


@serialised
def build(task: TrayTask, slots: list[tuple[float, float]], selection: Selection | None = None,
          *, name: str = "tray-task") -> Built:
    """The tray problem for ``task`` with ``slots`` cells (their centres, for the executor;
    the first ones hold what is already on the tray) and the objects of ``selection``
    (:func:`planner.task.select` of the task by default); the others are not in it."""
    selection = selection or select(task)
    f = _fluents()
    problem = Problem(name)
    for fluent in f.values():
        problem.add_fluent(fluent, default_initial_value=False)
    table, tray = Object("table", _SURFACE), Object("tray", _SURFACE)
    problem.add_objects([table, tray])
    levels = [] if task.max_tower is None else [
        Object(f"level-{k}", _LEVEL) for k in range(task.max_tower)]
    problem.add_objects(levels)
    for lower, upper in zip(levels, levels[1:]):
        problem.set_initial_value(f["next-level"](lower, upper), True)
    problem.add_actions(_actions(f, table, tray, levels[0] if levels else None))

    involved = [*selection.already, *selection.handled]
    taken: set[str] = set()
    containers = {b for a in selection.handled for b in involved
                  if a != b and task.holds("insert", a, b)}
    by_name = {}
    for item_name in involved:
        pddl = pddl_name(item_name, taken)
        by_name[item_name] = Object(pddl, _CONTAINER if item_name in containers else _ITEM)
    problem.add_objects(list(by_name.values()))
    layout = task.layout
    used = len(layout.on_tray)
    slot_objects = [Object(f"slot-{i + 1}", _SLOT) for i in range(len(slots))]
    problem.add_objects(slot_objects)
    for i, slot in enumerate(slot_objects):
        if i >= used:
            problem.set_initial_value(f["slot-free"](slot), True)
    problem.set_initial_value(f["hand-empty"](), True)
    covered = set(layout.stacked.values()) | set(layout.inside.values()) | set(layout.inside)
    for item_name, obj in by_name.items():
        if item_name not in covered:
            problem.set_initial_value(f["clear"](obj), True)
        if obj.type == _CONTAINER and item_name not in layout.inside.values():
            problem.set_initial_value(f["empty"](obj), True)
        if item_name in selection.already:
            problem.set_initial_value(f["on-tray"](obj), True)
            if item_name in layout.on_tray:
                problem.set_initial_value(f["on"](obj, tray), True)
        else:
            problem.set_initial_value(f["on"](obj, table), True)
            problem.add_goal(f["on-tray"](obj))
    for item_name, level in layout.levels().items():
        if levels and item_name in by_name and level < len(levels):
            problem.set_initial_value(f["at-level"](by_name[item_name], levels[level]), True)
    for upper, lower in layout.stacked.items():
        if upper in by_name and lower in by_name:
            problem.set_initial_value(f["stacked"](by_name[upper], by_name[lower]), True)
    for upper, lower in layout.inside.items():
        if upper in by_name and lower in by_name and by_name[lower].type == _CONTAINER:
            problem.set_initial_value(f["in"](by_name[upper], by_name[lower]), True)
    towers = dict(selection.towers)
    sized = list(towers)[:max(0, len(slot_objects) - used)] if towers else []
    for i, slot in enumerate(slot_objects[used:]):
        for item_name in selection.handled:
            if (item_name == sized[i]) if towers else True:
                problem.set_initial_value(f["fits"](by_name[item_name], slot), True)
    tower_of = {m: t for t in towers.values() for m in t.members}

    def room_on(tool: str, base: str) -> bool:
        """Onto a tower's object only what the packing put in that tower (its room was
        packed for those); onto what already stands on the tray, anything."""
        tower = tower_of.get(base)
        return tower is None or tool in tower.members

    for item_name in selection.handled:
        obj = by_name[item_name]
        if task.holds("carry", item_name):
            problem.set_initial_value(f["can-carry"](obj), True)
        if task.holds("place", item_name):
            problem.set_initial_value(f["can-place"](obj), True)
        for other in involved:
            if other == item_name:
                continue
            if not room_on(item_name, other):
                continue   # it would reach past the room packed for that tower
            if task.holds("stack", item_name, other):
                problem.set_initial_value(f["can-stack"](obj, by_name[other]), True)
            if other in containers and task.holds("insert", item_name, other):
                problem.set_initial_value(f["can-insert"](obj, by_name[other]), True)
    assert set(PAIR_AFFORDANCES) == {"stack", "insert"}
    names = {obj.name: item_name for item_name, obj in by_name.items()}
    return Built(problem, selection, names, list(slots), [s.name for s in slot_objects])
