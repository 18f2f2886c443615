"""The Bayesian network over interaction records, its queries and the equivalence
operator (paper 000), against networks and tables with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from learning.equivalence import (
    Effect,
    Record,
    discretise,
    equivalences,
    learn_network,
)
from learning.equivalence_tables import TABLE_1, TABLE_2, Configuration, Element, compare
from learning.errors import InvalidParameter, UnknownValue

#: Paper 000, Table 1, typed from the paper: (actors, objects, actions, effects) -> conclusion.
PAPER_TABLE_1 = {
    1: ("different", "different", "different", "different", "(actor, object, action) non-equivalence"),
    2: ("different", "different", "different", "equivalent", "(actor, object, action) equivalence"),
    3: ("different", "different", "same", "different", "(actor, object) non-equivalence"),
    4: ("different", "different", "same", "equivalent", "(actor, object) equivalence"),
    5: ("different", "same", "different", "different", "(actor, action) non-equivalence"),
    6: ("different", "same", "different", "equivalent", "(actor, action) equivalence"),
    7: ("different", "same", "same", "different", "actor non-equivalence"),
    8: ("different", "same", "same", "equivalent", "actor equivalence"),
    9: ("same", "different", "different", "different", "(object, action) non-equivalence"),
    10: ("same", "different", "different", "equivalent", "(object, action) equivalence"),
    11: ("same", "different", "same", "different", "object non-equivalence"),
    12: ("same", "different", "same", "equivalent", "object equivalence"),
    13: ("same", "same", "different", "different", "action non-equivalence"),
    14: ("same", "same", "different", "equivalent", "action equivalence"),
    15: ("same", "same", "same", "different", "impossible in deterministic systems"),
    16: ("same", "same", "same", "equivalent", "due to determinism"),
}
#: Paper 000, Table 2: (objects, actions, effects) -> conclusion.
PAPER_TABLE_2 = {
    1: ("different", "different", "different", "(object, action) non-equivalence"),
    2: ("different", "different", "equivalent", "(object, action) equivalence"),
    3: ("different", "same", "different", "object non-equivalence"),
    4: ("different", "same", "equivalent", "object equivalence"),
    5: ("same", "different", "different", "action non-equivalence"),
    6: ("same", "different", "equivalent", "action equivalence"),
    7: ("same", "same", "different", "impossible in deterministic systems"),
    8: ("same", "same", "equivalent", "due to determinism"),
}

BAXTER_ARM = Element("left-arm", "baxter-gripper")
BAXTER_BARE = Element("right-arm", "baxter-no-gripper")
TOY = {"shape": "box", "colour": "blue"}
DUSTER = {"shape": "box", "colour": "orange"}


def pair(actor: str, obj: str, action: str) -> tuple[Configuration, Configuration]:
    """Two hand-made configurations with the given elements same or different."""
    a = Configuration(BAXTER_ARM, "move_aside", "toy", TOY)
    b = Configuration(BAXTER_ARM if actor == "same" else BAXTER_BARE,
                      "move_aside" if action == "same" else "poke",
                      # another name with the same features is the same object
                      "toy-twin" if obj == "same" else "duster",
                      TOY if obj == "same" else DUSTER)
    return a, b


@pytest.mark.parametrize("row", sorted(PAPER_TABLE_1))
def test_every_row_of_table_1_from_a_hand_made_pair(row):
    actor, obj, action, effect, conclusion = PAPER_TABLE_1[row]
    a, b = pair(actor, obj, action)
    c = compare(a, b, equivalent=effect == "equivalent", perspective="actor")
    assert (c.table, c.row, c.conclusion) == (1, row, conclusion)
    # the paper's underlined rows: different actors, the same joint-space action
    assert c.inconsistent == (row in (3, 4, 7, 8))
    assert TABLE_1[row][2] == conclusion


@pytest.mark.parametrize("row", sorted(PAPER_TABLE_2))
def test_every_row_of_table_2_from_a_hand_made_pair(row):
    obj, action, effect, conclusion = PAPER_TABLE_2[row]
    # the actor drops out of the object perspective: a different one changes nothing
    a, b = pair("different", obj, action)
    c = compare(a, b, equivalent=effect == "equivalent", perspective="object")
    assert (c.table, c.row, c.conclusion, c.inconsistent) == (2, row, conclusion, False)
    assert TABLE_2[row][2] == conclusion


def test_actors_of_one_embodiment_share_a_joint_space():
    person = Element("human-teleop", "pr2-right-arm")
    robot = Element("pr2", "pr2-right-arm")
    c = compare(Configuration(person, "push", "toy", TOY),
                Configuration(robot, "push", "toy", TOY), equivalent=True)
    assert (c.row, c.conclusion, c.inconsistent) == (8, "actor equivalence", False)
    assert "share the embodiment" in c.reason


def sample_known_network(n: int, rng: np.random.Generator) -> list[Record]:
    """action -> moved <- shape; moved -> visible; moved -> displacement (continuous);
    actor and colour independent of everything."""
    records = []
    for _ in range(n):
        actor = str(rng.choice(["pr2-right", "pr2-left"]))
        action = str(rng.choice(["push", "poke", "pull"]))
        shape = str(rng.choice(["box", "cylinder"]))
        colour = str(rng.choice(["red", "blue"]))
        # both causes act on their own too (the network is faithful: no cancellation
        # hides shape from moved), and together
        p = {("push", "box"): 0.95, ("push", "cylinder"): 0.7, ("poke", "box"): 0.6,
             ("poke", "cylinder"): 0.05, ("pull", "box"): 0.9, ("pull", "cylinder"): 0.3}
        moved = rng.random() < p[action, shape]
        visible = rng.random() < (0.9 if moved else 0.05)
        # a noisy measurement of moved (so that it is not moved under another name)
        shifted = moved != (rng.random() < 0.1)
        displacement = rng.normal(0.20, 0.01) if shifted else rng.normal(0.0, 0.01)
        records.append(Record(actor, action, f"{shape}-{colour}",
                              {"shape": shape, "colour": colour},
                              {"moved": bool(moved), "visible": bool(visible),
                               "displacement": float(displacement)}))
    return records


def skeleton(edges):
    return {frozenset(e) for e in edges}


def v_structures(edges):
    parents: dict[str, set[str]] = {}
    for a, b in edges:
        parents.setdefault(b, set()).add(a)
    adjacent = skeleton(edges)
    return {(frozenset((a, c)), b) for b, ps in parents.items() for a in ps for c in ps
            if a < c and frozenset((a, c)) not in adjacent}


def test_structure_learning_recovers_a_known_network():
    records = sample_known_network(2000, np.random.default_rng(7))
    network = learn_network(records, seed=0)
    assert network.score > learn_network(records, restarts=0, seed=0).score
    truth = [("action", "moved"), ("shape", "moved"), ("moved", "visible"),
             ("moved", "displacement")]
    # Structure is identifiable up to its Markov equivalence class: the skeleton and
    # the v-structure action -> moved <- shape.
    assert skeleton(network.edges) == skeleton(truth)
    assert v_structures(network.edges) == v_structures(truth)
    # the continuous effect is split into its two clusters, at the gap between them
    assert len(network.bins["displacement"].edges) == 1
    assert 0.03 < network.bins["displacement"].edges[0] < 0.17


def test_a_query_is_the_counted_share_where_the_parents_are_the_evidence():
    records = sample_known_network(2000, np.random.default_rng(7))
    network = learn_network(records, restarts=3, seed=0)
    effect = Effect("displacement", lower=0.15, upper=0.25)
    p = network.query(effect, {"action": "push", "shape": "box"})
    matching = [r for r in records if r.action == "push" and r.features["shape"] == "box"]
    inside = sum(0.15 < r.effects["displacement"] < 0.25 for r in matching)
    # displacement depends on action and shape only through moved, so the exact answer
    # is the network's, not the raw share; both are near the true 0.95 x P(inside | moved)
    assert p.trials == len(matching)
    assert abs(p.value - inside / len(matching)) < 0.05
    assert network.query(Effect("moved", equals=True), {"action": "poke", "shape": "box"}
                         ).value == pytest.approx(0.6, abs=0.05)


def test_the_operator_lists_what_exceeds_theta_and_classifies_the_pairs():
    records = sample_known_network(2000, np.random.default_rng(11))
    network = learn_network(records, restarts=3, seed=0)
    result = equivalences(network, Effect("moved", equals=True), theta=0.85)
    above = {(r.configuration.action, r.configuration.features["shape"])
             for r in result.above}
    assert above == {("push", "box"), ("pull", "box")}
    # with each actor and each colour of box
    assert len(result.above) == 2 * 2 * 2
    kinds = {c.conclusion for _, _, c, _ in result.pairs}
    assert kinds == {"action equivalence", "object equivalence",
                     "(object, action) equivalence", "actor equivalence",
                     "(actor, action) equivalence", "(actor, object) equivalence",
                     "(actor, object, action) equivalence"}
    assert all(c.inconsistent == (c.row in (4, 8)) for _, _, c, _ in result.pairs)
    # an unavailable action leaves its configurations out
    without = equivalences(network, Effect("moved", equals=True), theta=0.85,
                           unavailable={"action": ["push"]})
    assert {r.configuration.action for r in without.above} == {"pull"}


def test_one_cluster_is_one_state_and_leaves_the_structure():
    assert discretise([0.1] * 5).edges == ()
    records = [Record("a", "push", "o", {}, {"d": 0.1 + 1e-9 * i, "ok": i % 2 == 0})
               for i in range(20)]
    network = learn_network(records, restarts=0)
    assert "d" not in dict.fromkeys(v for e in network.edges for v in e)


@pytest.mark.parametrize(("call", "field"), [
    (lambda n: n.query(Effect("nowhere", lower=0, upper=1), {}), "effect.variable"),
    (lambda n: n.query(Effect("displacement", lower=1, upper=0), {}), "effect.lower"),
    (lambda n: n.query(Effect("displacement"), {}), "effect"),
    (lambda n: n.query(Effect("displacement", lower=0, upper=1), {"arm": "x"}),
     "evidence.arm"),
    (lambda n: n.query(Effect("displacement", lower=0, upper=1), {"action": "wave"}),
     "evidence.action"),
    (lambda n: equivalences(n, Effect("moved", equals=True), theta=1.0), "theta"),
    (lambda n: equivalences(n, Effect("moved", equals=True), theta=0), "theta"),
    (lambda n: equivalences(n, Effect("moved", equals=True), unavailable={"arm": []}),
     "unavailable.arm"),
])
def test_bad_input_is_named(call, field):
    network = learn_network(sample_known_network(200, np.random.default_rng(1)),
                            restarts=0)
    with pytest.raises((InvalidParameter, UnknownValue)) as raised:
        call(network)
    assert raised.value.field == field


def test_a_resolved_comparison_reads_another_embodiments_action_as_another_action():
    a = Configuration(BAXTER_ARM, "carry", "toy", TOY)
    b = Configuration(BAXTER_BARE, "carry", "toy", TOY)
    c = compare(a, b, equivalent=True, resolve=True)
    assert (c.row, c.conclusion, c.inconsistent) == (6, "(actor, action) equivalence", False)
    assert "different actions" in c.reason


def test_unseen_values_can_be_left_out_of_the_evidence():
    network = learn_network(sample_known_network(400, np.random.default_rng(2)), restarts=2)
    effect = Effect("moved", equals=True)
    with pytest.raises(UnknownValue):
        network.query(effect, {"action": "push", "shape": "sphere"})
    assert (network.query(effect, {"action": "push", "shape": "sphere"}, unseen="ignore")
            == network.query(effect, {"action": "push"}))
