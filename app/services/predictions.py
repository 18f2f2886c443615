"""Predictions: which objects (and pairs) afford what, how certain, and why."""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict

import numpy as np
from pydantic import ValidationError
from pydantic_core import PydanticCustomError, to_json
from sqlalchemy import Connection, bindparam, select, true
from sqlalchemy.orm import Session

from app.exceptions import LimitExceeded
from app.schemas.predictions import MAX_OBJECTS, MAX_RANKED_PAIRS, PredictIn
from app.services.embodied_values import checked_overrides, settled
from graph.beliefs import beliefs_by_name, current_universe, load_all
from graph.errors import InvalidReference
from graph.learning_store import object_codes
from graph.names import name_key
from graph.models import Affordance, Belief, Environment, SchemaRevision
from graph.repositories.common import get_node_by_name
from graph.repositories.objects import objects_of
from learning.errors import LearningError
from learning.explanations import explain_pair_texts
from learning.presupposition import end_to_end_pairs, explained, with_presupposed_texts
from learning.voting import label

__all__ = ["body_digest", "cached_answer", "compute_answer", "top_pairs", "pair_explanations"]


def _candidates(session: Session, data: PredictIn, universe):
    if data.environment is not None:
        environment = get_node_by_name(session, Environment, data.environment, field="environment")
        objects = session.scalars(objects_of(environment)).all()
        return [o.name for o in objects], [o.id for o in objects], object_codes(universe, objects)
    assert data.objects is not None
    schema = {c.name: c.values for c in universe.categories}
    described = []
    for i, o in enumerate(data.objects):
        at = f"objects.{i}"
        overrides = checked_overrides(o.overrides, o.properties, schema, field=f"{at}.overrides")
        described.append(settled(o.properties, o.attributes.as_document(), schema, overrides,
                                 field=f"{at}.properties"))
    try:
        codes = universe.encode_many(described)
    except LearningError as error:
        raise InvalidReference(error.detail, field=error.field) from error
    return [o.name for o in data.objects], [None] * len(data.objects), codes


#: Answers by request body: (environment, state it was computed from, JSON bytes). Predictions
#: are a pure function of the body and that state, and dashboards and robots ask the same
#: question again and again; a hit costs one small query and no parsing.
_CACHE: OrderedDict[bytes, tuple[str | None, tuple, bytes]] = OrderedDict()
_CACHE_SIZE = 256
_CACHE_LOCK = threading.Lock()

#: Everything an answer depends on besides its body, in one round trip: the schema's
#: revision; the environment asked about (id and creation, since SQLite may reuse the id
#: of a deleted one) and the revision of its objects; and each belief's version, with its
#: affordance's name. One row per belief (one of NULLs when there is none).
_STATE = (
    select(SchemaRevision.revision, Environment.id, Environment.created_at,
           Environment.revision, Affordance.name, Belief.id, Belief.version, Belief.created_at)
    .select_from(SchemaRevision)
    .outerjoin(Environment, Environment.name_key == bindparam("environment"))
    .outerjoin(Belief, true())
    .outerjoin(Affordance, Affordance.id == Belief.affordance_id)
    .order_by(Affordance.name))


def _state(db: Session | Connection, environment: str | None) -> tuple:
    """What the answers of requests about ``environment`` (or ad-hoc objects) depend on
    besides the body, as one hashable value read in one query."""
    key = "" if environment is None else name_key(environment)
    return tuple(db.execute(_STATE, {"environment": key}).all())


def body_digest(body: bytes) -> bytes:
    return hashlib.blake2b(body, digest_size=20).digest()


def cached_answer(*, db: Session | Connection, digest: bytes) -> tuple[bytes | None, tuple | None]:
    """The cached JSON answer to the body with this digest if nothing it depends on has
    changed since it was computed (one small query, no parsing), and the state read
    (``None`` when nothing was cached for the body): a miss is computed for that state."""
    with _CACHE_LOCK:
        entry = _CACHE.get(digest)
    if entry is None:
        return None, None
    environment, state, answer = entry
    now = _state(db, environment)
    if now != state:
        return None, now
    with _CACHE_LOCK:
        if digest in _CACHE:
            _CACHE.move_to_end(digest)
    return answer, now


def compute_answer(*, session: Session, body: bytes, digest: bytes,
                   max_objects: int = MAX_OBJECTS,
                   max_ranked_pairs: int = MAX_RANKED_PAIRS) -> bytes:
    """Validate the body (pydantic's ``ValidationError`` if bad; ``LimitExceeded`` past
    ``max_objects`` ad-hoc objects), answer it (at most ``max_ranked_pairs`` ordered pairs
    ranked for a two-role affordance) and cache the answer under its digest."""
    data = PredictIn.model_validate_json(body)
    if data.objects is not None and len(data.objects) > max_objects:
        raise LimitExceeded(f"{len(data.objects)} objects in one prediction; at most "
                            f"{max_objects} (AKG_MAX_BATCH_ITEMS).", field="objects")
    state = _state(session, data.environment)
    answer = to_json(_answer(session, data, max_ranked_pairs))
    with _CACHE_LOCK:
        _CACHE[digest] = (data.environment, state, answer)
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return answer


def _answer(session: Session, data: PredictIn, max_ranked_pairs: int) -> dict:
    universe = current_universe(session)
    names, ids, codes = _candidates(session, data, universe)
    loaded = load_all(session, data.affordances, universe=universe)
    ranked = len(codes) * (len(codes) - 1)
    if ranked > max_ranked_pairs and any(entry.belief.two_role for entry in loaded.values()):
        # Every ordered pair is voted on to rank them, whatever top_pairs asks for.
        field = "objects" if data.objects is not None else "environment"
        raise ValidationError.from_exception_data("PredictIn", [{
            "type": PydanticCustomError(
                "too_many_pairs", "{objects} objects make {pairs} ordered pairs to rank for a "
                "two-role affordance, above the limit of {limit}; predict fewer objects or "
                "only single-role affordances", {"objects": len(codes), "pairs": ranked,
                                                 "limit": max_ranked_pairs}),
            "loc": (field,), "input": len(codes)}])
    # Every belief, for the affordances the asked ones presuppose (cached, read-only).
    beliefs = beliefs_by_name(session, universe=universe)
    return _predict(data, names, ids, codes, loaded, beliefs)


def _predict(data: PredictIn, names, ids, codes, loaded, beliefs) -> dict:
    """The answer as plain data in the shape of :class:`PredictRead` (built from values
    computed here, so it is serialised without a model per object: this is the hot path)."""
    results = []
    for name, loaded in loaded.items():
        belief = loaded.belief
        certainty, texts = explained(beliefs, belief, codes, threshold=data.threshold)
        labels = label(certainty, data.threshold).tolist()
        objects = [{"name": n, "object_id": i, "certainty": c, "affords": a, "explanation": t}
                   for n, i, c, a, t in zip(names, ids, certainty.tolist(), labels, texts)]
        pairs = []
        if belief.two_role and len(codes) > 1:
            votes = end_to_end_pairs(beliefs, belief, codes, codes)
            tools, affected = np.divmod(top_pairs(votes, data.top_pairs), len(codes))
            chosen = votes[tools, affected]
            whys = pair_explanations(belief, codes[tools], codes[affected], chosen,
                                     threshold=data.threshold)
            texts = with_presupposed_texts(beliefs, belief, codes[tools], [w[1] for w in whys],
                                           chosen, threshold=data.threshold)
            whys = [(w[0], t) for w, t in zip(whys, texts)]
            pairs = [{"tool": names[t], "affected": names[a], "certainty": c, "affords": why[0],
                      "explanation": why[1]}
                     for t, a, c, why in zip(tools.tolist(), affected.tolist(), chosen.tolist(),
                                             whys)]
        results.append({"affordance": name, "roles": list(belief.roles), "objects": objects,
                        "pairs": pairs})
    return {"threshold": data.threshold, "affordances": results}


def top_pairs(votes: np.ndarray, k: int) -> np.ndarray:
    """Flat indices into the square ``votes`` of its ``k`` largest off-diagonal entries,
    largest first, ties by index: what a stable sort of every pair gives, for the cost of
    a partition and a sort of ``k``."""
    n = len(votes)
    k = min(k, n * (n - 1))
    if k <= 0:
        return np.empty(0, dtype=np.int64)
    key = -votes.reshape(-1)
    key[:: n + 1] = np.inf  # an object is not paired with itself
    kth = np.partition(key, k - 1)[k - 1]
    # Every pair above the k-th vote, then the lowest-indexed pairs tied with it.
    better = np.flatnonzero(key < kth)
    chosen = np.concatenate([better, np.flatnonzero(key == kth)[: k - len(better)]])
    return chosen[np.lexsort((chosen, key[chosen]))]


def pair_explanations(belief, tools: np.ndarray, affected: np.ndarray, certainty: np.ndarray, *,
                      threshold: float, top: int = 3) -> list[tuple[bool, str]]:
    """(affords, text) per listed pair (:func:`learning.explanations.explain_pair_texts`)."""
    return explain_pair_texts(belief, tools, affected, certainty, threshold=threshold, top=top)
