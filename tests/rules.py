"""Ground-truth labels for tests, from a rule written here (not from the bundled data).

Until the simulator's calibration provides ground truth, tests that need to know which
object affords what ask these rules. They are plausible for a PR2 but are test fixtures.
"""

from __future__ import annotations

ORDER = {"size": ["small", "medium", "large"], "weight": ["light", "medium", "heavy"]}


def _rank(properties, category):
    return ORDER[category].index(properties[category])


def carry(tool) -> bool:
    return tool["weight"] in ("light", "medium") and tool["size"] in ("small", "medium")


def place(tool) -> bool:
    return carry(tool) and tool["shape"] != "sphere"


def stack(tool, affected) -> bool:
    return (carry(tool) and affected["shape"] not in ("sphere",)
            and affected["concavity"] in ("none", "low")
            and _rank(tool, "size") <= _rank(affected, "size"))


def insert(tool, affected) -> bool:
    return (carry(tool) and affected["concavity"] in ("medium", "high")
            and _rank(tool, "size") < _rank(affected, "size"))


RULES = {"carry": carry, "place": place, "stack": stack, "insert": insert}


def outcome(affordance: str, tool, affected=None) -> bool:
    rule = RULES[affordance]
    return rule(tool) if affected is None else rule(tool, affected)
