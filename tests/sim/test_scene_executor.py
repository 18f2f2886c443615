"""Experiments in one persistent scene: what one experiment did stays done, and the next
experiment's set-up plan undoes what stands in its way before it is tried."""

from __future__ import annotations

import json

import pytest

from app.services.scene_executor import SceneExecutor
from sim.bodies import bodies_of
from tests.conftest import DATA_DIR



def test_a_stacked_tool_is_taken_down_before_the_next_experiment_uses_what_it_is_on():
    toy = json.loads((DATA_DIR / "environments" / "toy.json").read_text())
    bodies = bodies_of(toy["objects"])
    executor = SceneExecutor(dict(bodies.items()), snapshots=False)
    try:
        first = executor.execute("stack", "Red Cube", "Blue Cube")
        assert first.success, first.effects["reason"]
        assert first.effects["setup"]["steps"] == []
        assert executor.table.observe()["stacked"] == {"Red Cube": "Blue Cube"}
        # Carrying the blue cube needs the red cube off it first: the set-up plan does it.
        second = executor.execute("carry", "Blue Cube")
        setup = second.effects["setup"]
        assert setup["status"] == "solved"
        assert [(s["action"], s["object"], s["from"]) for s in setup["steps"]] == [
            ("unstack", "Red Cube", "Blue Cube"), ("put-down", "Red Cube", None)]
        assert setup["moves"] == [{"object": "Red Cube", "success": True, "failure": None}]
        assert second.success, second.effects["reason"]
        assert executor.table.observe()["stacked"] == {}
    finally:
        executor.close()
