"""Causal explanations read off the posterior, not templated per object.

For a rejected object, the property values whose rejection carries most of the model
weight ("cannot carry: size=large is rejected by 97% of model weight"); for an accepted
one, the heaviest models that accept it and the constraints it meets in them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from learning.contraction import marginals
from learning.generation import check_threshold
from learning.pools import AffordanceBelief

__all__ = ["Reason", "Explanation", "PairExplanation", "explain", "explain_pair"]


@dataclass(frozen=True)
class Reason:
    """A property value (or relation) and the share of model weight that rejects/requires it."""

    category: str
    value: str
    weight: float


@dataclass(frozen=True)
class Explanation:
    affordance: str
    role: str
    certainty: float
    affords: bool
    rejected_by: tuple[Reason, ...]
    satisfied: tuple[Reason, ...]
    models: tuple[tuple[str, float], ...]
    text: str


def explain(
    belief: AffordanceBelief,
    codes: np.ndarray,
    *,
    role: str = "tool",
    threshold: float = 0.33,
    top: int = 3,
) -> Explanation:
    """Why ``role``'s pool of ``belief`` accepts or rejects the object (or relation) ``codes``."""
    check_threshold(threshold)
    space = belief.space(role)
    codes = np.asarray(codes, dtype=np.int64)
    weights = belief.model_weights(role)
    weights = weights / weights.sum()
    per_category = marginals(weights) if weights.ndim else []
    rejected, satisfied = [], []
    for c, (category, accept, marginal) in enumerate(
            zip(space.universe.categories, space.accept, per_category)):
        value = category.values[int(codes[c])]
        allows = accept[:, int(codes[c])]
        constrains = accept.sum(axis=1) < accept.shape[1]
        share_rejecting = float(marginal @ (1 - allows))
        share_requiring = float(marginal @ (allows * constrains))
        if share_rejecting > 1e-12:
            rejected.append(Reason(category.name, value, share_rejecting))
        if share_requiring > 1e-12:
            satisfied.append(Reason(category.name, value, share_requiring))
    rejected.sort(key=lambda r: (-r.weight, r.category))
    satisfied.sort(key=lambda r: (-r.weight, r.category))
    accepting = (weights * space.accepts(codes)).reshape(-1)
    k = min(top, int(np.count_nonzero(accepting)))
    heaviest = np.argsort(-accepting, kind="stable")[:k]
    models = tuple((space.model(int(i)).logic(belief.name), float(accepting[i])) for i in heaviest)
    certainty = float(accepting.sum())
    affords = certainty >= threshold
    what = f"{belief.name} ({role})" if belief.two_role else belief.name
    if affords:
        needs = ", ".join(f"{r.category}={r.value}" for r in satisfied[:top]) or "no constraint"
        text = f"can {what} ({certainty:.0%}): meets {needs}"
    else:
        because = "; ".join(f"{r.category}={r.value} is rejected by {r.weight:.0%} of model weight"
                            for r in rejected[:top])
        text = f"cannot {what} ({certainty:.0%}): {because or 'no single value explains it'}"
    return Explanation(belief.name, role, certainty, affords, tuple(rejected), tuple(satisfied),
                       models, text)


@dataclass(frozen=True)
class PairExplanation:
    """Why a (tool, affected) pair would or would not succeed, across the three pools."""

    affordance: str
    certainty: float
    affords: bool
    rejected_by: tuple[tuple[str, Reason], ...]
    roles: dict[str, Explanation]
    text: str


def explain_pair(
    belief: AffordanceBelief,
    tool: np.ndarray,
    affected: np.ndarray,
    *,
    threshold: float = 0.33,
    top: int = 3,
) -> PairExplanation:
    """Explain a two-role experiment: the joint certainty, and per pool (tool, affected,
    relation) the values whose rejection carries most of that pool's model weight."""
    check_threshold(threshold)
    tool = np.asarray(tool, dtype=np.int64)
    affected = np.asarray(affected, dtype=np.int64)
    relation = belief.universe.relate(tool, affected)
    roles = {"tool": explain(belief, tool, role="tool", threshold=threshold, top=top),
             "affected": explain(belief, affected, role="affected", threshold=threshold, top=top),
             "relation": explain(belief, relation, role="relation", threshold=threshold, top=top)}
    certainty = float(belief.vote_pairs(tool[None], affected[None])[0, 0])
    rejected = sorted(((role, r) for role, e in roles.items() for r in e.rejected_by),
                      key=lambda item: (-item[1].weight, item[0], item[1].category))
    affords = certainty >= threshold
    if affords:
        text = f"can {belief.name} ({certainty:.0%})"
    else:
        because = "; ".join(
            f"{'relation ' if role == 'relation' else role + ' '}{r.category}={r.value} is "
            f"rejected by {r.weight:.0%} of {role} model weight" for role, r in rejected[:top])
        text = f"cannot {belief.name} ({certainty:.0%}): {because or 'no single value explains it'}"
    return PairExplanation(belief.name, certainty, affords, tuple(rejected), roles, text)
