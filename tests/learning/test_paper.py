"""The paper's worked examples (paper 001, III-b to III-d) and the basic facts of information gain."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from learning.belief import RoleBelief
from learning.explanations import explain
from learning.information import gain_from_vote
from learning.pools import AffordanceBelief, Demonstration, generate_beliefs
from learning.generation import PoolCounts
from learning.space import OptionSpace
from learning.universe import Category, Universe
from learning.voting import certainty, label

DATA_DIR = Path(__file__).resolve().parents[2] / "data"
U = Universe.of({"weight": ["light", "medium", "heavy"], "size": ["small", "medium", "large"]},
                ordinal=["weight", "size"])
LIGHT, MEDIUM, HEAVY = 1, 2, 4
SMALL, MED, LARGE = 1, 2, 4
ANY = 7


def _carry(space: OptionSpace, weights=None, epsilon=0.0) -> AffordanceBelief:
    # With ε = 0 a weight of 0 is a model that mispredicted an outcome.
    mistakes = None if weights is None else (np.asarray(weights) == 0).astype(np.int32)
    single = RoleBelief(space, epsilon, mistakes=mistakes)
    return AffordanceBelief("carry", ("tool",), U, {"tool": PoolCounts(0, 0, space.size)},
                            single=single)


def test_failed_carry_of_a_light_large_object_prunes_light_alone():
    """Pool {light}, {light, small}, {light, medium}: a light, large object fails to carry."""
    space = OptionSpace(U, ((LIGHT,), (ANY, SMALL, MED)))
    names = [space.model(i).logic("carry") for i in range(space.size)]
    assert names == ["weight=light ⇒ carry", "weight=light ∧ size=small ⇒ carry",
                     "weight=light ∧ size=medium ⇒ carry"]
    belief = _carry(space)
    np.testing.assert_allclose(belief.single.posterior().reshape(-1), [1 / 3] * 3)
    belief.update(U.encode({"weight": "light", "size": "large"}), None, False)
    np.testing.assert_allclose(belief.single.posterior().reshape(-1), [0, 0.5, 0.5])
    assert belief.summaries()[0].size == 2


def test_vote_of_the_papers_four_models_is_three_quarters():
    """{light,medium}∧{small,medium}, {light}∧{small}, {light}∧{medium}, {light}: 3/4 for
    an object {light, medium-size}."""
    space = OptionSpace(U, ((LIGHT | MEDIUM, LIGHT), (SMALL | MED, SMALL, MED, ANY)))
    weights = np.zeros(space.shape)
    weights[0, 0] = weights[1, 1] = weights[1, 2] = weights[1, 3] = 1.0
    belief = _carry(space, weights)
    obj = U.encode({"weight": "light", "size": "medium"})
    assert certainty(belief, obj[None])[0] == pytest.approx(0.75)
    assert label(0.75) and not label(0.25) and label(0.33)


def test_a_perfect_split_teaches_one_bit_and_agreement_nothing():
    space = OptionSpace(U, ((ANY, LIGHT), (ANY,)))
    belief = RoleBelief(space, 0.0)
    heavy = U.encode({"weight": "heavy", "size": "small"})
    light = U.encode({"weight": "light", "size": "small"})
    votes = belief.vote(np.stack([heavy, light]))
    assert gain_from_vote(votes, 0.0).tolist() == [1.0, 0.0]
    # With noise the same split teaches less than one bit, but still most of all.
    assert 0 < gain_from_vote(votes[0], 0.05) < 1


def _bundled():
    schema = json.loads((DATA_DIR / "property_schema.json").read_text())
    universe = Universe(tuple(Category(c["name"], tuple(c["values"]), c["ordinal"])
                              for c in schema["categories"]))
    objects = {}
    for path in (DATA_DIR / "environments").glob("*.json"):
        for o in json.loads(path.read_text())["objects"]:
            objects[o["name"]] = universe.encode(o["properties"])
    return universe, objects


def test_breakfast_explanations_name_size_and_weight():
    """After learning carry = (light ∨ medium) ∧ (small ∨ medium) in the toy world, the
    honey-wheat drum, the bread and the marmalade jar are too large for the hand (paper, V;
    with size relative to the PR2's hand, the cereal box held across its 7 cm thickness is
    medium and carried)."""
    universe, objects = _bundled()
    demos = json.loads((DATA_DIR / "demonstrations" / "toy.json").read_text())["demonstrations"]
    carry = [Demonstration("carry", objects[d["tool"]]) for d in demos if d["affordance"] == "carry"]
    belief = generate_beliefs(universe, {"carry": ("tool",)}, carry, epsilon=0.05)["carry"]
    for toy, success in (("Beach Ball", False), ("Metal Block", False), ("Red Cube", True)):
        belief.update(objects[toy], None, success)
    for name, category, value in (("Honey Wheat", "size", "large"), ("Bread", "size", "large"),
                                  ("Marmalade Glass", "size", "large")):
        why = explain(belief, objects[name])
        assert not why.affords, why.text
        assert (why.rejected_by[0].category, why.rejected_by[0].value) == (category, value)
        assert why.rejected_by[0].weight > 0.9
        assert f"{category}={value} is rejected by" in why.text
    assert explain(belief, objects["Cereal Box"]).affords
    apple = explain(belief, objects["Apple"])
    assert apple.affords and apple.certainty > 0.9
    assert {r.category for r in apple.satisfied} >= {"size", "weight"}
    assert apple.models and "⇒ carry" in apple.models[0][0]


def test_a_failed_pair_is_explained_by_the_relation_that_rejects_it():
    """Stacks succeeded only with a smaller tool; failing medium-on-medium is blamed on the
    relation size=equal, since both objects alone are allowed by their pools."""
    from learning.explanations import explain_pair

    u = Universe.of({"size": ["small", "medium", "large"], "color": ["red", "blue"]},
                    ordinal=["size"])
    e = lambda size, color="red": u.encode({"size": size, "color": color})  # noqa: E731
    demos = [Demonstration("stack", e("small"), e("medium")),
             Demonstration("stack", e("small", "blue"), e("large", "blue")),
             Demonstration("stack", e("medium"), e("large"))]
    belief = generate_beliefs(u, {"stack": ("tool", "affected")}, demos, epsilon=0.05)["stack"]
    for _ in range(3):
        belief.update(e("medium"), e("medium", "blue"), False)
    why = explain_pair(belief, e("medium", "blue"), e("medium"))
    assert not why.affords
    role, reason = why.rejected_by[0]
    assert (role, reason.category, reason.value) == ("relation", "size", "equal")
    assert "relation size=equal is rejected by" in why.text
    assert explain_pair(belief, e("small"), e("large")).affords
