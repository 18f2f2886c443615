"""The expressibility ceiling: hand computations on small environments, brute force over
every model of the language (and over closures), and the pool ceiling against the pool's
models listed one by one."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from learning.ceiling import (
    OBJECTIVES,
    ceiling,
    ceilings,
    joint_logic,
    pool_ceiling,
)
from learning.errors import InvalidParameter, PoolTooLarge, UnknownValue
from learning.generation import superset_space
from learning.metrics import confusion
from learning.space import CausalModel
from learning.universe import Universe
from tests.learning.reference import accepts, predicates

T, F = True, False
SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])

U = Universe.of({"size": ["small", "medium", "large"], "weight": ["light", "heavy"],
                 "color": ["red", "blue"]}, ordinal=["size", "weight"])


def enc(size, weight, color):
    return U.encode({"size": size, "weight": weight, "color": color})


def accepted_by(ceiling_, universe, tools, affected=None):
    """Which cases the ceiling's models accept, read from their constraints by hand."""
    def ok(model, codes, u):
        return all(u.decode(codes)[c] in values for c, values in model.constraints.items())

    models = ceiling_.models
    out = []
    for i in range(len(tools)):
        good = ok(models["tool"], tools[i], universe)
        if affected is not None:
            good = (good and ok(models["affected"], affected[i], universe)
                    and ok(models["relation"], universe.relate(tools[i], affected[i]),
                           universe.relational()))
        out.append(good)
    return np.array(out)


def test_the_single_role_ceiling_of_five_objects_by_hand():
    # A (small light red), C (large light blue) and D (medium heavy red) afford; B (small
    # heavy blue) and E (large heavy red) do not. A model that accepts A, C and D allows
    # every size, weight and colour that occurs, so it accepts everything: 3 of 5. One that
    # accepts only two of them: {A, C} is "light ∧ (small ∨ large)", which rejects B, D, E
    # (4 of 5); {A, D} is "red ∧ (small ∨ medium)", which rejects B, C, E (4 of 5); {C, D}
    # allows large, heavy and red, so it accepts E too (3 of 5). Accepting at most one of
    # them gets at most 1 + 2 right. The ceiling is 4/5; its best balanced accuracy is that
    # of {A, C} or {A, D}: recall 2/3, specificity 1, (2/3 + 1) / 2 = 5/6 (above "yes"
    # everywhere, 1/2, and one positive alone, (1/3 + 1) / 2).
    tools = np.stack([enc("small", "light", "red"), enc("small", "heavy", "blue"),
                      enc("large", "light", "blue"), enc("medium", "heavy", "red"),
                      enc("large", "heavy", "red")])
    labels = np.array([T, F, T, T, F])
    best = ceiling(U, tools, labels)
    assert best.accuracy == pytest.approx(4 / 5)
    assert (best.confusion.tp, best.confusion.fp, best.confusion.tn, best.confusion.fn) == (
        2, 0, 2, 1)
    accepted = set(np.flatnonzero(accepted_by(best, U, tools)))
    assert accepted in ({0, 2}, {0, 3})
    balanced = ceiling(U, tools, labels, objective="balanced_accuracy")
    assert balanced.balanced_accuracy == pytest.approx(5 / 6)
    assert best.searched is None and set(best.models) == {"tool"}


def test_the_pair_ceiling_of_three_objects_by_hand():
    # S (small red), M (medium red), L (large blue); stack succeeds for (S, M) and (M, L)
    # but not for (S, L), nor for the three pairs whose tool is larger. A model that accepts
    # (S, M) and (M, L) allows S's tool values, L's affected values and the relation
    # "smaller": exactly (S, L)'s values, so it accepts (S, L) too; it rejects the other
    # three (affected small, or tool large): 5 of 6, balanced (1 + 3/4) / 2 = 7/8. One that
    # accepts (S, M) alone (tool small, affected medium) is right on the other four: 5 of 6,
    # balanced (1/2 + 1) / 2 = 3/4. So the accuracy ceiling is 5/6 and the balanced one 7/8.
    universe = Universe.of({"size": ["small", "medium", "large"], "color": ["red", "blue"]},
                           ordinal=["size"])
    objects = {"S": ("small", "red"), "M": ("medium", "red"), "L": ("large", "blue")}
    codes = {k: universe.encode({"size": s, "color": c}) for k, (s, c) in objects.items()}
    cases = {("S", "M"): T, ("M", "L"): T, ("S", "L"): F, ("M", "S"): F, ("L", "S"): F,
             ("L", "M"): F}
    tools = np.stack([codes[t] for t, _ in cases])
    affected = np.stack([codes[a] for _, a in cases])
    labels = np.array(list(cases.values()))
    best = ceiling(universe, tools, labels, affected)
    assert best.accuracy == pytest.approx(5 / 6)
    balanced = ceiling(universe, tools, labels, affected, objective="balanced_accuracy")
    assert balanced.balanced_accuracy == pytest.approx(7 / 8)
    assert (balanced.confusion.tp, balanced.confusion.fp) == (2, 1)
    assert list(accepted_by(balanced, universe, tools, affected)) == [T, T, T, F, F, F]
    assert set(best.models) == {"tool", "affected", "relation"}


def test_identical_cases_with_conflicting_labels_count_as_they_are():
    # Two objects with the same values, one affording and one not: one of them is wrong
    # whatever the model; the third (heavy) is right when rejected: 2 of 3.
    tools = np.stack([enc("small", "light", "red"), enc("small", "light", "red"),
                      enc("small", "heavy", "red")])
    best = ceiling(U, tools, np.array([T, F, F]))
    assert best.accuracy == pytest.approx(2 / 3)
    assert ceiling(U, tools, np.array([T, T, F])).accuracy == 1.0


def test_the_relations_decide_what_the_roles_alone_cannot_say():
    # Four objects, S < M1 = M2 < L in size; stack succeeds iff the tool is smaller. The
    # roles alone must accept tools S, M1, M2 and affected M1, M2, L to get every success,
    # and then accept (M1, M2) and (M2, M1) too; only the relation says "smaller". Ignoring
    # the relation groups, the best is below 1 (checked by brute force below).
    universe = Universe.of({"size": ["small", "medium", "large"], "color": ["red", "blue"]},
                           ordinal=["size"])
    objects = [("small", "red"), ("medium", "red"), ("medium", "blue"), ("large", "blue")]
    codes = np.stack([universe.encode({"size": s, "color": c}) for s, c in objects])
    pairs = [(i, j) for i in range(4) for j in range(4) if i != j]
    tools = codes[[i for i, _ in pairs]]
    affected = codes[[j for _, j in pairs]]
    labels = np.array([codes[i][0] < codes[j][0] for i, j in pairs])
    best = ceiling(universe, tools, labels, affected)
    assert best.accuracy == 1.0
    assert best.models["relation"] == CausalModel({"size": ("smaller",)})
    assert best.logic("stack") == "tool.size < affected.size ⇒ stack"
    no_relation = max(
        confusion(labels, np.array([accepts(t, tools[k]) and accepts(a, affected[k])
                                    for k in range(len(pairs))])).accuracy
        for t in _all_models(universe) for a in _all_models(universe))
    assert no_relation < 1.0


def test_the_joint_logic_names_roles_and_comparisons():
    models = {"tool": CausalModel({"weight": ("light", "medium")}),
              "affected": CausalModel({"concavity": ("high",)}),
              "relation": CausalModel({"size": ("smaller", "equal"), "weight": ("larger",),
                                       "surface": ("smaller", "larger")})}
    assert joint_logic(models, "insert") == (
        "(tool.weight=light ∨ tool.weight=medium) ∧ affected.concavity=high ∧ "
        "tool.size ≤ affected.size ∧ tool.weight > affected.weight ∧ "
        "tool.surface ≠ affected.surface ⇒ insert")
    empty = {role: CausalModel({}) for role in ("tool", "affected", "relation")}
    assert joint_logic(empty, "stack") == "⊤ ⇒ stack"


def test_no_everywhere_needs_a_missing_value_or_combination():
    # Every combination of size and weight occurs and colour has one value: a model
    # allows at least one value of each category, so it accepts some object. With an
    # object removed, the model requiring its combination rejects all.
    universe = Universe.of({"weight": ["light", "heavy"], "size": ["small", "large"]})
    every = np.array([[0, 0], [0, 1], [1, 0], [1, 1]])
    assert ceiling(universe, every, np.array([F, F, F, F])).accuracy == pytest.approx(3 / 4)
    best = ceiling(universe, every[:3], np.array([F, F, F]))
    assert best.accuracy == 1.0
    assert best.models["tool"].constraints == {"weight": ("heavy",), "size": ("large",)}


def test_bad_input_is_named():
    tools = np.stack([enc("small", "light", "red")])
    with pytest.raises(InvalidParameter) as error:
        ceiling(U, tools, np.array([T]), objective="f1")
    assert error.value.field == "objective"
    with pytest.raises(InvalidParameter) as error:
        ceiling(U, tools, np.array([], dtype=bool))
    assert error.value.field == "labels"
    with pytest.raises(InvalidParameter) as error:
        ceiling(U, tools, np.array([T]), np.stack([tools[0], tools[0]]))
    assert error.value.field == "affected"
    with pytest.raises(UnknownValue):
        ceiling(U, np.array([[0, 0, 5]]), np.array([T]))
    space = superset_space(U, [0b111, 0b11, 0b11])
    with pytest.raises(PoolTooLarge) as error:
        pool_ceiling({"tool": space}, tools, np.array([T]), limit=space.size - 1)
    assert error.value.size == space.size
    with pytest.raises(InvalidParameter) as error:
        pool_ceiling({"tool": space}, tools, np.array([T]), tools)
    assert error.value.field == "spaces"


# -- brute force -------------------------------------------------------------------------

def _all_models(universe: Universe) -> list[tuple[frozenset[int], ...]]:
    """Every model of the language: a non-empty set of allowed values per category."""
    options = [[frozenset(s) for r in range(1, n + 1) for s in itertools.combinations(range(n), r)]
               for n in universe.sizes]
    return list(itertools.product(*options))


def _acceptance(universe: Universe, codes: np.ndarray) -> np.ndarray:
    """(models, rows) acceptance of every model of the language."""
    return np.array([[accepts(m, row) for row in codes] for m in _all_models(universe)],
                    dtype=bool).reshape(-1, len(codes))


def _best(accepted: np.ndarray, labels: np.ndarray) -> dict[str, float]:
    """Best accuracy and balanced accuracy of accepted sets (one per row) by brute force."""
    scores = [confusion(labels, row) for row in accepted]
    return {"accuracy": max(s.accuracy for s in scores),
            "balanced_accuracy": max(s.balanced_accuracy for s in scores)}


@st.composite
def universes(draw, max_values: int = 3):
    sizes = draw(st.lists(st.integers(2, max_values), min_size=1, max_size=2))
    ordinal = draw(st.lists(st.booleans(), min_size=len(sizes), max_size=len(sizes)))
    return Universe.of({f"c{i}": [f"v{j}" for j in range(n)] for i, n in enumerate(sizes)},
                       ordinal=[f"c{i}" for i, o in enumerate(ordinal) if o])


@st.composite
def single_instances(draw):
    universe = draw(universes())
    n = draw(st.integers(1, 7))
    codes = np.array([[draw(st.integers(0, k - 1)) for k in universe.sizes] for _ in range(n)])
    labels = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    return universe, codes, labels


@given(single_instances())
@SETTINGS
def test_the_single_role_ceiling_equals_brute_force_over_every_model(instance):
    universe, codes, labels = instance
    expected = _best(_acceptance(universe, codes), labels)
    for objective, found in ceilings(universe, codes, labels).items():
        assert getattr(found, objective) == pytest.approx(expected[objective])
        # The confusion is that of the model it names.
        assert found.confusion == confusion(labels, accepted_by(found, universe, codes))


@given(single_instances())
@SETTINGS
def test_the_single_role_ceiling_equals_the_best_closure(instance):
    # A model's accepted objects are a closure: the objects whose every value is among
    # those of a set S of objects. Every non-empty S gives one (allow S's values); "none"
    # is a model only if some combination of one value per category is not an object.
    universe, codes, labels = instance
    n = len(codes)
    closures = []
    for mask in range(1, 2 ** n):
        chosen = codes[[i for i in range(n) if (mask >> i) & 1]]
        closures.append([all(v in set(chosen[:, c]) for c, v in enumerate(row))
                         for row in codes])
    if len({tuple(r) for r in codes}) < np.prod(universe.sizes):
        closures.append([False] * n)
    expected = _best(np.array(closures, dtype=bool), labels)
    assert ceiling(universe, codes, labels).accuracy == pytest.approx(expected["accuracy"])


@st.composite
def pair_instances(draw):
    universe = draw(universes(max_values=3))
    n = draw(st.integers(2, 4))
    objects = np.array([[draw(st.integers(0, k - 1)) for k in universe.sizes]
                        for _ in range(n)])
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    labels = np.array(draw(st.lists(st.booleans(), min_size=len(pairs), max_size=len(pairs))))
    return universe, objects[[i for i, _ in pairs]], objects[[j for _, j in pairs]], labels


@given(pair_instances())
@SETTINGS
def test_the_pair_ceiling_equals_brute_force_over_every_model(instance):
    universe, tools, affected, labels = instance
    relational = universe.relational()
    relations = universe.relate(tools, affected)
    at, aa = _acceptance(universe, tools), _acceptance(universe, affected)
    ar = _acceptance(relational, relations)
    accepted = (at[:, None, None, :] & aa[None, :, None, :] & ar[None, None, :, :])
    expected = _best(np.unique(accepted.reshape(-1, len(labels)), axis=0), labels)
    for objective, found in ceilings(universe, tools, labels, affected).items():
        assert getattr(found, objective) == pytest.approx(expected[objective])
        assert found.confusion == confusion(labels,
                                            accepted_by(found, universe, tools, affected))


@given(single_instances(), st.data())
@SETTINGS
def test_the_pool_ceiling_is_the_best_model_of_the_pool(instance, data):
    universe, codes, labels = instance
    salient = [data.draw(st.integers(0, 2 ** n - 1)) for n in universe.sizes]
    space = superset_space(universe, salient)
    models = predicates(space)
    accepted = np.array([[accepts(m, row) for row in codes] for m in models], dtype=bool)
    expected = _best(accepted, labels)
    for objective in OBJECTIVES:
        found = pool_ceiling({"tool": space}, codes, labels, objective=objective)
        assert getattr(found, objective) == pytest.approx(expected[objective])
        assert found.searched == space.size
        assert getattr(found, objective) <= getattr(
            ceiling(universe, codes, labels, objective=objective), objective) + 1e-12


@given(pair_instances(), st.data())
@SETTINGS
def test_the_pair_pool_ceiling_is_the_best_triple_of_the_pools(instance, data):
    universe, tools, affected, labels = instance
    relational = universe.relational()
    spaces = {"tool": superset_space(universe, [data.draw(st.integers(0, 2 ** n - 1))
                                                for n in universe.sizes]),
              "affected": superset_space(universe, [data.draw(st.integers(0, 2 ** n - 1))
                                                    for n in universe.sizes]),
              "relation": superset_space(relational, [data.draw(st.integers(0, 7))
                                                      for _ in relational.sizes])}
    relations = universe.relate(tools, affected)
    rows = {"tool": tools, "affected": affected, "relation": relations}
    acc = {role: np.array([[accepts(m, r) for r in rows[role]]
                           for m in predicates(spaces[role])], dtype=bool)
           for role in spaces}
    accepted = (acc["tool"][:, None, None, :] & acc["affected"][None, :, None, :]
                & acc["relation"][None, None, :, :]).reshape(-1, len(labels))
    expected = _best(accepted, labels)
    for objective in OBJECTIVES:
        found = pool_ceiling(spaces, tools, labels, affected, objective=objective)
        assert getattr(found, objective) == pytest.approx(expected[objective])
        assert found.confusion == confusion(labels,
                                            accepted_by(found, universe, tools, affected))


def test_an_equally_good_model_without_colour_is_the_one_shown():
    # Weight and colour each say carry exactly (light objects are red or green); the
    # ceiling is 1 either way, and the model shown is the physical one.
    tools = np.stack([enc("small", "light", "red"), enc("small", "heavy", "blue"),
                      enc("large", "light", "red"), enc("medium", "heavy", "blue")])
    for objective in OBJECTIVES:
        best = ceiling(U, tools, np.array([T, F, T, F]), objective=objective)
        assert best.accuracy == 1.0
        assert best.logic("carry") == "weight=light ⇒ carry"
