"""Ground truth: which object (and pair) really affords what, one label per case."""

from __future__ import annotations

from collections.abc import Sequence

from sqlalchemy import Row, select
from sqlalchemy.orm import Session, aliased

from graph.models import Affordance, Environment, GroundTruth, Object

__all__ = ["label_of", "labels_of", "labels_by_case"]


def label_of(session: Session, affordance: Affordance, tool: Object,
             affected: Object | None) -> GroundTruth | None:
    """The stored label of one case (affordance, tool, affected object or none), if any."""
    return session.scalars(select(GroundTruth).where(
        GroundTruth.affordance_id == affordance.id, GroundTruth.tool_id == tool.id,
        GroundTruth.affected_id.is_(None) if affected is None
        else GroundTruth.affected_id == affected.id)).first()


def labels_of(session: Session, environment: Environment
              ) -> Sequence[Row[tuple[GroundTruth, str, str, str | None]]]:
    """(label, affordance name, tool name, affected name or ``None``) of every label whose
    tool is in ``environment``, in id order."""
    tool, affected = aliased(Object), aliased(Object)
    return session.execute(
        select(GroundTruth, Affordance.name, tool.name, affected.name)
        .join(Affordance, GroundTruth.affordance_id == Affordance.id)
        .join(tool, GroundTruth.tool_id == tool.id)
        .outerjoin(affected, GroundTruth.affected_id == affected.id)
        .where(tool.environment_id == environment.id)
        .order_by(GroundTruth.id)).all()


def labels_by_case(session: Session, environment: Environment) -> dict[tuple, bool]:
    """``(affordance name, tool id, affected id | None) -> label`` for an environment."""
    return {(a, row.tool_id, row.affected_id): row.label
            for row, a, _, _ in labels_of(session, environment)}
