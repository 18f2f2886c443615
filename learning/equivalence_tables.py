"""The affordance equivalence operator's truth tables (paper 000, Tables 1 and 2).

Two affordances are compared element by element. An affordance seen from the actor's
perspective is (actor, object, action, effect) with the action in the actor's joint
space; from the object's perspective it is (object, action, effect) with the action in
the object's operational space, so the actor drops out. Each element is *same* or
*different*; the effects are *equivalent* when both configurations reach the effect with
a probability above the threshold θ (:mod:`learning.equivalence`). The row of the table
is then fixed, and its conclusion names the elements that differ:

- Table 1 (actor perspective, 16 rows): row = 1 + 8·[actor same] + 4·[object same]
  + 2·[action same] + [effects equivalent]. Rows 3, 4, 7 and 8 have different actors
  performing the same joint-space action, which the paper calls *inconsistent*: actors
  of different morphologies have different joint spaces. akg keeps that reading, with
  one refinement the paper's robots did not need: two actors of the *same* embodiment
  (a person teleoperating the PR2's arm, and the PR2) share a joint space, so for them
  these rows are consistent (``inconsistent`` is False and the reason says so).
- Table 2 (object perspective, 8 rows): row = 1 + 4·[object same] + 2·[action same]
  + [effects equivalent].
- In both, the last two rows compare a configuration with itself: a different effect is
  *impossible in a deterministic system* (row 15 / 7, a sign of noise or of a cause the
  variables do not hold), an equivalent one holds *due to determinism* (16 / 8).

Objects are the same when their perceptual features are equal (the paper: "two objects
with the same perceptual features are considered the same"), not when their names are.

Examples
--------
>>> pr2 = Element("pr2", "pr2-right-arm")
>>> toy = {"shape": "box", "colour": "blue"}
>>> a = Configuration(pr2, "pull", "toy", toy)
>>> b = Configuration(pr2, "push", "toy", toy)
>>> c = compare(a, b, equivalent=True, perspective="actor")
>>> c.row, c.conclusion
(14, 'action equivalence')
>>> compare(a, b, equivalent=True, perspective="object").row
6
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

from learning.errors import InvalidParameter

__all__ = ["PERSPECTIVES", "TABLE_1", "TABLE_2", "Element", "Configuration", "Comparison",
           "compare", "table_row"]

PERSPECTIVES = ("actor", "object")
Perspective = Literal["actor", "object"]


def _conclusion(differs: tuple[str, ...], equivalent: bool) -> str:
    if not differs:
        return "due to determinism" if equivalent else "impossible in deterministic systems"
    name = differs[0] if len(differs) == 1 else "(" + ", ".join(differs) + ")"
    return f"{name} {'equivalence' if equivalent else 'non-equivalence'}"


def _table(elements: tuple[str, ...]) -> dict[int, tuple[tuple[str, ...], bool, str]]:
    """Rows by number: (differing elements, effects equivalent, conclusion)."""
    rows = {}
    n = len(elements)
    for row in range(1, 2 ** (n + 1) + 1):
        bits = row - 1
        equivalent = bool(bits & 1)
        same = [bool(bits >> (n - i) & 1) for i in range(n)]
        differs = tuple(e for e, s in zip(elements, same, strict=True) if not s)
        # The paper names the differing elements in the order actor, object, action.
        rows[row] = (differs, equivalent, _conclusion(differs, equivalent))
    return rows


#: Table 1 of paper 000: actions relative to actors (joint space), 16 rows.
TABLE_1 = _table(("actor", "object", "action"))
#: Table 2 of paper 000: actions relative to objects (operational space), 8 rows.
TABLE_2 = _table(("object", "action"))


@dataclass(frozen=True)
class Element:
    """An actor by name, with the embodiment whose joint space its actions are in."""

    name: str
    embodiment: str = ""


@dataclass(frozen=True)
class Configuration:
    """An (actor, action, object) configuration; the object is its perceptual features."""

    actor: Element
    action: str
    object: str
    features: Mapping[str, str] = field(default_factory=dict)

    def same_object(self, other: Configuration) -> bool:
        return dict(self.features) == dict(other.features)


@dataclass(frozen=True)
class Comparison:
    """Where two configurations fall in a table, and what that row concludes."""

    table: int
    row: int
    differs: tuple[str, ...]
    equivalent: bool
    conclusion: str
    #: Different actors with the same joint-space action (Table 1 rows 3, 4, 7, 8).
    inconsistent: bool = False
    reason: str = ""


def table_row(*, actor_same: bool | None, object_same: bool, action_same: bool,
              equivalent: bool) -> int:
    """The row number of Table 1 (``actor_same`` given) or of Table 2 (``None``).

    >>> table_row(actor_same=False, object_same=True, action_same=False, equivalent=True)
    6
    >>> table_row(actor_same=None, object_same=False, action_same=True, equivalent=True)
    4
    """
    row = 1 + 2 * action_same + equivalent + 4 * object_same
    return row + 8 * actor_same if actor_same is not None else row


def compare(a: Configuration, b: Configuration, *, equivalent: bool,
            perspective: Perspective = "actor", resolve: bool = False) -> Comparison:
    """Classify a pair of configurations by the table of ``perspective``.

    From the object's perspective an action is its name (an operational-space action any
    actor may perform); from the actor's, it is the actor's own joint-space action, so the
    same name performed by actors of different embodiments is the inconsistent case.
    ``resolve``: classify that case as what it is in joint space, different actions
    (row 2 or 6 instead of 4 or 8), with the reason; for a caller that acts on the
    answer (a planner substituting an actor) rather than reporting the table.
    """
    if perspective not in PERSPECTIVES:
        raise InvalidParameter(f"perspective must be one of {', '.join(PERSPECTIVES)}",
                               field="perspective")
    object_same = a.same_object(b)
    action_same = a.action == b.action
    if perspective == "object":
        row = table_row(actor_same=None, object_same=object_same, action_same=action_same,
                        equivalent=equivalent)
        differs, _, conclusion = TABLE_2[row]
        return Comparison(2, row, differs, equivalent, conclusion)
    actor_same = a.actor.name == b.actor.name
    row = table_row(actor_same=actor_same, object_same=object_same, action_same=action_same,
                    equivalent=equivalent)
    differs, _, conclusion = TABLE_1[row]
    inconsistent, reason = False, ""
    if not actor_same and action_same:
        shared = bool(a.actor.embodiment) and a.actor.embodiment == b.actor.embodiment
        inconsistent = not shared
        reason = (f"{a.actor.name} and {b.actor.name} share the embodiment "
                  f"{a.actor.embodiment}, so one joint-space {a.action} is theirs alike"
                  if shared else
                  f"{a.actor.name} and {b.actor.name} have different joint spaces, so "
                  f"they cannot perform the same joint-space {a.action}")
    if inconsistent and resolve:
        row = table_row(actor_same=False, object_same=object_same, action_same=False,
                        equivalent=equivalent)
        differs, _, conclusion = TABLE_1[row]
        return Comparison(1, row, differs, equivalent, conclusion, False,
                          reason + "; in joint space these are different actions")
    return Comparison(1, row, differs, equivalent, conclusion, inconsistent, reason)
