"""Building the ideal object (app.services.ideal_objects): the ideal values when the
priors can build them, else the most informative of objects drawn from the priors; a
request is built once for a seed (a run's seed counts its experiments)."""

from __future__ import annotations

from sqlalchemy import select

from app.schemas.learning import GenerateIn
from app.services import learning as learning_service
from app.services.ideal_objects import best_ideal, build_ideal
from graph.beliefs import beliefs_by_name, current_universe
from graph.models import Environment
from graph.repositories.objects import properties_of
from learning.selection import IdealRequest, select_experiments
from sim.embodiment import EMBODIED, derivations


def _toy(session) -> Environment:
    return session.scalars(select(Environment).where(Environment.name == "toy")).one()


def test_the_ideal_values_are_built_with_attributes_that_derive_them(session):
    learning_service.generate(session=session, data=GenerateIn(affordances=["carry"]))
    request = best_ideal(session)
    tried: set = set()
    [made] = build_ideal(session=session, environment=_toy(session), request=request, seed=0,
                         tried=tried)
    have = properties_of(made)
    for category, allowed in request.alternatives["tool"].items():
        assert have[category] in allowed, category
    derived = derivations(have, made.attributes, EMBODIED)
    assert derived and all(have[c] == d.value for c, d in derived.items())
    assert build_ideal(session=session, environment=_toy(session), request=request, seed=0,
                       tried=tried) == []  # once


def test_values_the_priors_cannot_build_fall_back_to_the_best_drawn_object(session):
    learning_service.generate(session=session, data=GenerateIn(affordances=["carry"]))
    universe = current_universe(session)
    values = {c.name: c.values[0] for c in universe.categories}
    impossible = IdealRequest("carry", {"tool": values}, None, 1.0, 0.5, ("carry/tool",),
                              {"tool": {**{c: (v,) for c, v in values.items()},
                                        "rigidity": ("soft",), "surface": ("smooth",)}})
    [made] = build_ideal(session=session, environment=_toy(session), request=impossible,
                         seed=1, tried=set(), min_gain=0.0)
    have = properties_of(made)
    assert not (have["rigidity"] == "soft" and have["surface"] == "smooth")
    assert made.name == "Ideal object 1 (carry tool)" and made.attributes["mass_kg"] > 0
    # It is the best object of the draw: no drawn object teaches more.
    every = beliefs_by_name(session, universe=universe)
    gain = select_experiments(every, universe.encode(have)[None, :], 1)[0].gain
    assert gain > 0
    assert build_ideal(session=session, environment=_toy(session), request=impossible,
                       seed=1, tried=set(), min_gain=10.0) == []  # nothing teaches 10 bits
