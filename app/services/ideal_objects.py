"""The ideal object, built (issue 37, part 3): a simulated run whose available objects
teach less than the paper's ideal object would adds an object with the ideal values to its
environment and tries it.

It happens where the stopping rule would stop: the room's own objects teach first, and
learning does not stop while an object the simulator can build would still teach the
run's ``min_gain``. The ideal object is the property combination (a pair's, for stack and insert) whose
experiment has the largest expected information gain over *every* combination of values
(``learning.selection.ideal_experiment``), whether or not an object has it. A training
room confounds what its objects hold together (every light object in toy is small), and
no experiment on its objects can separate those causes; an object that holds them apart
can. The simulator builds one: :func:`sim.rooms.object_with` draws an object with those
values from the same physical priors the generated rooms come from, and keeps only one
whose attributes derive exactly the requested embodiment-relative values.

The most informative combination is often one no object has: the models that tell soft
from hard and smooth from rough are split most by a soft, smooth object, and no material
of the priors is both. Then the run asks the priors instead: it draws
:data:`DRAWN` objects from them (:func:`sim.rooms.generate_room`), ranks every experiment
on them by the same information gain, and builds the best drawn object (or pair): the
most informative object the simulator can build, found by sampling, where the ideal
object cannot be.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from app.schemas.objects import ObjectBulkCreate, ObjectCreate
from app.services.objects import create_objects
from graph.beliefs import beliefs_by_name, current_universe
from graph.models import Environment, Object
from learning.selection import IdealRequest, ranked_ideals, select_experiments

__all__ = ["best_ideal", "build_ideal", "IDEAL_PREFIX", "DRAWN"]

#: Built ideal objects are named "<IDEAL_PREFIX> <n> (<affordance> <role>)".
IDEAL_PREFIX = "Ideal object"
#: Objects drawn from the priors to search when the ideal object cannot be built.
DRAWN = 60


def best_ideal(session: Session) -> IdealRequest | None:
    """The ideal experiment of largest gain over every affordance with a belief."""
    every = beliefs_by_name(session, universe=current_universe(session))
    requests = ranked_ideals(every, every)
    return requests[0] if requests else None


def _signature(request: IdealRequest) -> tuple:
    return (request.affordance,) + tuple(sorted((role, tuple(sorted(values.items())))
                                                for role, values in request.properties.items()))


def _drawn_best(session: Session, seed: int, min_gain: float
                ) -> tuple[str, dict[str, Mapping]] | None:
    """The experiment of largest gain on :data:`DRAWN` objects drawn from the priors:
    (affordance, {role: drawn object}), or None when none teaches ``min_gain``."""
    from sim.rooms import generate_room

    drawn = generate_room(seed, objects=DRAWN)["objects"]
    universe = current_universe(session)
    every = beliefs_by_name(session, universe=universe)
    codes = np.stack([universe.encode({c.name: o["properties"][c.name]
                                       for c in universe.categories}) for o in drawn])
    best = select_experiments(every, codes, 1)
    if not best or best[0].gain < min_gain:
        return None
    pick = best[0]
    roles = {"tool": drawn[pick.tool]}
    if pick.affected is not None:
        roles["affected"] = drawn[pick.affected]
    return pick.affordance, roles


def build_ideal(*, session: Session, environment: Environment, request: IdealRequest,
                seed: int, tried: set[tuple], min_gain: float = 0.0) -> list[Object]:
    """Add objects with the request's values (one per role) to ``environment``, drawn by
    :func:`sim.rooms.object_with`; where a role's values cannot be built, the best of
    :data:`DRAWN` objects drawn from the priors (:func:`_drawn_best`) if it teaches
    ``min_gain``. None when this request was tried with this seed before (``tried``
    remembers each, built or not: a run's seed counts its experiments, so it builds at
    most once between two experiments) or nothing teaches enough. Commits."""
    from sim.rooms import object_with  # the simulator's priors, for simulated runs only

    signature = (_signature(request), seed)  # a run passes a seed that counts experiments
    if signature in tried:
        return []
    tried.add(signature)
    affordance, drawn = request.affordance, {}
    for role, values in request.properties.items():
        found = object_with(request.alternatives.get(role) or values, seed=seed)
        if found is None:
            fallback = _drawn_best(session, seed, min_gain)
            if fallback is None:
                return []
            affordance, drawn = fallback
            break
        drawn[role] = found
    count = session.scalar(select(func.count()).select_from(Object).where(
        Object.environment_id == environment.id, Object.name.like(f"{IDEAL_PREFIX} %")))
    items = [ObjectCreate(name=f"{IDEAL_PREFIX} {count + i + 1} ({affordance} {role})",
                          environment_id=environment.id, properties=dict(found["properties"]),
                          attributes=dict(found["attributes"]))
             for i, (role, found) in enumerate(drawn.items())]
    made = create_objects(session=session, data=ObjectBulkCreate(items=items))
    return [session.get(Object, m.id) for m in made]
