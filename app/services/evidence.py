"""Keeping the stored posterior equal to a replay of the recorded evidence.

Every write that changes an affordance's evidence — generating its pools, correcting or
deleting an action, recording a demonstration or an action directly — ends here, in the
writer's transaction: the pools are generated again from the demonstrations and every
outcome is replayed in order, under the locks outcomes take, so no outcome is lost and
no write lets the posterior drift from the evidence. The learning curve is kept: the
rebuild is one more point on it, marked with its reason.
"""

from __future__ import annotations

from collections.abc import Iterable

from sqlalchemy.orm import Session

from app.exceptions import NoDemonstrations
from graph.beliefs import Loaded, current_universe
from graph.evidence import evidence_of, lock_affordance, outcome_count
from graph.learning_store import append_history, is_stale, lock_belief, save_belief
from graph.models import Affordance, Belief
from graph.repositories.events import emit
from graph.repositories.pools import pools_of, stored_beliefs
from learning.belief import PRUNE_FLOOR
from learning.growth import should_try
from learning.replay import after_outcome, replay

__all__ = ["rebuild", "evidence_changed", "rebuild_stale", "grow_after_outcome",
           "REBUILD_EVENTS"]

#: Why a belief was rebuilt, as its learning curve marks it ("grown": an outcome left its
#: pools poorly explained, :mod:`learning.growth`).
REBUILD_EVENTS = ("generated", "corrected", "rebuilt", "grown")


def rebuild(*, session: Session, affordance: Affordance, event: str,
            threshold: float | None = None, epsilon: float | None = None,
            field: str = "affordance") -> Belief | None:
    """Generate ``affordance``'s pools from its demonstrations and replay its outcomes.

    Without ``threshold``/``epsilon`` the stored belief's are kept, and an affordance with
    no belief yet is left alone (``None``). Flushes; the caller commits.
    """
    assert event in REBUILD_EVENTS, event
    lock_affordance(session, affordance.id)
    existing = lock_belief(session, affordance.id)
    if existing is None and threshold is None:
        return None
    threshold = existing.threshold if threshold is None else threshold
    epsilon = existing.epsilon if epsilon is None else epsilon
    floor = existing.floor if existing is not None else PRUNE_FLOOR
    universe = current_universe(session)
    demos, outcomes = evidence_of(session, affordance, universe)
    if not demos:
        raise NoDemonstrations(
            f"No demonstrations of {affordance.name!r}"
            + (" would be left: its hypotheses need at least one; record another first."
               if existing is not None else " yet."), field=field)
    beliefs = replay(universe, {affordance.name: tuple(affordance.roles)}, demos, outcomes,
                     threshold=threshold, epsilon=epsilon, floor=floor)
    return _store(session, affordance, beliefs[affordance.name], threshold=threshold,
                  evidence=len(outcomes), event=event)


def _store(session: Session, affordance: Affordance, belief, *, threshold: float,
           evidence: int, event: str) -> Belief:
    row = save_belief(session, affordance_id=affordance.id, belief=belief,
                      threshold=threshold, evidence=evidence)
    append_history(session, row, event=event)
    session.flush()
    pools = pools_of(session, row.id)
    emit(session, "pool.changed", affordance=affordance.name, event=event,
         pools=[{"pool": f"{affordance.name}/{p.role}", "size": p.size,
                 "entropy_bits": p.entropy_bits} for p in pools])
    return row


def grow_after_outcome(*, session: Session, affordance: Affordance, loaded: Loaded) -> bool:
    """After an outcome was applied to ``loaded`` and before it is stored (its action made,
    the row lock held): grow its pools when they are poorly explained, by the rule a
    replay follows (:func:`learning.replay.after_outcome`), so the stored posterior stays a
    replay of the evidence. When it grew, the grown belief is stored (and replaces
    ``loaded.belief``) and True is returned; else the caller stores the belief, which
    may carry a new ``grown_at``."""
    if not should_try(loaded.belief, loaded.row.evidence + 1):
        return False
    session.flush()
    demos, outcomes = evidence_of(session, affordance, loaded.belief.universe)
    grown = after_outcome(loaded.belief, demos, outcomes, loaded.row.threshold)
    if grown is None:
        return False
    _store(session, affordance, grown, threshold=loaded.row.threshold,
           evidence=len(outcomes), event="grown")
    loaded.belief = grown
    return True


def evidence_changed(*, session: Session, affordance_ids: Iterable[int | None]) -> None:
    """Rebuild the stored beliefs of these affordances after their evidence changed, and
    of those they presuppose (whose evidence holds their attempts' first stage); those
    without hypotheses yet have nothing to rebuild. In id order, the order outcomes lock
    beliefs in."""
    ids = {i for i in affordance_ids if i is not None}
    for affordance_id in list(ids):
        affordance = session.get(Affordance, affordance_id)
        if affordance is not None and affordance.presupposes_id is not None:
            ids.add(affordance.presupposes_id)
    for affordance_id in sorted(ids):
        affordance = session.get(Affordance, affordance_id)
        if affordance is not None:
            rebuild(session=session, affordance=affordance, event="corrected")


def rebuild_stale(*, session: Session) -> list[str]:
    """Rebuild, from the evidence, every belief stored in an older format (an earlier
    release kept pruned float weights) or replayed from other outcomes than the evidence
    gives now (an earlier release counted failures before a presupposed carry); commits.
    Returns the affordances rebuilt."""
    rebuilt = []
    for row in stored_beliefs(session):
        if is_stale(row) or row.evidence != outcome_count(session, row.affordance):
            rebuild(session=session, affordance=row.affordance, event="rebuilt")
            rebuilt.append(row.affordance.name)
    session.commit()
    return rebuilt
