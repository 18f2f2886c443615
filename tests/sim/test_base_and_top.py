"""``base`` and ``top`` say what the simulator's bodies do (sim/embodiment.py). Every
bundled object is set on the PR2's table and given the strongest push an opening gripper
gives (``sim.primitives.RELEASE_PUSH``) across its long side: one whose base ``rolls``
rolls away (more than 5 cm, or turned more than ``sim.judge.ROLLED``, as the judge calls
``rolled_off``), a ``steady`` one stays. A 3 cm block let go on the middle of a ``level``
top with that push stays there; on an ``uneven`` top it rolls or slides off, unless the
top is at least twice as wide as the block (a wide oval holds it) or lower than the block
(it leans on it): those are said, not hidden."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pybullet_data
import pytest

from sim.bodies import build, spec_of
from sim.embodiment import base_of, derivations, top_of
from sim.judge import ROLLED, turned
from sim.primitives import RELEASE_PUSH
from sim.scene import TABLE_TOP
from tests.sim.conftest import bundled

pytestmark = pytest.mark.xdist_group("sim-base-and-top")

MOVED_M = 0.05
BLOCK_M = 0.03
PUSH = RELEASE_PUSH[1]


@pytest.fixture(scope="module")
def table():
    client = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=client)
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    pb.loadURDF("table/table.urdf", [0.95, 0, 0], physicsClientId=client)
    yield client
    pb.disconnect(client)


def _settle(client: int, seconds: float) -> None:
    for _ in range(int(240 * seconds)):
        pb.stepSimulation(physicsClientId=client)


def _body(client: int, name: str) -> tuple[int, object]:
    o = bundled()[name]
    spec = spec_of(name, o["properties"], o["attributes"])
    body = build(spec, (0.95, 0.0, TABLE_TOP + spec.dimensions[2] / 2 + 0.002), client)
    _settle(client, 0.5)
    return body, spec


def _push(client: int, body: int, heading: float) -> None:
    pb.resetBaseVelocity(body, [PUSH * math.cos(heading), PUSH * math.sin(heading), 0],
                         [0, 0, 0], physicsClientId=client)


def _across(spec) -> float:
    """The heading across the body's long horizontal side (a lying pole rolls that way)."""
    return math.pi / 2 if spec.dimensions[0] >= spec.dimensions[1] else 0.0


@pytest.mark.parametrize("name", sorted(bundled()))
def test_a_base_that_rolls_rolls_away_from_the_release_push_and_a_steady_one_stays(
        name, table):
    body, spec = _body(table, name)
    try:
        start, q0 = pb.getBasePositionAndOrientation(body, physicsClientId=table)
        _push(table, body, _across(spec))
        _settle(table, 2.0)
        end, q1 = pb.getBasePositionAndOrientation(body, physicsClientId=table)
    finally:
        pb.removeBody(body, physicsClientId=table)
    moved = float(np.linalg.norm(np.subtract(end[:2], start[:2])))
    rolled = moved > MOVED_M or turned(q0, q1) > ROLLED
    assert rolled == (bundled()[name]["properties"]["base"] == "rolls"), (name, moved)


def _solid(name: str) -> bool:
    return bundled()[name]["properties"]["concavity"] == "none"


@pytest.mark.parametrize("name", sorted(n for n in bundled() if _solid(n)))
def test_a_block_let_go_on_a_level_top_stays_and_on_an_uneven_one_does_not(name, table):
    body, spec = _body(table, name)
    block = spec_of("Block", {"shape": "cube", "surface": "medium"},
                    {"dimensions_m": [BLOCK_M] * 3, "mass_kg": 0.03})
    try:
        low, high = pb.getAABB(body, physicsClientId=table)
        centre = (np.array(low[:2]) + np.array(high[:2])) / 2
        on = build(block, (*centre, high[2] + BLOCK_M / 2 + 0.002), table)
        _push(table, on, _across(spec))
        _settle(table, 2.0)
        z = pb.getBasePositionAndOrientation(on, physicsClientId=table)[0][2]
        pb.removeBody(on, physicsClientId=table)
    finally:
        pb.removeBody(body, physicsClientId=table)
    top = high[2] - TABLE_TOP
    stayed = z > TABLE_TOP + BLOCK_M / 2 + 0.5 * top
    if bundled()[name]["properties"]["top"] == "level":
        assert stayed, (name, z)
    elif min(spec.dimensions[:2]) < 2 * BLOCK_M and top >= BLOCK_M:
        assert not stayed, (name, z)


def test_values_a_client_leaves_out_are_derived_from_the_shape():
    assert {c: d.value for c, d in derivations({"shape": "pole", "concavity": "none"}, {},
                                                ["base", "top"]).items()} == {
        "base": "rolls", "top": "uneven"}
    # a tall cylinder stands; a long round one lies and rolls; a long oval one lies steady
    assert base_of("cylinder", dimensions=[0.07, 0.07, 0.2]) == "steady"
    assert base_of("cylinder", dimensions=[0.18, 0.04, 0.04]) == "rolls"
    assert base_of("cylinder", dimensions=[0.18, 0.045, 0.035]) == "steady"
    # every open container is built standing on its floor, with a rim to put things on
    assert (base_of("sphere", "high"), top_of("cone", "medium")) == ("steady", "level")
    # a flat lump is level on top, a high one not
    assert top_of("irregular", dimensions=[0.35, 0.25, 0.08]) == "level"
    assert top_of("irregular", dimensions=[0.08, 0.07, 0.07]) == "uneven"
    # from a shape alone the value is a default a client may correct; with dimensions it is
    # decided; nothing is derived without a shape
    assert not derivations({"shape": "cylinder"}, {}, ["base"])["base"].decided
    assert derivations({"shape": "cylinder"}, {"dimensions_m": [0.2, 0.04, 0.04]},
                       ["base"])["base"].decided
    assert derivations({}, {}, ["base", "top"]) == {}
