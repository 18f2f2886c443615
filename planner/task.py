"""A tray task as the planner sees it: the objects, the learned predictions at a required
certainty, the tray's free slots and where things are now.

Which objects the plan takes on is decided here, before any search: an object is
*handled* when the robot is trusted to carry it and it has a way to rest on the tray:
placed on it directly, or stacked on / inserted into another handled object. The rest are
left out with the reason (the causal explanation of the prediction that fails), instead
of making the goal unsolvable.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from learning.errors import InvalidParameter
from learning.generation import check_threshold
from learning.voting import DEFAULT_THRESHOLD

__all__ = ["Item", "Layout", "Prediction", "TrayTask", "LeftOut", "Selection", "select",
           "clear_on_tray",
           "TRAY_SIZE", "PAIR_AFFORDANCES", "SINGLE_AFFORDANCES"]

#: The default tray (m): breakfast's tray, 45 × 32 cm.
TRAY_SIZE = (0.45, 0.32)
SINGLE_AFFORDANCES = ("carry", "place")
PAIR_AFFORDANCES = ("stack", "insert")


@dataclass(frozen=True)
class Item:
    """An object of the task: its name and horizontal footprint (m, x and y extents)."""

    name: str
    footprint: tuple[float, float]
    height: float = 0.0
    #: How far it and the hand releasing it reach from its centre on the tray (m, tray
    #: frame: −x, +x, −y, +y; :mod:`planner.packing`); half the footprint when not given.
    reach: tuple[float, float, float, float] | None = None
    #: How far its body alone reaches (the same frame); half the footprint when not given.
    body: tuple[float, float, float, float] | None = None

    def _half(self) -> tuple[float, float, float, float]:
        x, y = self.footprint
        return (x / 2, x / 2, y / 2, y / 2)

    def tray_reach(self) -> tuple[float, float, float, float]:
        return self.reach if self.reach is not None else self.body_reach()

    def body_reach(self) -> tuple[float, float, float, float]:
        return self.body if self.body is not None else self._half()


@dataclass(frozen=True)
class Prediction:
    """A learned affordance prediction (the vote ``POST /predictions`` gives) and why."""

    affordance: str
    tool: str
    affected: str | None
    certainty: float
    explanation: str = ""
    forced: bool = False    # set by a trust override, not by the vote

    def as_dict(self) -> dict:
        return {"affordance": self.affordance, "tool": self.tool, "affected": self.affected,
                "certainty": round(self.certainty, 6), "explanation": self.explanation,
                "forced": self.forced}


@dataclass(frozen=True)
class Layout:
    """Where the objects are when planning starts (all on the table by default): directly
    on the tray, stacked on another object, inside another, or out of reach."""

    on_tray: tuple[str, ...] = ()
    stacked: Mapping[str, str] = field(default_factory=dict)
    inside: Mapping[str, str] = field(default_factory=dict)
    away: tuple[str, ...] = ()
    #: Where the objects directly on the tray stand (tray frame, m), as observed; those
    #: without one are given a place by the packing as if they were still to be placed.
    positions: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def levels(self) -> dict[str, int]:
        """Each object resting on the tray and its level: 0 directly on it, one more for
        each object below it."""
        levels = {name: 0 for name in self.on_tray}
        changed = True
        while changed:
            changed = False
            for upper, lower in (*self.stacked.items(), *self.inside.items()):
                if lower in levels and upper not in levels:
                    levels[upper] = levels[lower] + 1
                    changed = True
        return levels

    def placed(self) -> set[str]:
        """Objects already resting on the tray (directly, stacked or inside)."""
        return set(self.levels())


@dataclass(frozen=True)
class TrayTask:
    """Put every object the robot can handle on the tray."""

    items: tuple[Item, ...]
    predictions: Mapping[tuple[str, str, str | None], Prediction]
    trust: float = DEFAULT_THRESHOLD
    tray: tuple[float, float] = TRAY_SIZE
    slots: int | None = None
    layout: Layout = field(default_factory=Layout)
    #: (affordance, tool, affected) the online affordance table filters out.
    blocked: frozenset[tuple[str, str, str | None]] = frozenset()
    #: True: the goal is the largest set of handled objects the tray can take (the rest are
    #: left out: no room). False: every handled object, or the plan is unsolvable.
    partial: bool = True
    #: Objects in one tower at most: one in a slot, the others stacked on or inserted into
    #: the one below; None for no limit. The default is what the predictions measure: a
    #: stack or an insert is learned (and calibrated) with the affected object resting on
    #: the table, so a third level relies on what no outcome ever showed.
    max_tower: int | None = 2
    #: Without ``slots``: "cells" (equal cells as large as the largest footprint to be
    #: placed, :mod:`planner.slots`) or "packed" (each tower's rectangle, packed on the tray
    #: beside what stands there, :mod:`planner.packing`).
    room: str = "cells"

    def __post_init__(self) -> None:
        check_threshold(self.trust, field="trust")
        names = [i.name for i in self.items]
        if len(set(names)) != len(names):
            raise InvalidParameter("object names must be unique", field="items")
        if self.slots is not None and self.slots < 0:
            raise InvalidParameter("slots must be ≥ 0", field="slots")
        if min(self.tray) <= 0:
            raise InvalidParameter("the tray needs a positive size", field="tray")
        if self.room not in ("cells", "packed"):
            raise InvalidParameter("room must be cells or packed", field="room")
        if self.max_tower is not None and self.max_tower < 1:
            raise InvalidParameter("max_tower must be ≥ 1", field="max_tower")

    def prediction(self, affordance: str, tool: str, affected: str | None = None
                   ) -> Prediction | None:
        return self.predictions.get((affordance, tool, affected))

    def holds(self, affordance: str, tool: str, affected: str | None = None) -> bool:
        """The learned predicate at the required certainty, unless the table filters it."""
        if (affordance, tool, affected) in self.blocked:
            return False
        p = self.prediction(affordance, tool, affected)
        return p is not None and p.certainty >= self.trust


@dataclass(frozen=True)
class LeftOut:
    name: str
    reason: str
    predictions: tuple[Prediction, ...] = ()
    #: Why, as a word: ``away`` (off the table), ``covered`` (something rests on it),
    #: ``carry`` / ``place`` (the prediction that fails), ``room`` (the tray is full).
    cause: str = "room"

    def as_dict(self) -> dict:
        return {"object": self.name, "cause": self.cause, "reason": self.reason,
                "predictions": [p.as_dict() for p in self.predictions]}


@dataclass(frozen=True)
class Selection:
    handled: tuple[str, ...]      # objects the goal puts on the tray (not there yet)
    already: tuple[str, ...]      # objects already resting on the tray
    left_out: tuple[LeftOut, ...]
    #: With the tray's room packed: each tower's base -> its :class:`planner.capacity.Tower`.
    towers: Mapping[str, Any] = field(default_factory=dict)


def _rests_on(task: TrayTask, name: str, bases: set[str]) -> bool:
    if task.holds("place", name):
        return True
    return any(task.holds(a, name, b) for a in PAIR_AFFORDANCES for b in bases if b != name)


def select(task: TrayTask, free_slots: int | None = None, *, packed: bool = False
           ) -> Selection:
    """Which objects the plan puts on the tray, which are there already, and why the others
    are left out (a fixed point: a base must itself be handled or already on the tray).

    With ``free_slots`` (or ``packed``: the tray's room) and a partial task, only the
    largest set that fits on the tray (:func:`planner.capacity.fitting`) is kept; the
    others are left out for want of room. ``packed`` also places the towers (for a task
    that is not partial too: the plan's slots are where they go)."""
    layout = task.layout
    already = layout.placed()
    names = [i.name for i in task.items]
    left: dict[str, LeftOut] = {}
    for name in names:
        if name in already:
            continue
        if name in layout.away:
            left[name] = LeftOut(name, "out of the robot's reach (it fell off the table)",
                                 cause="away")
        elif (name in layout.stacked.values() or name in layout.inside.values()):
            left[name] = LeftOut(name, "something rests on it away from the tray",
                                 cause="covered")
        elif not task.holds("carry", name):
            p = task.prediction("carry", name)
            why = _why("carry", name, p, task)
            left[name] = LeftOut(name, why, (p,) if p else (), cause="carry")
    carriable = [n for n in names if n not in left and n not in already]
    # Grown from the tray up: what can be placed, then what can go on or into something
    # already reached (a base must itself reach the tray).
    candidates = {n for n in carriable if task.holds("place", n)}
    grown = True
    while grown:
        grown = False
        for name in carriable:
            if name not in candidates and _rests_on(task, name, candidates | already):
                candidates.add(name)
                grown = True
    for name in carriable:
        if name not in candidates:
            p = task.prediction("place", name)
            reason = (_why("place", name, p, task) + "; and nothing it could be stacked on or "
                      "inserted into can be put on the tray")
            left[name] = LeftOut(name, reason, (p,) if p else (), cause="place")
    towers: dict = {}
    if (free_slots is not None and task.partial) or packed:
        from planner.capacity import fitting

        bases = clear_on_tray(task)
        fit = fitting(task, sorted(candidates), bases, None if packed else free_slots)
        towers = fit.towers
        if task.partial:
            for name in sorted(candidates - fit.objects):
                left[name] = LeftOut(name, _no_room(task, name, candidates | already,
                                                    None if packed else free_slots))
            candidates = fit.objects
    handled = tuple(n for n in names if n in candidates)
    return Selection(handled, tuple(n for n in names if n in already),
                     tuple(left[n] for n in names if n in left), towers)


def clear_on_tray(task: TrayTask) -> list[str]:
    """Objects already on the tray that can take one more on or in them (nothing on or in
    them, and below the tower's top level)."""
    layout = task.layout
    covered = set(layout.stacked.values()) | set(layout.inside.values()) | set(layout.inside)
    top = None if task.max_tower is None else task.max_tower - 1
    return [n for n, level in sorted(layout.levels().items())
            if n not in covered and (top is None or level < top)]


def _no_room(task: TrayTask, name: str, others: set[str], free_slots: int | None) -> str:
    options = sorted(f"{a} {'on' if a == 'stack' else 'into'} {b}"
                     for a in PAIR_AFFORDANCES for b in others - {name} if task.holds(a, name, b))
    ways = (["place in a free slot"] if task.holds("place", name) else []) + options
    towers = ("" if task.max_tower is None else
              f", in towers of at most {task.max_tower} object{'s' if task.max_tower != 1 else ''}")
    room = ("the tray's free room" if free_slots is None else
            f"the {free_slots} free slot{'s' if free_slots != 1 else ''}")
    return (f"no room on the tray: {room} "
            f"and the objects it could go on or into are taken by others the plan puts there"
            f"{towers} (it could {', '.join(ways)})")


def _why(affordance: str, name: str, p: Prediction | None, task: TrayTask) -> str:
    if (affordance, name, None) in task.blocked:
        return f"cannot {affordance}: the robot tried and the effect was undesired"
    if p is None:
        return f"no prediction of {affordance}"
    text = f"cannot {affordance}: certainty {p.certainty:.2f} is below the trust {task.trust:.2f}"
    return f"{text} ({p.explanation})" if p.explanation else text
