"""Affordances that presuppose another: place, stack and insert begin by carrying the tool.

Every attempt to place, stack or insert starts with the robot grasping the tool and
carrying it over the target; only then does the tool meet the surface or the affected
object. Such an affordance *presupposes* carry, and its models are models of the second
stage: **given that the tool was carried, does it stay where it was put?** (an object a
PR2 cannot pick up tells nothing about how it rests). Two things follow, both exact:

- **Evidence by stage.** An attempt whose recorded failure happened before the tool was
  let go (:data:`HOLD_FAILURES`: no grasp fit, it was too heavy, it slipped, ...) never
  reached the stage the affordance's models describe, so it is not evidence about them:
  it is recorded, but it leaves their posterior alone. Any other outcome (a success, a
  failure after the release, or a failure without a stated reason) updates it as usual.
  The first stage is a carry observation in its own right (:func:`carried`): carry's
  belief counts it, "carried" for a success or a failure after the release
  (:data:`RELEASE_FAILURES`), "not carried" for a failure before it; a failure whose
  reason does not say (``not_done``, none) tells carry nothing.
- **End-to-end certainty.** "Can the robot place this?" needs both stages. A model of the
  whole action is a pair (carry model, second-stage model) that accepts an object when
  both do. With independent priors, and each stage's observation depending only on its
  own model, the exact joint posterior over pairs is the product of the two beliefs
  updated stage by stage, so the weight of the pairs that accept an object is the
  product of the two votes, ``carry(tool) × place-given-carried(tool)``: the paper's
  vote, over pairs (a test checks it against the brute-force joint). Because the
  hypothesis language is closed under AND (two conjunctions of per-category value sets
  make one), the pairs describe nothing the language could not already say: the
  expressibility ceiling is unchanged.

An attempt that was **never made** (:data:`NOT_ATTEMPTED`: the executor refused it before
touching anything, e.g. no room left on the tray) is evidence about nothing, whatever
the affordance presupposes: it is recorded, so the experiment closes and says why, but
no posterior moves.

Choosing experiments follows the same split: an attempt teaches the second stage only if
the tool is carried, so it is ranked by the probability of carrying it times the gain of
the outcome given that it was carried. What the first stage may teach carry is not
counted in the ranking: a robot's failure that states no reason does not tell, and
counting it would prefer every tool's stack and insert attempts to its carry attempts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from learning.explanations import explain_texts
from learning.pools import AffordanceBelief
from learning.space import OptionSpace

__all__ = ["HOLD_FAILURES", "RELEASE_FAILURES", "NOT_ATTEMPTED", "informs", "carried", "certainties",
           "explained", "held", "end_to_end", "end_to_end_pairs",
           "with_presupposed_texts", "whole_action_space"]

#: Failure reasons (``effects["failure"]``) of an attempt that ended before the tool was
#: let go: the presupposed carry did not happen. ``not_held`` is the generic one, for an
#: executor that knows the stage but not the cause.
HOLD_FAILURES = frozenset({"too_wide", "too_thin", "unreachable", "missed", "too_heavy",
                           "slipped", "not_held"})
#: Failure reasons of an attempt that failed after the tool was let go: it was carried.
#: ``not_kept`` is the generic one (carried, then it did not stay).
RELEASE_FAILURES = frozenset({"rolled_off", "fell_off", "fell_in", "did_not_fit",
                              "no_opening", "tipped", "off_target", "not_kept"})


#: Failure reasons of an attempt the executor did not make (refused before anything moved:
#: no room where the object was to go): evidence about no model.
NOT_ATTEMPTED = frozenset({"not_attempted"})


def informs(presupposes: str | None, success: bool, effects: Mapping[str, Any] | None) -> bool:
    """Whether an outcome of an affordance that presupposes ``presupposes`` (None: nothing)
    is evidence about its models: not when it was never attempted, nor, when it
    presupposes another, when it failed before the tool was let go."""
    if success or not effects:
        return True
    if effects.get("failure") in NOT_ATTEMPTED:
        return False
    return presupposes is None or effects.get("failure") not in HOLD_FAILURES


def carried(success: bool, effects: Mapping[str, Any] | None) -> bool | None:
    """Whether an attempt of an affordance that presupposes carry carried its tool: yes
    when it succeeded or failed after the release, no when it failed before, None when
    its failure states no reason that tells (``not_done``, none)."""
    if success:
        return True
    reason = (effects or {}).get("failure")
    if reason in NOT_ATTEMPTED:
        return None
    if reason in HOLD_FAILURES:
        return False
    return True if reason in RELEASE_FAILURES else None


def held(beliefs: Mapping[str, AffordanceBelief], belief: AffordanceBelief,
         tools: np.ndarray) -> np.ndarray:
    """Per tool: the posterior probability that the affordance ``belief`` presupposes
    accepts it (ones when it presupposes nothing, or that affordance has no belief yet)."""
    tools = np.asarray(tools, dtype=np.int64)
    first = beliefs.get(belief.presupposes) if belief.presupposes else None
    if first is None or first is belief:
        return np.ones(len(tools))
    return first.role_vote("tool", tools)


def end_to_end(beliefs: Mapping[str, AffordanceBelief], belief: AffordanceBelief,
               tools: np.ndarray) -> np.ndarray:
    """Per object: certainty that it affords ``belief``'s whole action as the tool (for a
    two-role affordance, the tool role's marginal, times the presupposed vote)."""
    tools = np.asarray(tools, dtype=np.int64)
    return belief.role_vote("tool", tools) * held(beliefs, belief, tools)


def certainties(beliefs: Mapping[str, AffordanceBelief], names: Sequence[str],
                tools: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`end_to_end` of each of ``names`` for the same tools, voting each belief once
    (carry's vote is the factor of every affordance that presupposes it)."""
    tools = np.asarray(tools, dtype=np.int64)
    needed = set(names) | {beliefs[n].presupposes for n in names
                           if beliefs[n].presupposes in beliefs}
    own = {n: beliefs[n].role_vote("tool", tools) for n in sorted(needed)}
    out = {}
    for name in names:
        first = beliefs[name].presupposes
        out[name] = own[name] * (own[first] if first in own and first != name else 1.0)
    return out


def end_to_end_pairs(beliefs: Mapping[str, AffordanceBelief], belief: AffordanceBelief,
                     tools: np.ndarray, affected: np.ndarray) -> np.ndarray:
    """``(N, M)`` certainty that tool i with affected j affords the whole two-role action."""
    tools = np.asarray(tools, dtype=np.int64)
    return belief.vote_pairs(tools, affected) * held(beliefs, belief, tools)[:, None]


def with_presupposed_texts(beliefs: Mapping[str, AffordanceBelief], belief: AffordanceBelief,
                           tools: np.ndarray, texts: Sequence[str], certainty: np.ndarray, *,
                           threshold: float) -> list[str]:
    """Explanations of the whole action: where the tool is not likely carried (its
    presupposed vote is under ``threshold``), the reason is that, explained by the
    presupposed affordance's own models; elsewhere ``texts`` as they are.

    ``texts`` explain ``belief``'s own models with the whole action's ``certainty``."""
    tools = np.asarray(tools, dtype=np.int64)
    first = beliefs.get(belief.presupposes) if belief.presupposes else None
    if first is None or first is belief or len(tools) == 0:
        return list(texts)
    carried = first.role_vote("tool", tools)
    low = np.flatnonzero(carried < threshold)
    out = list(texts)
    if len(low) == 0:
        return out
    whys = explain_texts(first, tools[low], carried[low], threshold=threshold)
    for i, why in zip(low.tolist(), whys):
        out[i] = (f"cannot {belief.name} ({float(certainty[i]):.0%}): it must be "
                  f"{first.name} first, and {why}")
    return out


def explained(beliefs: Mapping[str, AffordanceBelief], belief: AffordanceBelief,
              tools: np.ndarray, *, threshold: float) -> tuple[np.ndarray, list[str]]:
    """(whole-action certainty, explanation) of each object as ``belief``'s tool: its own
    models' reasons, or, where the tool is not likely carried, why not."""
    certainty = end_to_end(beliefs, belief, tools)
    texts = explain_texts(belief, tools, certainty, role="tool", threshold=threshold)
    return certainty, with_presupposed_texts(beliefs, belief, tools, texts, certainty,
                                             threshold=threshold)


def whole_action_space(first: OptionSpace, second: OptionSpace) -> OptionSpace:
    """The models of the whole action as one space: every (``first`` model, ``second``
    model) pair accepts where both do, which is the model allowing, per category, the
    intersection of their values (the language is closed under AND; a pair whose sets
    do not meet in some category accepts nothing). Distinct intersections only: a
    ceiling over it is the best whole-action model the two pools can make."""
    if first.universe != second.universe:
        raise ValueError("the two spaces must be over one universe")
    options = []
    for a, b, n in zip(first.options, second.options, first.universe.sizes):
        full = (1 << n) - 1
        masks = sorted({x & y for x in a for y in b}, key=lambda m: (m != full, m))
        options.append(tuple(masks))
    return OptionSpace(first.universe, tuple(options))
