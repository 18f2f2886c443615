"""Predictions: which objects (and pairs) afford what, how certain, and why."""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict

import numpy as np
from pydantic_core import to_json
from sqlalchemy import Connection, bindparam, select
from sqlalchemy.orm import Session

from app.schemas.predictions import PredictIn
from app.services.beliefs import belief_versions, current_universe, load_all, schema_fingerprint
from graph.errors import InvalidReference
from graph.learning_store import object_codes
from graph.models import Environment, HasValue, Object
from graph.repositories.common import get_node_by_name
from learning.errors import LearningError
from learning.explanations import explain_pair, explain_texts
from learning.voting import label

__all__ = ["predict", "body_digest", "cached_answer", "compute_answer"]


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


#: Answers by request body: (environment, state it was computed from, JSON bytes). Predictions
#: are a pure function of the body and that state, and dashboards and robots ask the same
#: question again and again; a hit costs three small queries and no parsing.
_CACHE: OrderedDict[bytes, tuple[str | None, tuple, bytes]] = OrderedDict()
_CACHE_SIZE = 256
_CACHE_LOCK = threading.Lock()

_ENVIRONMENT_VALUES = (
    select(Object.id, Object.name, HasValue.category_id, HasValue.property_value_id)
    .join(Environment, Environment.id == Object.environment_id)
    .outerjoin(HasValue, HasValue.object_id == Object.id)
    .where(Environment.name == bindparam("environment"))
    .order_by(Object.id, HasValue.category_id))


def _state(db: Session | Connection, environment: str | None) -> tuple:
    """Everything an answer depends on besides the body: schema, beliefs and, for an
    environment, its objects and their values."""
    objects = () if environment is None else tuple(
        db.execute(_ENVIRONMENT_VALUES, {"environment": environment}).all())
    return schema_fingerprint(db), belief_versions(db), objects


def body_digest(body: bytes) -> bytes:
    return hashlib.blake2b(body, digest_size=20).digest()


def cached_answer(*, db: Session | Connection, digest: bytes) -> bytes | None:
    """The cached JSON answer to the body with this digest, if nothing it depends on has
    changed since it was computed (three small reads, no parsing)."""
    with _CACHE_LOCK:
        entry = _CACHE.get(digest)
    if entry is None:
        return None
    environment, state, answer = entry
    if _state(db, environment) != state:
        return None
    with _CACHE_LOCK:
        if digest in _CACHE:
            _CACHE.move_to_end(digest)
    return answer


def compute_answer(*, session: Session, body: bytes, digest: bytes) -> bytes:
    """Validate the body (pydantic's ``ValidationError`` if bad), answer it and cache the
    answer under its digest."""
    data = PredictIn.model_validate_json(body)
    state = _state(session, data.environment)
    answer = to_json(_answer(session, data, state[0]))
    with _CACHE_LOCK:
        _CACHE[digest] = (data.environment, state, answer)
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return answer


def _answer(session: Session, data: PredictIn, fingerprint: tuple) -> dict:
    universe = current_universe(session, fingerprint)
    names, ids, codes = _candidates(session, data, universe)
    return _predict(data, names, ids, codes,
                    load_all(session, data.affordances, universe=universe))


def _predict(data: PredictIn, names, ids, codes, loaded) -> dict:
    """The answer as plain data in the shape of :class:`PredictRead` (built from values
    computed here, so it is serialised without a model per object: this is the hot path)."""
    results = []
    for name, loaded in loaded.items():
        belief = loaded.belief
        certainty = belief.role_vote("tool", codes)
        labels = label(certainty, data.threshold).tolist()
        texts = explain_texts(belief, codes, certainty, role="tool", threshold=data.threshold)
        objects = [{"name": n, "object_id": i, "certainty": c, "affords": a, "explanation": t}
                   for n, i, c, a, t in zip(names, ids, certainty.tolist(), labels, texts)]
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
                pairs.append({"tool": names[t], "affected": names[a],
                              "certainty": float(votes[t, a]), "affords": why.affords,
                              "explanation": why.text})
        results.append({"affordance": name, "roles": list(belief.roles), "objects": objects,
                        "pairs": pairs})
    return {"threshold": data.threshold, "affordances": results}
