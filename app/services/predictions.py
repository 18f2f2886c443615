"""Predictions: which objects (and pairs) afford what, how certain, and why."""

from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.schemas.predictions import (
    AffordancePrediction,
    ObjectPrediction,
    PairPrediction,
    PredictIn,
    PredictRead,
)
from app.services.beliefs import current_universe, load_all
from graph.errors import InvalidReference
from graph.learning_store import object_codes
from graph.models import Environment, Object
from graph.repositories.common import get_node_by_name
from learning.errors import LearningError
from learning.explanations import explain_many, explain_pair
from learning.voting import label

__all__ = ["predict", "predict_json"]


def _candidates(session: Session, data: PredictIn, universe):
    if data.environment is not None:
        environment = get_node_by_name(session, Environment, data.environment, field="environment")
        objects = session.scalars(select(Object).where(Object.environment_id == environment.id)
                                  .order_by(Object.id)).all()
        return [o.name for o in objects], [o.id for o in objects], object_codes(universe, objects)
    assert data.objects is not None
    try:
        codes = universe.encode_many([dict(o.properties) for o in data.objects])
    except LearningError as error:
        raise InvalidReference(error.detail, field=error.field) from error
    return [o.name for o in data.objects], [None] * len(data.objects), codes


#: Responses by (beliefs' versions, objects' values, options): predictions are a pure
#: function of these, and dashboards and robots ask the same question again and again.
_CACHE: OrderedDict[tuple, str] = OrderedDict()
_CACHE_SIZE = 128
_CACHE_LOCK = threading.Lock()


def predict_json(*, session: Session, data: PredictIn) -> str:
    """:func:`predict` as JSON text, answered from a per-process cache when nothing that
    the answer depends on has changed."""
    universe = current_universe(session)
    names, ids, codes = _candidates(session, data, universe)
    loaded = load_all(session, data.affordances, universe=universe)
    key = (tuple((n, l.row.id, l.row.version, l.row.created_at) for n, l in loaded.items()),
           tuple(names), tuple(ids), codes.tobytes(), data.threshold, data.top_pairs)
    with _CACHE_LOCK:
        if key in _CACHE:
            _CACHE.move_to_end(key)
            return _CACHE[key]
    body = _predict(data, names, ids, codes, loaded).model_dump_json()
    with _CACHE_LOCK:
        _CACHE[key] = body
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return body


def predict(*, session: Session, data: PredictIn) -> PredictRead:
    universe = current_universe(session)
    names, ids, codes = _candidates(session, data, universe)
    return _predict(data, names, ids, codes,
                    load_all(session, data.affordances, universe=universe))


def _predict(data: PredictIn, names, ids, codes, loaded) -> PredictRead:
    results = []
    for name, loaded in loaded.items():
        belief = loaded.belief
        certainty = belief.role_vote("tool", codes)
        labels = label(certainty, data.threshold)
        reasons = explain_many(belief, codes, role="tool", threshold=data.threshold)
        # Built from values computed here, so validation is skipped (hot path).
        objects = [ObjectPrediction.model_construct(name=n, object_id=i, certainty=float(c),
                                                    affords=bool(a), explanation=why.text)
                   for n, i, c, a, why in zip(names, ids, certainty, labels, reasons)]
        pairs = []
        if belief.two_role and len(codes) > 1:
            votes = belief.vote_pairs(codes, codes)
            np.fill_diagonal(votes, -1.0)
            order = np.argsort(-votes, axis=None, kind="stable")[: data.top_pairs]
            for flat in order:
                t, a = divmod(int(flat), len(codes))
                if t == a:
                    continue
                why = explain_pair(belief, codes[t], codes[a], threshold=data.threshold)
                pairs.append(PairPrediction(tool=names[t], affected=names[a],
                                            certainty=float(votes[t, a]),
                                            affords=why.affords, explanation=why.text))
        results.append(AffordancePrediction(affordance=name, roles=list(belief.roles),
                                            objects=objects, pairs=pairs))
    return PredictRead(threshold=data.threshold, affordances=results)
