"""Ground-truth labels per object (and pair) and evaluations of predictions against them."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import numpy as np
from sqlalchemy.orm import Session

from app.schemas.evaluation import AccuracyRead, EvaluateIn, EvaluateRead, GroundTruthIn, LabelIn, LabelRead
from graph.beliefs import beliefs_by_name, current_universe, load_all
from graph.errors import GraphError, InvalidReference, NodeNotFound
from graph.learning_store import object_codes
from graph.models import Environment, GroundTruth, Object
from graph.names import name_key
from graph.repositories import agents as agent_repo
from graph.repositories.common import get_node_by_name
from graph.repositories.ground_truth import label_of, labels_by_case, labels_of
from graph.repositories.objects import objects_of
from learning.metrics import calibration
from learning.presupposition import end_to_end, end_to_end_pairs

__all__ = ["resolve_labels", "store_labels", "list_labels", "evaluate"]


def _objects(session: Session, environment: Environment) -> dict[str, Object]:
    """The objects of ``environment`` by name key."""
    return {o.name_key: o for o in session.scalars(
        objects_of(environment))}


def resolve_labels(session: Session, environment: Environment, labels: Sequence[LabelIn]):
    """(affordance, tool, affected, label) of each label, by names in ``environment``;
    raises on an unknown name, a role mismatch or a tool that is its own affected."""
    objects = _objects(session, environment)
    affordances = {a.name_key: a for a in agent_repo.all_affordances(session)}
    out = []
    for i, item in enumerate(labels):
        at = f"labels.{i}"
        affordance = affordances.get(name_key(item.affordance))
        if affordance is None:
            raise NodeNotFound(f"No affordance named {item.affordance!r}.", field=f"{at}.affordance")
        two = "affected" in affordance.roles
        if two != (item.affected is not None):
            raise InvalidReference(f"{item.affordance!r} has roles {affordance.roles}.",
                                   field=f"{at}.affected")
        for field, name in (("tool", item.tool), ("affected", item.affected)):
            if name is not None and name_key(name) not in objects:
                raise NodeNotFound(f"No object {name!r} in {environment.name!r}.",
                                   field=f"{at}.{field}")
        tool = objects[name_key(item.tool)]
        affected = objects[name_key(item.affected)] if item.affected else None
        if affected is not None and affected.id == tool.id:
            raise InvalidReference("tool and affected must differ.", field=f"{at}.affected")
        out.append((affordance, tool, affected, item))
    return out


def store_labels(*, session: Session, data: GroundTruthIn) -> int:
    """Insert or replace labels, all or none; returns how many were written."""
    environment = get_node_by_name(session, Environment, data.environment, field="environment")
    try:
        resolved = resolve_labels(session, environment, data.labels)
    except GraphError:
        session.rollback()
        raise
    for affordance, tool, affected, item in resolved:
        row = label_of(session, affordance, tool, affected)
        if row is None:
            row = GroundTruth(affordance_id=affordance.id, tool_id=tool.id,
                              affected_id=affected.id if affected else None)
            session.add(row)
        row.label, row.rate, row.source = item.label, item.rate, data.source
    session.commit()
    return len(resolved)


def list_labels(*, session: Session, environment: str) -> list[LabelRead]:
    env = get_node_by_name(session, Environment, environment, field="environment")
    return [LabelRead(affordance=a, tool=t, affected=x, label=row.label, rate=row.rate,
                      source=row.source) for row, a, t, x in labels_of(session, env)]


def evaluate(*, session: Session, data: EvaluateIn) -> EvaluateRead:
    environment = get_node_by_name(session, Environment, data.environment, field="environment")
    if data.labels is not None:
        cases = [(a.name, t.id, x.id if x else None, item.label)
                 for a, t, x, item in resolve_labels(session, environment, data.labels)]
    else:
        cases = [(*key, label) for key, label in labels_by_case(session, environment).items()]
    if not cases:
        raise InvalidReference(f"No ground-truth labels for {environment.name!r}; give labels.",
                               field="labels")
    loaded = load_all(session, data.affordances)
    beliefs = beliefs_by_name(session)
    objects = list(session.scalars(objects_of(environment)))
    index = {o.id: i for i, o in enumerate(objects)}
    codes = object_codes(current_universe(session), objects)
    by_affordance = defaultdict(list)
    for name, tool, affected, label in cases:
        if name in loaded:
            by_affordance[name].append((tool, affected, label))
    results = []
    for name, items in sorted(by_affordance.items()):
        belief = loaded[name].belief
        tools = np.array([index[t] for t, _, _ in items])
        # The whole action's certainty, as POST /predictions gives it.
        if belief.two_role:
            votes = end_to_end_pairs(beliefs, belief, codes, codes)
            certainty = votes[tools, np.array([index[x] for _, x, _ in items])]
        else:
            certainty = end_to_end(beliefs, belief, codes[tools])
        predicted = certainty >= data.threshold
        truth = np.array([label for _, _, label in items])
        tp = int((predicted & truth).sum())
        tn = int((~predicted & ~truth).sum())
        fp = int((predicted & ~truth).sum())
        fn = int((~predicted & truth).sum())
        calibrated = calibration(certainty, truth)
        results.append(AccuracyRead(affordance=name, environment=environment.name,
                                    cases=len(items), correct=tp + tn,
                                    accuracy=(tp + tn) / len(items), true_positive=tp,
                                    false_positive=fp, true_negative=tn, false_negative=fn,
                                    brier=calibrated.brier, ece=calibrated.ece,
                                    reliability=calibrated.bins))
    return EvaluateRead(threshold=data.threshold, results=results)
