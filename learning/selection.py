"""Choosing experiments: information gain of every candidate, and the ideal-object request.

A candidate experiment is (affordance, tool, affected or none) over the available
objects: every object for single-role affordances, every ordered pair of distinct
objects for two-role ones. Ties are broken by affordance name, then tool index, then
affected index, so the ranking is deterministic.

A caller may set cases aside (``exclude``: per affordance, the (tool, affected) index
pairs, affected -1 for single-role ones), as the service does with cases already tried
as often as a run allows: where no hypothesis fits the evidence, the posterior can stay
split on a few cases for good, and their information gain (which only sees the vote)
never falls, so without a cap the loop would repeat them to its budget.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from learning.contraction import grid_votes
from learning.errors import InvalidParameter
from learning.information import gain_from_vote, predictive
from learning.pools import AffordanceBelief
from learning.presupposition import held

__all__ = ["RankedExperiment", "IdealRequest", "candidate_table", "select_experiments",
           "ideal_experiment", "best_gain", "Excluded", "open_cases"]

#: Per affordance, cases set aside: an ``(m, 2)`` array of (tool, affected) object
#: indices, affected -1 for single-role affordances.
Excluded = Mapping[str, np.ndarray]

_TIE_DECIMALS = 12


@dataclass(frozen=True)
class RankedExperiment:
    """A candidate experiment with what it is expected to teach."""

    affordance: str
    tool: int
    affected: int | None
    gain: float
    p_success: float
    vote: float
    informs: tuple[str, ...]


@dataclass(frozen=True)
class IdealRequest:
    """"An object (pair) with these properties would teach most."""

    affordance: str
    properties: dict[str, dict[str, str]]
    relations: dict[str, str] | None
    gain: float
    p_success: float
    informs: tuple[str, ...]
    #: Per role and category, the values interchangeable with the one named (the same
    #: acceptance in every model of the pool and of the one it presupposes; an ordinal
    #: category of a pair only its own value, as relations read it): any object with a
    #: value of each set teaches the same.
    alternatives: dict[str, dict[str, tuple[str, ...]]] = field(default_factory=dict)


def _informs(belief: AffordanceBelief,
             context: Mapping[str, AffordanceBelief] | None = None) -> tuple[str, ...]:
    own = tuple(f"{belief.name}/{role}" for role in belief.pool_names())
    if context is not None and belief.presupposes in context:
        return own + (f"{belief.presupposes}/tool",)
    return own


def open_cases(tool: np.ndarray, affected: np.ndarray, excluded: np.ndarray | None
               ) -> np.ndarray:
    """Which of the candidates (``tool``, ``affected``) are not among ``excluded``."""
    if excluded is None or len(excluded) == 0:
        return np.ones(len(tool), dtype=bool)
    excluded = np.asarray(excluded, dtype=np.int64).reshape(-1, 2)
    width = int(max(tool.max(initial=0), affected.max(initial=0), excluded.max())) + 2
    key = lambda t, a: t * width + (a + 1)  # noqa: E731 (affected -1 maps to 0)
    return ~np.isin(key(tool, affected), key(excluded[:, 0], excluded[:, 1]))


def candidate_table(belief: AffordanceBelief, objects: np.ndarray,
                    excluded: np.ndarray | None = None):
    """Arrays (tool, affected, vote) of every candidate experiment of one affordance,
    less the ``excluded`` (tool, affected) cases."""
    objects = np.asarray(objects, dtype=np.int64)
    n = len(objects)
    if not belief.two_role:
        tool, affected, vote = np.arange(n), np.full(n, -1), belief.vote(objects)
    else:
        votes = belief.vote_pairs(objects, objects)
        tool, affected = np.nonzero(~np.eye(n, dtype=bool))
        vote = votes[tool, affected]
    if excluded is not None and len(excluded):
        keep = open_cases(tool, affected, excluded)
        tool, affected, vote = tool[keep], affected[keep], vote[keep]
    return tool, affected, vote


def select_experiments(
    beliefs: Mapping[str, AffordanceBelief], objects: np.ndarray, k: int = 1,
    exclude: Excluded | None = None, context: Mapping[str, AffordanceBelief] | None = None,
) -> list[RankedExperiment]:
    """The ``k`` candidate experiments of largest information gain, over all affordances
    of ``beliefs`` (less the ``exclude`` cases). ``context``: beliefs of the affordances
    they presuppose, when ``beliefs`` leaves those out."""
    context = {**(context or {}), **beliefs}
    if not isinstance(k, int) or k < 1:
        raise InvalidParameter(f"k must be a positive integer, not {k!r}", field="k")
    rows = []
    for index, name in enumerate(sorted(beliefs)):
        belief = beliefs[name]
        tool, affected, vote = candidate_table(belief, objects, (exclude or {}).get(name))
        # An attempt of an affordance that presupposes carry teaches its own models only
        # if the tool is carried: the chance of that times the gain given that it was.
        # (What its first stage may teach carry is not counted: a failure that states no
        # reason does not tell, so carry's own attempts are what resolve carry.)
        carried = held(context, belief, np.asarray(objects, dtype=np.int64))[tool]
        gain = carried * gain_from_vote(vote, belief.epsilon)
        rows.append((np.full(len(tool), index), tool, affected, vote, gain, carried))
    if not rows:
        return []
    which, tool, affected, vote, gain, carried = (np.concatenate(parts) for parts in zip(*rows))
    order = np.lexsort((affected, tool, which, -np.round(gain, _TIE_DECIMALS)))[:k]
    names = sorted(beliefs)
    out = []
    for i in order:
        belief = beliefs[names[which[i]]]
        out.append(RankedExperiment(
            belief.name, int(tool[i]), None if affected[i] < 0 else int(affected[i]),
            float(gain[i]), float(carried[i] * predictive(vote[i], belief.epsilon)),
            float(carried[i] * vote[i]), _informs(belief, context)))
    return out


def best_gain(beliefs: Mapping[str, AffordanceBelief], objects: np.ndarray,
              exclude: Excluded | None = None) -> float:
    best = select_experiments(beliefs, objects, 1, exclude) if beliefs and len(objects) else []
    return best[0].gain if best else 0.0


def _reduce(accept, keep: set[int] = frozenset()):
    """Per category, the distinct columns of the acceptance matrix (values no model tells
    apart), each represented by its lowest value; categories in ``keep`` stay whole."""
    reduced, representatives = [], []
    for c, a in enumerate(accept):
        if c in keep:
            reduced.append(a)
            representatives.append(np.arange(a.shape[1]))
            continue
        _, first = np.unique(a, axis=1, return_index=True)
        first = np.sort(first)
        reduced.append(a[:, first])
        representatives.append(first)
    return reduced, representatives


def _alternatives(universe, accept, codes, keep=frozenset()) -> dict[str, tuple[str, ...]]:
    """Per category, the values whose acceptance column (``accept``, stacked as by
    :func:`_stacked`) equals that of the chosen code; only the code in ``keep``."""
    out = {}
    for c, (category, a) in enumerate(zip(universe.categories, accept)):
        v = int(codes[c])
        same = [v] if c in keep else [w for w in range(a.shape[1])
                                      if np.array_equal(a[:, w], a[:, v])]
        out[category.name] = tuple(category.values[w] for w in same)
    return out


def _decode(representatives, reduced_index, shape) -> np.ndarray:
    position = np.unravel_index(int(reduced_index), shape)
    return np.array([int(r[p]) for r, p in zip(representatives, position)], dtype=np.int64)


def _first_best(gain: np.ndarray) -> int:
    rounded = np.round(gain.reshape(-1), _TIE_DECIMALS)
    return int(np.flatnonzero(rounded == rounded.max())[0])


def _first_of(belief: AffordanceBelief, context: Mapping[str, AffordanceBelief] | None):
    """The single-role belief ``belief`` presupposes, when ``context`` holds it."""
    first = (context or {}).get(belief.presupposes) if belief.presupposes else None
    return first if first is not None and first is not belief and first.single else None


def ideal_experiment(belief: AffordanceBelief,
                     context: Mapping[str, AffordanceBelief] | None = None) -> IdealRequest:
    """The property combination (a pair's, for two-role affordances) of largest gain over
    *every* combination of category values, computed exactly. For an affordance that
    presupposes another whose belief ``context`` holds, the gain is, as for available
    objects, the chance that it accepts the tool times the gain given that it does."""
    universe = belief.universe
    first = _first_of(belief, context)
    if not belief.two_role:
        single = belief.single
        assert single is not None
        # Values that no model (of this pool or the presupposed one) tells apart give
        # equal votes: search their distinct columns.
        extra = first.single.space.accept if first is not None else None
        reduced, representatives = _reduce(_stacked(single.space.accept, extra))
        vote = grid_votes(single.weights, _rows(reduced, single.space.accept)) / single.total
        carried = (grid_votes(first.single.weights, _rows(reduced, extra, below=True))
                   / first.single.total) if first is not None else np.ones(vote.shape)
        gain = carried * gain_from_vote(vote, belief.epsilon)
        best = _first_best(gain)
        codes = _decode(representatives, best, vote.shape)
        return IdealRequest(belief.name, {"tool": universe.decode(codes)}, None,
                            float(gain.reshape(-1)[best]),
                            float(carried.reshape(-1)[best]
                                  * predictive(vote.reshape(-1)[best], belief.epsilon)),
                            _informs(belief, context),
                            {"tool": _alternatives(universe, _stacked(single.space.accept,
                                                                      extra), codes)})
    return _ideal_pair(belief, first, context)


def ranked_ideals(beliefs: Mapping[str, AffordanceBelief],
                  context: Mapping[str, AffordanceBelief] | None = None) -> list[IdealRequest]:
    """:func:`ideal_experiment` of every belief, largest gain first (ties by affordance)."""
    return sorted((ideal_experiment(b, context) for b in beliefs.values()),
                  key=lambda r: (-round(r.gain, 12), r.affordance))


def _stacked(accept, extra):
    """Per category, the acceptance rows of a pool, and below them another pool's."""
    if extra is None:
        return list(accept)
    return [np.vstack([a, b]) for a, b in zip(accept, extra)]


def _rows(reduced, accept, *, below: bool = False):
    """The rows of one pool (the upper ones, or with ``below`` the lower) of
    :func:`_stacked` acceptance, reduced to the distinct columns."""
    if accept is None:
        return reduced
    out = []
    for r, a in zip(reduced, accept):
        n = a.shape[0]
        out.append(r[-n:] if below else r[:n])
    return out


def _profiles(groups, universe, ordinal: Sequence[int], first: AffordanceBelief | None = None):
    """Distinct (accepted counts per group, ordinal values) over all value combinations,
    with the lowest combination showing each, as (counts, codes, grid index, presupposed
    vote: ones without ``first``; with it, the profiles also tell its votes apart)."""
    extra = first.single.space.accept if first is not None else None
    stacked, representatives = _reduce(_stacked(groups.space.accept, extra), set(ordinal))
    reduced = _rows(stacked, groups.space.accept if extra is not None else None)
    dense = groups.onehot().toarray().reshape(*groups.space.shape, groups.n_groups)
    counts = grid_votes(dense, reduced)  # (groups, *reduced sizes)
    flat = counts.reshape(groups.n_groups, -1).T
    carried = (grid_votes(first.single.weights, _rows(stacked, extra, below=True)).reshape(-1)
               / first.single.total) if first is not None else np.ones(len(flat))
    shape = counts.shape[1:]
    positions = np.indices(shape).reshape(len(shape), -1).T if shape else np.zeros((1, 0), int)
    codes = np.stack([r[positions[:, c]] for c, r in enumerate(representatives)], axis=1) \
        if shape else positions
    keys = np.concatenate([flat, codes[:, ordinal].astype(np.float64), carried[:, None]],
                          axis=1)
    _, lowest = np.unique(keys, axis=0, return_index=True)
    lowest = np.sort(lowest)
    index = np.ravel_multi_index(codes[lowest].T, universe.sizes) if shape else lowest
    return flat[lowest], codes[lowest], index, carried[lowest]


def _ideal_pair(belief: AffordanceBelief, first: AffordanceBelief | None = None,
                context: Mapping[str, AffordanceBelief] | None = None) -> IdealRequest:
    pair = belief.pair
    assert pair is not None
    universe = belief.universe
    ordinal = [i for i, c in enumerate(universe.categories) if c.ordinal]
    kt, tool_codes, tool_index, carried = _profiles(pair.tool, universe, ordinal, first)
    ka, affected_codes, affected_index, _ = _profiles(pair.affected, universe, ordinal)
    relational = universe.relational()
    kr = pair.relation.grid_counts().reshape(pair.relation.n_groups, -1)
    weights = np.array([3 ** (len(ordinal) - 1 - j) for j in range(len(ordinal))], dtype=np.int64)
    best = (-1.0, 0, 0, 0.0, 1.0)
    per_tool = len(ka) * pair.affected.n_groups * pair.relation.n_groups
    chunk = max(1, int(4e6 // max(1, per_tool)))
    for start in range(0, len(kt), chunk):
        stop = min(start + chunk, len(kt))
        rel = universe.relate(tool_codes[start:stop, None, :], affected_codes[None, :, :])
        rel_index = rel @ weights if ordinal else np.zeros(rel.shape[:2], dtype=np.int64)
        q = np.einsum("ug,gak->uak", kt[start:stop], pair.joint, optimize=True)
        p = np.einsum("uak,va->uvk", q, ka, optimize=True)
        vote = np.einsum("uvk,kuv->uv", p, kr[:, rel_index]) / pair.total
        gain = carried[start:stop, None] * gain_from_vote(vote, belief.epsilon)
        top = np.round(gain, _TIE_DECIMALS)
        u, v = np.unravel_index(int(np.argmax(top)), top.shape)
        # Profiles are in grid order, so the first strict maximum is the lowest index.
        if top[u, v] > best[0]:
            best = (float(top[u, v]), int(tool_index[start + u]), int(affected_index[v]),
                    float(vote[u, v]), float(carried[start + u]))
    _, t, a, vote, carry = best
    tool = np.array(np.unravel_index(t, universe.sizes))
    affected = np.array(np.unravel_index(a, universe.sizes))
    relations = relational.decode(universe.relate(tool, affected)) if ordinal else {}
    extra = first.single.space.accept if first is not None else None
    keep = set(ordinal)
    return IdealRequest(
        belief.name,
        {"tool": universe.decode(tool), "affected": universe.decode(affected)},
        relations, float(carry * gain_from_vote(vote, belief.epsilon)),
        float(carry * predictive(vote, belief.epsilon)), _informs(belief, context),
        {"tool": _alternatives(universe, _stacked(pair.tool.space.accept, extra), tool, keep),
         "affected": _alternatives(universe, list(pair.affected.space.accept), affected, keep)})
