"""Votes of a weight tensor over a product space, for many objects or for every value combination.

The acceptance of an object factorises over categories, so the weighted vote
``A(o) = Σ_m w_m Π_c accept_c[m_c, o_c]`` is a chain of per-category contractions of the
weight tensor. Objects are grouped by their value prefix, category by category, so each
step touches each weight once per distinct prefix: a few passes over the weights instead
of one pass per object.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["votes", "grid_votes", "marginals"]

_LOOP_PREFIXES = 48
#: At or below this many (objects x weights), votes come from the dense acceptance matrix:
#: for small pools one matrix product beats grouping objects by prefix.
_DENSE_CELLS = 1 << 16
#: Keys below this bound (and below 8 x the number of objects) are grouped by marking
#: them in a table of that size instead of sorting them: O(N + bound), no argsort.
_COUNTING_BOUND = 1 << 24


def _distinct(keys: np.ndarray, bound: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(keys, return_inverse=True)`` for integer keys in ``[0, bound)``."""
    if bound > min(_COUNTING_BOUND, 8 * len(keys) + 1024):
        return np.unique(keys, return_inverse=True)
    seen = np.zeros(bound, dtype=bool)
    seen[keys] = True
    distinct = np.flatnonzero(seen)
    index = np.empty(bound, dtype=np.int64)
    index[distinct] = np.arange(len(distinct))
    return distinct, index[keys]


def _order(accept: Sequence[np.ndarray], objects: np.ndarray) -> list[int]:
    # Cheapest first: few distinct values to branch on, many options to contract away.
    # Distinct values per category by counting (codes are small integers): no sort.
    distinct = [int(np.count_nonzero(np.bincount(column - column.min())))
                for column in objects.T]
    return sorted(range(len(accept)), key=lambda c: (distinct[c] / accept[c].shape[0], c))


def votes(weights: np.ndarray, accept: Sequence[np.ndarray], objects: np.ndarray) -> np.ndarray:
    """Weighted votes of many objects.

    Parameters
    ----------
    weights
        Tensor of shape ``(|O_1|, ..., |O_C|, *channels)``.
    accept
        Per category, the ``(|O_c|, n_c)`` 0/1 acceptance matrix of its options.
    objects
        ``(N, C)`` value codes.

    Returns
    -------
    ndarray of shape ``(N, *channels)``: ``Σ_m weights[m] · accepts(m, o)``.
    """
    objects = np.asarray(objects, dtype=np.int64)
    n_categories = len(accept)
    channels = weights.shape[n_categories:]
    if len(objects) == 0:
        return np.zeros((0, *channels))
    if n_categories == 0:
        return np.broadcast_to(weights, (len(objects), *channels)).copy()
    if len(objects) * weights.size <= _DENSE_CELLS:
        return _dense_votes(weights, accept, objects)
    order = _order(accept, objects)
    x = np.transpose(weights, order + list(range(n_categories, weights.ndim)))
    x = x.reshape(1, *x.shape)
    prefix = np.zeros(len(objects), dtype=np.int64)
    for c in order:
        n = accept[c].shape[1]
        keys, inverse = _distinct(prefix * n + objects[:, c], x.shape[0] * n)
        parents, values = np.divmod(keys, n)
        rest = x.shape[2:]
        flat = x.reshape(x.shape[0], x.shape[1], -1)
        a = accept[c][:, values]  # (|O_c|, Q)
        if x.shape[0] <= _LOOP_PREFIXES:
            out = np.empty((len(keys), flat.shape[2]))
            # keys are sorted, so each parent's rows are one run
            starts = np.flatnonzero(np.r_[True, parents[1:] != parents[:-1]])
            for start, stop in zip(starts, np.r_[starts[1:], len(keys)]):
                out[start:stop] = a[:, start:stop].T @ flat[parents[start]]
        else:
            out = np.einsum("qir,iq->qr", flat[parents], a, optimize=True)
        x = out.reshape(len(keys), *rest)
        prefix = inverse.reshape(-1)
    return x[prefix]


def _dense_votes(weights: np.ndarray, accept: Sequence[np.ndarray],
                 objects: np.ndarray) -> np.ndarray:
    """:func:`votes` through the ``(N, models)`` acceptance matrix."""
    shape = weights.shape[: len(accept)]
    acceptance = np.ones((len(objects), *shape))
    for c, a in enumerate(accept):
        along = [1] * len(shape)
        along[c] = shape[c]
        acceptance *= a[:, objects[:, c]].T.reshape(len(objects), *along)
    flat = weights.reshape(acceptance[0].size, -1)
    return (acceptance.reshape(len(objects), -1) @ flat).reshape(len(objects),
                                                                *weights.shape[len(accept):])


def grid_votes(weights: np.ndarray, accept: Sequence[np.ndarray]) -> np.ndarray:
    """Votes of every value combination: a tensor of shape ``(n_1, ..., n_C)``."""
    x = weights
    for a in accept:
        # Contract the leading option axis; its value axis goes to the end.
        x = np.tensordot(x, a, axes=([0], [0]))
    return x


def marginals(weights: np.ndarray) -> list[np.ndarray]:
    """The weight summed onto each category's option axis."""
    axes = tuple(range(weights.ndim))
    return [weights.sum(axis=tuple(a for a in axes if a != c)) for c in axes]
