"""Place, stack and insert begin by carrying the tool: a failure before the tool was let
go is not evidence about their models, their certainty is the product of both stages'
votes (the weight of the (carry model, stage model) pairs that accept), and an attempt's
expected gain is the chance of carrying the tool times the gain once it is carried."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from learning.executors import TableExecutor
from learning.information import gain_from_vote
from learning.pools import Demonstration, generate_beliefs
from learning.presupposition import (HOLD_FAILURES, carried, end_to_end, end_to_end_pairs,
                                     held, whole_action_space,
                                     informs, with_presupposed_texts)
from learning.selection import ideal_experiment as select_ideal
from learning.selection import select_experiments
from learning.universe import Universe

UNIVERSE = Universe.of({"size": ["small", "large"], "shape": ["box", "ball"]})
SMALL_BOX, LARGE_BOX, SMALL_BALL, LARGE_BALL = ([0, 0], [1, 0], [0, 1], [1, 1])
OBJECTS = np.array([SMALL_BOX, LARGE_BOX, SMALL_BALL, LARGE_BALL])
ROLES = {"carry": ("tool",), "place": ("tool",), "stack": ("tool", "affected")}


def _beliefs(epsilon=0.05):
    # Carry demonstrated with small things of both shapes (size matters), place and
    # stack with boxes of both sizes (shape matters).
    demos = [Demonstration("carry", np.array(SMALL_BOX)), Demonstration("carry", np.array(SMALL_BALL)),
             Demonstration("place", np.array(SMALL_BOX)), Demonstration("place", np.array(LARGE_BOX)),
             Demonstration("stack", np.array(SMALL_BOX), np.array(LARGE_BOX)),
             Demonstration("stack", np.array(LARGE_BOX), np.array(SMALL_BOX))]
    beliefs = generate_beliefs(UNIVERSE, ROLES, demos, threshold=0.2, epsilon=epsilon)
    beliefs["place"].presupposes = beliefs["stack"].presupposes = "carry"
    return beliefs


@pytest.mark.parametrize("reason", sorted(HOLD_FAILURES))
def test_a_failure_before_the_release_is_not_evidence_about_the_second_stage(reason):
    assert not informs("carry", False, {"failure": reason})
    # ... but it is for an affordance that presupposes nothing, and a success always is.
    assert informs(None, False, {"failure": reason})
    assert informs("carry", True, {"failure": reason})


@pytest.mark.parametrize("presupposes", ["carry", None])
def test_an_attempt_never_made_is_evidence_about_nothing(presupposes):
    assert not informs(presupposes, False, {"failure": "not_attempted"})
    assert carried(False, {"failure": "not_attempted"}) is None


@pytest.mark.parametrize("effects", [{"failure": "rolled_off"}, {"failure": "tipped"},
                                     {"failure": "not_done"}, {}, None])
def test_a_failure_after_the_release_or_without_a_reason_is_evidence(effects):
    assert informs("carry", False, effects)


@pytest.mark.parametrize(("success", "effects", "stage"), [
    (True, {}, True), (True, {"failure": "slipped"}, True), (False, {"failure": "too_wide"}, False),
    (False, {"failure": "not_held"}, False), (False, {"failure": "rolled_off"}, True),
    (False, {"failure": "not_kept"}, True), (False, {"failure": "not_done"}, None),
    (False, {}, None), (False, None, None)])
def test_whether_an_attempt_carried_its_tool(success, effects, stage):
    assert carried(success, effects) is stage


def _accepts(belief, role, codes):
    return belief.space(role).accepts(codes).reshape(-1).astype(float)


def test_end_to_end_certainty_is_the_weight_of_the_model_pairs_that_accept():
    beliefs = _beliefs()
    beliefs["carry"].update(np.array(LARGE_BOX), None, False)
    beliefs["place"].update(np.array(SMALL_BALL), None, False)
    carry, place = beliefs["carry"], beliefs["place"]
    wc = carry.model_weights().reshape(-1)
    wp = place.model_weights().reshape(-1)
    for i, codes in enumerate(OBJECTS):
        ac, ap = _accepts(carry, "tool", codes), _accepts(place, "tool", codes)
        # Brute force over every (carry model, place model) pair.
        brute = sum(wc[c] * wp[p] * ac[c] * ap[p]
                    for c, p in itertools.product(range(len(wc)), range(len(wp))))
        assert end_to_end(beliefs, place, OBJECTS)[i] == pytest.approx(brute, abs=1e-12)
    # Carry itself presupposes nothing: its certainty is its vote.
    np.testing.assert_allclose(end_to_end(beliefs, carry, OBJECTS), carry.vote(OBJECTS))


def test_two_role_certainty_multiplies_the_joint_vote_by_carrying_the_tool():
    beliefs = _beliefs()
    beliefs["carry"].update(np.array(LARGE_BOX), None, False)
    stack = beliefs["stack"]
    joint = stack.vote_pairs(OBJECTS, OBJECTS)
    carried = beliefs["carry"].vote(OBJECTS)
    np.testing.assert_allclose(end_to_end_pairs(beliefs, stack, OBJECTS, OBJECTS),
                               joint * carried[:, None], atol=1e-12)
    # The large box is less likely carried than the small one, whatever it is stacked on.
    assert carried[1] < carried[0]


def test_without_the_presupposed_belief_the_vote_stands_alone():
    beliefs = _beliefs()
    alone = {"place": beliefs["place"]}
    np.testing.assert_allclose(held(alone, beliefs["place"], OBJECTS), np.ones(4))
    np.testing.assert_allclose(end_to_end(alone, beliefs["place"], OBJECTS),
                               beliefs["place"].vote(OBJECTS))


def test_the_gain_of_an_attempt_is_the_chance_of_carrying_times_the_gain_once_carried():
    beliefs = _beliefs()
    ranked = select_experiments(beliefs, OBJECTS, k=100)
    carried = beliefs["carry"].vote(OBJECTS)
    for r in ranked:
        if r.affordance == "place":
            vote = beliefs["place"].vote(OBJECTS)[r.tool]
            assert r.gain == pytest.approx(carried[r.tool] * gain_from_vote(vote, 0.05))
            assert r.vote == pytest.approx(carried[r.tool] * vote)
            assert r.informs == ("place/tool", "carry/tool")
        elif r.affordance == "carry":
            assert r.gain == pytest.approx(gain_from_vote(carried[r.tool], 0.05))


#: A place attempt's observation: (object, carried, stayed or None when not carried).
ATTEMPTS = [(LARGE_BOX, False, None), (SMALL_BALL, True, False), (SMALL_BOX, True, True),
            (LARGE_BALL, False, None), (SMALL_BALL, True, False), (LARGE_BOX, True, True)]
CARRY_OUTCOMES = [(LARGE_BALL, False), (SMALL_BOX, True)]


def test_stage_by_stage_updates_equal_the_exact_joint_posterior_over_model_pairs():
    """Brute force: every (carry model, place model) pair, its likelihood of every carry
    outcome and of every place attempt seen stage by stage (not carried; carried and
    stayed; carried and did not stay), as the product of each stage's noisy likelihood."""
    eps = 0.1
    beliefs = _beliefs(epsilon=eps)
    carry, place = beliefs["carry"], beliefs["place"]
    for codes, ok in CARRY_OUTCOMES:
        carry.update(np.array(codes), None, ok)
    for codes, held_it, stayed in ATTEMPTS:
        effects = {"failure": "slipped"} if not held_it else (
            {} if stayed else {"failure": "rolled_off"})
        success = bool(held_it and stayed)
        stage = carried(success, effects)
        assert stage is held_it
        carry.update(np.array(codes), None, stage)
        if informs("carry", success, effects):
            place.update(np.array(codes), None, success)
    cs, ps = _beliefs(epsilon=eps)["carry"].space("tool"), _beliefs()["place"].space("tool")

    def lik(accepts, observed):
        return 1 - eps if bool(accepts) == bool(observed) else eps

    weights = np.ones((cs.size, ps.size))
    for codes, ok in CARRY_OUTCOMES:
        weights *= np.array([lik(a, ok) for a in cs.accepts(codes).reshape(-1)])[:, None]
    for codes, held_it, stayed in ATTEMPTS:
        ac, ap = cs.accepts(codes).reshape(-1), ps.accepts(codes).reshape(-1)
        weights *= np.array([lik(a, held_it) for a in ac])[:, None]
        if held_it:
            weights *= np.array([lik(a, stayed) for a in ap])[None, :]
    weights /= weights.sum()
    for codes in OBJECTS:
        ac, ap = cs.accepts(codes).reshape(-1), ps.accepts(codes).reshape(-1)
        brute = float((weights * np.outer(ac, ap)).sum())
        assert end_to_end(beliefs, place, codes[None])[0] == pytest.approx(brute, abs=1e-12)
        assert carry.vote(codes[None])[0] == pytest.approx(float(weights.sum(1) @ ac), abs=1e-12)


def test_a_tool_that_cannot_be_carried_teaches_nothing_about_placing_it():
    beliefs = _beliefs(epsilon=0.0)
    beliefs["carry"].update(np.array(LARGE_BALL), None, False)
    beliefs["carry"].update(np.array(LARGE_BOX), None, False)
    place = {r.tool: r.gain for r in select_experiments(beliefs, OBJECTS, k=100)
             if r.affordance == "place"}
    assert place[3] == 0 and place[1] == 0  # the large ones are not carried
    assert place[2] > 0  # a small ball is carried; whether it stays is open


def test_the_reason_a_tool_is_not_carried_explains_why_it_cannot_be_placed():
    beliefs = _beliefs(epsilon=0.0)
    beliefs["carry"].update(np.array(LARGE_BOX), None, False)
    place = beliefs["place"]
    certainty = end_to_end(beliefs, place, OBJECTS)
    texts = with_presupposed_texts(beliefs, place, OBJECTS, ["own"] * 4, certainty,
                                   threshold=0.33)
    assert texts[1].startswith("cannot place (0%): it must be carry first, and cannot carry")
    assert "size=large" in texts[1]
    assert texts[0] == "own"  # a small box is carried: its own models explain it


def test_the_table_reports_the_stage_a_failure_happened_at_from_the_carry_label():
    labels = {("carry", "cup", None): True, ("carry", "anvil", None): False,
              ("place", "cup", None): False, ("place", "anvil", None): False,
              ("place", "lamp", None): False}
    table = TableExecutor(labels, presupposes={"place": "carry"})
    assert table.execute("place", "anvil").effects["failure"] == "not_held"
    # The cup is carried, so it failed after the release; the lamp has no carry label.
    assert table.execute("place", "cup").effects["failure"] == "not_kept"
    assert "failure" not in table.execute("place", "lamp").effects
    assert "failure" not in table.execute("carry", "anvil").effects
    # A flipped outcome is noise, not a stage: it is never reported as not held.
    noisy = TableExecutor({("carry", "anvil", None): False, ("place", "anvil", None): True},
                          noise=0.5, seed=1, presupposes={"place": "carry"})
    for _ in range(20):
        assert "failure" not in noisy.execute("place", "anvil").effects


def test_the_whole_action_space_holds_every_pair_of_models_as_one():
    beliefs = _beliefs()
    carry, place = beliefs["carry"].space("tool"), beliefs["place"].space("tool")
    whole = whole_action_space(carry, place)
    pairs = {tuple(carry.accepts(o).reshape(-1)[c] * place.accepts(o).reshape(-1)[p]
                   for o in OBJECTS)
             for c, p in itertools.product(range(carry.size), range(place.size))}
    ones = {tuple(whole.accepts(o).reshape(-1)[m] for o in OBJECTS) for m in range(whole.size)}
    assert ones == pairs
    assert whole.size <= carry.size * place.size


def _every_combination():
    return np.array(list(itertools.product(*[range(n) for n in UNIVERSE.sizes])))


@pytest.mark.parametrize("name", ["place", "stack"])
def test_the_ideal_object_is_the_best_of_every_combination_with_carrying_it(name):
    """The ideal-object request, searched over reduced value profiles, equals a brute
    force over every value combination (every pair, for stack) of carry's vote times the
    gain given that it was carried; and carry can change the answer."""
    beliefs = _beliefs()
    for codes, ok in [(LARGE_BOX, False), (LARGE_BALL, False), (SMALL_BOX, True)]:
        beliefs["carry"].update(np.array(codes), None, ok)
    beliefs["place"].update(np.array(SMALL_BALL), None, False)
    belief = beliefs[name]
    every = _every_combination()
    carried = beliefs["carry"].vote(every)
    if name == "place":
        brute = carried * gain_from_vote(belief.vote(every), 0.05)
    else:
        brute = carried[:, None] * gain_from_vote(belief.vote_pairs(every, every), 0.05)
    ideal = select_ideal(belief, beliefs)
    assert ideal.gain == pytest.approx(float(brute.max()), abs=1e-12)
    alone = select_ideal(belief, {})
    if name == "place":
        assert alone.gain == pytest.approx(float(gain_from_vote(belief.vote(every), 0.05).max()))
    tool = UNIVERSE.encode(ideal.properties["tool"])
    assert beliefs["carry"].vote(tool[None])[0] > 0.5  # it asks for an object it can carry
