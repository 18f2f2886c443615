"""Objects become bodies by the documented mapping: dimensions, mass, geometry, hollow
containers, friction, contact stiffness; colour reaches only the renderer."""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as pb
import pytest

from sim.bodies import COLOURS, CONTACT, FRICTION, build, spec_of
from tests.sim.conftest import bundled


@pytest.fixture
def client():
    c = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=c)
    yield c
    pb.disconnect(c)


@pytest.mark.parametrize("name", sorted(bundled()))
def test_every_bundled_object_fills_its_bounding_box_with_its_mass(name, spec, client):
    s = spec(name)
    body = build(s, (0, 0, 1), client)
    low, high = np.array(pb.getAABB(body, physicsClientId=client))
    # Bullet pads AABBs by a small collision margin; round shapes touch their box.
    np.testing.assert_allclose(high - low, s.dimensions, atol=0.012)
    assert pb.getDynamicsInfo(body, -1, physicsClientId=client)[0] == pytest.approx(s.mass)


def test_surface_sets_friction_and_rigidity_contact_stiffness(spec, client):
    for surface, friction in FRICTION.items():
        body = build(spec("Red Cube", surface=surface), (0, 0, 1), client)
        assert pb.getDynamicsInfo(body, -1, physicsClientId=client)[1] == pytest.approx(friction)
    soft = build(spec("Red Cube", rigidity="soft"), (0, 0, 1), client)
    hard = build(spec("Red Cube", rigidity="hard"), (0, 0, 1), client)
    stiffness = [pb.getDynamicsInfo(b, -1, physicsClientId=client)[9] for b in (soft, hard)]
    assert stiffness[0] == pytest.approx(CONTACT["soft"][0])
    assert stiffness[1] != pytest.approx(CONTACT["soft"][0])  # hard keeps rigid contact


def _drop(client, container, ball_radius=0.012):
    plane = pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client),
                               physicsClientId=client)
    body = build(container, (0, 0, container.dimensions[2] / 2 + 0.001), client)
    ball = pb.createMultiBody(0.01, pb.createCollisionShape(pb.GEOM_SPHERE, radius=ball_radius,
                                                            physicsClientId=client),
                              basePosition=[0, 0, container.dimensions[2] + 0.05],
                              physicsClientId=client)
    for _ in range(480):
        pb.stepSimulation(physicsClientId=client)
    del plane, body
    return pb.getBasePositionAndOrientation(ball, physicsClientId=client)[0][2]


def test_concavity_makes_an_opening_that_holds_what_falls_in(spec, client):
    cup = spec("Stacking Cup")
    assert cup.depth == pytest.approx(0.85 * cup.dimensions[2])
    assert _drop(client, cup) < cup.dimensions[2] - 0.01        # below the rim: inside
    solid = spec("Stacking Cup", concavity="none")
    assert _drop(client, solid) > solid.dimensions[2]            # rests on the top


def test_colour_changes_only_the_picture(spec):
    red = spec("Red Cube")
    for colour in COLOURS:
        other = spec("Red Cube", color=colour)
        assert dataclasses.replace(other, rgba=red.rgba) == red
    assert spec("Red Cube", color="transparent").rgba[3] < 1


def test_missing_attributes_fall_back_to_the_value_ranges():
    s = spec_of("thing", {"size": "medium", "weight": "heavy", "shape": "cube"}, {})
    assert s.dimensions == (0.15, 0.15, 0.15) and s.mass > 0.8
