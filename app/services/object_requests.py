"""Object requests (issue 37, part 3): on a real robot's deployment the paper's ideal
object is something a person brings. ``POST /experiments/select`` with ``mode: ideal``
stores the ideal experiment; it is an *open object request* until a person adds objects
with the requested values (any of each category's ``alternatives``) and fulfils it with
their ids. The experiment then becomes one on available objects, which robots claim with
``POST /experiments/next`` like any other. (A simulated run builds the object itself:
``app.services.ideal_objects``.)"""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.schemas.common import Page
from app.schemas.object_requests import FulfilIn, ObjectRequestRead, RoleRequest
from graph.errors import InvalidReference, NodeInUse
from graph.models import Environment, Experiment, Object
from graph.repositories import experiments as repo
from graph.repositories.common import get_node, get_node_by_name, page
from graph.repositories.events import emit
from graph.repositories.objects import properties_of

__all__ = ["list_requests", "read_request", "fulfil", "request_status"]


def request_status(e: Experiment) -> str:
    if e.mode == "ideal" and e.status == "proposed":
        return "open"
    if e.status == "cancelled" and e.mode == "ideal":
        return "cancelled"
    return "fulfilled"


def read_request(e: Experiment) -> ObjectRequestRead:
    ideal = e.ideal or {}
    alternatives = ideal.get("alternatives") or {}
    roles = {role: RoleRequest(values=values, alternatives={
        c: list(alternatives.get(role, {}).get(c) or [v]) for c, v in values.items()})
        for role, values in (ideal.get("properties") or {}).items()}
    return ObjectRequestRead(
        id=e.id, affordance=e.affordance.name, environment_id=e.environment_id, roles=roles,
        relations=ideal.get("relations"), gain=e.gain, p_success=e.p_success,
        status=request_status(e), tool_id=e.tool_id, affected_id=e.affected_id,
        created_at=e.created_at)


def list_requests(*, session: Session, status: str | None, environment: str | None,
                  limit: int, offset: int) -> Page[ObjectRequestRead]:
    """Object requests, newest first: open ones, fulfilled, cancelled, or all."""
    stmt = select(Experiment).where(Experiment.ideal.is_not(None)).order_by(Experiment.id.desc())
    if status == "open":
        stmt = stmt.where(Experiment.mode == "ideal", Experiment.status == "proposed")
    elif status == "cancelled":
        stmt = stmt.where(Experiment.mode == "ideal", Experiment.status == "cancelled")
    elif status == "fulfilled":
        stmt = stmt.where((Experiment.mode == "available")
                          | Experiment.status.in_(("claimed", "done")))
    if environment is not None:
        env = get_node_by_name(session, Environment, environment, field="environment")
        stmt = stmt.where(Experiment.environment_id == env.id)
    rows, total = page(session, stmt, limit=limit, offset=offset)
    return Page(items=[read_request(e) for e in rows], total=total, limit=limit, offset=offset)


def _check_object(obj: Object, role: str, request: ObjectRequestRead, field: str,
                  environment_id: int | None) -> None:
    if environment_id is not None and obj.environment_id != environment_id:
        raise InvalidReference(f"Object {obj.id} is in another environment than the request.",
                               field=field)
    wanted = request.roles[role]
    have = properties_of(obj)
    wrong = [f"{c} is {have.get(c)!r}, the request allows {', '.join(allowed)}"
             for c, allowed in wanted.alternatives.items() if have.get(c) not in allowed]
    if wrong:
        raise InvalidReference(f"Object {obj.id} ({obj.name}) does not fulfil the request: "
                               + "; ".join(wrong) + ".", field=field)


def fulfil(*, session: Session, experiment: Experiment, data: FulfilIn) -> ObjectRequestRead:
    """Give the request its objects: checked against the requested values, then the
    experiment is one on available objects for robots to claim. Fulfilling it again with
    the same objects answers the same; with others, or once cancelled, 409."""
    experiment = repo.lock_experiment(session, experiment.id)
    if experiment.ideal is None:
        raise InvalidReference(f"Experiment {experiment.id} is not an object request.",
                               field="experiment_id")
    request = read_request(experiment)
    given = (data.tool_id, data.affected_id)
    if request.status != "open":
        if request.status == "fulfilled" and (experiment.tool_id, experiment.affected_id) == given:
            return request
        raise NodeInUse(f"Object request {experiment.id} is {request.status}.",
                        field="experiment_id")
    two = "affected" in request.roles
    if two != (data.affected_id is not None):
        raise InvalidReference("A two-role request needs affected_id; a one-role request "
                               "takes none.", field="affected_id")
    tool = get_node(session, Object, data.tool_id, field="tool_id")
    _check_object(tool, "tool", request, "tool_id", experiment.environment_id)
    affected = None
    if two:
        affected = get_node(session, Object, data.affected_id, field="affected_id")
        if affected.id == tool.id:
            raise InvalidReference("The affected object must differ from the tool.",
                                   field="affected_id")
        _check_object(affected, "affected", request, "affected_id", experiment.environment_id)
    experiment.tool, experiment.affected, experiment.mode = tool, affected, "available"
    session.flush()
    emit(session, "experiment.proposed", experiment=experiment.id,
         affordance=experiment.affordance.name, fulfilled=True)
    session.commit()
    return read_request(experiment)
