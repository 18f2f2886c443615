"""Demonstrations recorded as streams (gripper and object poses over time), segmented by
the perception pipeline into actions and recorded as demonstrations."""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.schemas.common import MAX_NAME_LENGTH
from app.schemas.learning import DemonstrationIn
from app.services.learning import record_demonstrations
from graph.errors import DuplicateNode, InvalidReference
from graph.models import Action, Environment
from graph.names import name_key
from graph.repositories.common import get_node_by_name
from graph.repositories.objects import objects_of
from learning.perception import Segment, read_csv, read_jsonl, segment, with_dimensions

__all__ = ["segment_stream", "FORMATS"]

FORMATS = ("jsonl", "csv")


def _segment_read(s: Segment) -> dict:
    return {"start": round(s.start, 3), "end": round(s.end, 3), "action": s.action,
            "tool": s.tool, "affected": s.affected, "source": s.source,
            "evidence": dict(s.evidence)}


def external_ids(external_id: str | None, count: int) -> list[str | None]:
    """The external ids of a stream's ``count`` perceived actions: the stream's own id for
    one action, ``<id>#1``, ``<id>#2`` ... for several; none without an id."""
    if external_id is None:
        return [None] * count
    ids = [external_id] if count == 1 else [f"{external_id}#{n}" for n in range(1, count + 1)]
    too_long = next((i for i in ids if len(i) > MAX_NAME_LENGTH), None)
    if too_long is not None:
        raise InvalidReference(f"the stream's {count} actions would get ids up to "
                               f"{len(too_long)} characters ({too_long!r}); at most "
                               f"{MAX_NAME_LENGTH}", field="external_id")
    return ids


def segment_stream(*, session: Session, environment: str, actor: str, text: str, fmt: str,
                   dry_run: bool, external_id: str | None = None) -> dict:
    """Segment the stream; unless ``dry_run``, record each perceived action (all or none).
    With ``external_id``, the actions get ids derived from it (:func:`external_ids`), so a
    stream sent twice is refused (409 naming ``external_id``) instead of counted twice."""
    env = get_node_by_name(session, Environment, environment, field="environment")
    by_key = {o.name_key: o for o in session.scalars(objects_of(env))}
    stream = read_csv(text) if fmt == "csv" else read_jsonl(text.splitlines())
    unknown = sorted(name for name in stream.objects() if name_key(name) not in by_key)
    if unknown:
        raise InvalidReference(f"the stream tracks objects not in {environment!r}: "
                               f"{', '.join(unknown)}", field=f"body.poses.{unknown[0]}")
    # By the names the stream tracks, which may differ from the stored ones in case.
    objects = {name: by_key[name_key(name)] for name in stream.objects()}
    dimensions = {name: o.attributes["dimensions_m"] for name, o in objects.items()
                  if isinstance((o.attributes or {}).get("dimensions_m"), list)}
    segments = segment(with_dimensions(stream, dimensions))
    actions = [s for s in segments if s.action is not None]
    recorded = []
    ids = external_ids(external_id, len(actions))
    if external_id is not None:
        # Sent before, whether it was then segmented into one action or several.
        for taken in (external_id, f"{external_id}#1"):
            existing = session.scalars(select(Action.id).where(
                Action.external_id == taken)).first()
            if existing is not None and not dry_run:
                raise DuplicateNode(f"Action {existing} already has external_id {taken!r}: "
                                    f"this stream was recorded before.", field="external_id",
                                    existing_id=existing)
    if not dry_run and actions:
        recorded = record_demonstrations(session=session, items=[
            DemonstrationIn(affordance=s.action, actor=actor, environment=environment,
                            tool=s.tool, affected=s.affected, external_id=ids[i],
                            effects={"source": "stream", "segment": _segment_read(s)})
            for i, s in enumerate(actions)])
    return {"samples": len(stream.samples), "segments": [_segment_read(s) for s in segments],
            "recorded": [a.id for a in recorded], "external_ids": ids, "dry_run": dry_run}
