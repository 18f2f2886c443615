"""Pools that grow when the evidence says every model in them is wrong.

A pool is generated from demonstrations alone (:mod:`learning.generation`): in a room
the demonstrations did not cover it can hold no model that explains what the robot's
own experiments show. Two rules decide when and how it grows.

**When: the best model's mistakes exceed what the noise allows.** Under the noise model
(an outcome contradicts the true model with probability ε), the true model's mistakes
after ``n`` outcomes are Binomial(n, ε). The pool is *poorly explained* when even its
best model's count ``d`` is that unlikely: ``P(Binomial(n, ε) >= d) < ALPHA``. The best
of many models has fewer mistakes than a typical one, so the test errs towards not
growing. With ε = 0 no model may make a mistake and the pool never grows this way.

**How: the salience rule over demonstrations and outcomes together.** A successful
experiment is a positive example like a demonstration; a failure is a negative one.
Per category the grown pool offers what the demonstrations' pool offered, and also

- exactly the values seen among the positives, when every one of them is salient (the
  demonstrations' rule, :func:`learning.generation.generate_space`, over more examples);
- the salient values of the positives without those the failures show more often
  than the successes (P(v | negative) > P(v | positive)). This option may reject a value
  a demonstration showed: a person's demonstration says what a person could do, the
  robot's own failures what it cannot, and the posterior weighs only the outcomes.

The demonstrations' options stay, so a grown pool holds every model the demonstrations
gave: growing adds models, never removes one.

**Exactly.** Outcomes are applied in order; after each one the test is run, and when it
fails (and the outcome count has at least doubled since the last attempt, so a pool that
no model of the language can fit is looked at O(log n) times) and the grown pool differs
from the current one, the pool is replaced by the grown
one generated from the demonstrations and the outcomes so far, and those outcomes are
replayed over it. The online path (an outcome recorded over HTTP) runs the same test
after the same outcome and rebuilds by the same replay, so the stored posterior always
equals :func:`learning.replay.replay` of the evidence, and its mistake counts are those
of a plain Bayesian update of every outcome over the final pool.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from learning.belief import PairBelief, RoleBelief
from learning.generation import PoolCounts, correlations, salient_masks
from learning.pools import AffordanceBelief, Demonstration, Outcome
from learning.space import OptionSpace
from learning.universe import Universe

__all__ = ["ALPHA", "misfit", "best_mistakes", "poorly_explained", "should_try", "grown_space",
           "grow"]

#: The test's level: a pool grows when its best model's mistakes are less likely than
#: this under the noise level.
ALPHA = 0.01


def misfit(outcomes: int, mistakes: int, epsilon: float) -> float:
    """P(Binomial(outcomes, ε) >= mistakes): how likely the true model makes at least
    ``mistakes`` mistakes in ``outcomes`` outcomes (1 when it makes none).

    >>> round(misfit(20, 5, 0.05), 4)
    0.0026
    >>> misfit(20, 0, 0.05)
    1.0
    """
    if mistakes <= 0:
        return 1.0
    if epsilon == 0 or mistakes > outcomes:
        return 0.0
    # The upper tail summed term by term in log space (scipy.stats would cost every
    # process that imports the service half a second).
    log_e, log_q = math.log(epsilon), math.log1p(-epsilon)
    top = math.lgamma(outcomes + 1)
    return min(1.0, math.fsum(
        math.exp(top - math.lgamma(k + 1) - math.lgamma(outcomes - k + 1) + k * log_e
                 + (outcomes - k) * log_q) for k in range(mistakes, outcomes + 1)))


def best_mistakes(belief: AffordanceBelief) -> int:
    """The fewest mistakes any model of the pool (for pairs: any triple) has made."""
    inner = belief.single if belief.single is not None else belief.pair
    return int(inner.mistakes.min()) if inner.mistakes.size else 0


def poorly_explained(belief: AffordanceBelief, outcomes: int, alpha: float = ALPHA) -> bool:
    """Whether ``belief``'s best model has too many mistakes for its noise level after
    ``outcomes`` outcomes (never with ε = 0: see the module docstring)."""
    if belief.epsilon == 0 or outcomes == 0:
        return False
    return misfit(outcomes, best_mistakes(belief), belief.epsilon) < alpha


def should_try(belief: AffordanceBelief, outcomes: int) -> bool:
    """Whether to attempt growing after ``outcomes`` outcomes: the pool is poorly explained,
    and the count has at least doubled since the last attempt (``belief.grown_at``), so
    a pool that stays poorly explained (outcomes no model of the language fits) costs a
    look at the evidence O(log n) times, not after every outcome."""
    if belief.grown_at and outcomes < 2 * belief.grown_at:
        return False
    return poorly_explained(belief, outcomes)


def grown_space(universe: Universe, base: OptionSpace, positives: np.ndarray,
                negatives: np.ndarray, threshold: float) -> tuple[OptionSpace, PoolCounts]:
    """``base``'s options with the two grown options of each category (module docstring).

    ``positives`` (demonstrations and successes) and ``negatives`` (failures) are
    ``(n, categories)`` codes; for relations, the pairs' relation codes.
    """
    positive = correlations(universe, positives)
    negative = (correlations(universe, negatives) if len(negatives)
                else [np.zeros(n) for n in universe.sizes])
    salient = salient_masks(positive, threshold)
    options = []
    for c, n in enumerate(universe.sizes):
        full = (1 << n) - 1
        seen = int(sum(1 << v for v in np.flatnonzero(positive[c] > 0)))
        contrast = salient[c] & ~int(sum(1 << v for v in np.flatnonzero(
            negative[c] > positive[c])))
        grown = [seen] if seen == salient[c] else []
        grown.append(contrast)
        # A space may list fewer categories than the universe (one stored by hand): the
        # rest are unconstrained.
        masks = list(base.options[c]) if c < len(base.options) else [full]
        for mask in grown:
            if mask and mask != full and mask not in masks:
                masks.append(mask)
        options.append((masks[0], *sorted(masks[1:])))
    space = OptionSpace(universe, tuple(options))
    return space, PoolCounts(2 ** universe.n_values,
                             2 ** sum(bin(m).count("1") for m in salient), space.size)


def _codes(rows: Sequence[np.ndarray], width: int) -> np.ndarray:
    return (np.stack(rows).astype(np.int64) if rows
            else np.empty((0, width), dtype=np.int64))


def _role_examples(universe: Universe, role: str, rows: Sequence) -> np.ndarray:
    """The codes ``role``'s pool sees of these demonstrations or outcomes."""
    width = len(universe.categories)
    if role == "relation":
        if not rows:
            return np.empty((0, len(universe.relational().categories)), dtype=np.int64)
        return universe.relate(_codes([r.tool for r in rows], width),
                               _codes([r.affected for r in rows], width))
    return _codes([getattr(r, role) for r in rows], width)


def grow(belief: AffordanceBelief, demonstrations: Sequence[Demonstration],
         outcomes: Sequence[Outcome], threshold: float) -> AffordanceBelief | None:
    """The belief over ``belief``'s pools grown from ``demonstrations`` and ``outcomes``
    (all of this affordance, in order), with those outcomes applied; None when growing
    would change no pool."""
    universe = belief.universe
    won = [o for o in outcomes if o.success]
    lost = [o for o in outcomes if not o.success]
    spaces, counts = {}, {}
    for role in belief.pool_names():
        over = universe.relational() if role == "relation" else universe
        if not over.categories:  # no ordinal category: the one relational model
            spaces[role], counts[role] = belief.space(role), belief.counts[role]
            continue
        demo = _role_examples(universe, role, demonstrations)
        spaces[role], counts[role] = grown_space(
            over, belief.space(role), np.concatenate([demo, _role_examples(universe, role, won)]),
            _role_examples(universe, role, lost), threshold)
    if all(spaces[r].options == belief.space(r).options for r in spaces):
        return None
    inner = belief.single if belief.single is not None else belief.pair
    if belief.pair is None:
        grown = AffordanceBelief(belief.name, belief.roles, universe, counts,
                                 single=RoleBelief(spaces["tool"], inner.epsilon, inner.floor),
                                 presupposes=belief.presupposes)
    else:
        grown = AffordanceBelief(
            belief.name, belief.roles, universe, counts, presupposes=belief.presupposes,
            pair=PairBelief.of(spaces["tool"], spaces["affected"], spaces["relation"],
                               inner.epsilon, inner.floor))
    for outcome in outcomes:
        grown.update(outcome.tool, outcome.affected, outcome.success)
    return grown
