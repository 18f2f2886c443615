"""Routes of task plans: make one, read it, its PDDL, execute it on the simulated PR2."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Query, Request, Response, status

from app.auth_gate import GatedRoute
from app.deps import CurrentPlan, Limit, Offset, SessionDep
from app.schemas.common import Name, Page
from app.schemas.plans import ExecuteIn, PddlRead, PlanIn, PlanRead
from app.services import plan_execution as execution
from app.services import plans as service

router = APIRouter(route_class=GatedRoute, prefix="/plans", tags=["planning"])


@router.post("", status_code=status.HTTP_201_CREATED,
             summary="Plan a goal (the tray task) from the learned predictions",
             description="An impossible goal is a plan with status `unsolvable` and the "
                         "reasons; a planner out of time gives `timeout`. Objects the robot "
                         "cannot handle are listed in `left_out` with the causal explanation.")
def create(data: PlanIn, session: SessionDep) -> PlanRead:
    return service.plan_read(service.create_plan(session=session, data=data))


@router.get("", summary="Plans, newest first")
def list_plans(session: SessionDep, environment: Annotated[Name | None, Query()] = None,
               limit: Limit = 50, offset: Offset = 0) -> Page[PlanRead]:
    return service.list_plans(session=session, environment=environment, limit=limit,
                              offset=offset)


@router.get("/{plan_id}", summary="A plan, its steps and its execution trace")
def read(plan: CurrentPlan, session: SessionDep) -> PlanRead:
    return service.plan_read(execution.mark_if_interrupted(session=session, plan=plan))


@router.get("/{plan_id}/pddl", summary="The plan's PDDL domain and problem",
            response_model=PddlRead,
            responses={200: {"content": {"text/plain": {}}}})
def pddl(plan: CurrentPlan,
         part: Literal["domain", "problem"] | None = Query(
             None, description="Only this part, as text/plain.")) -> Response | PddlRead:
    if part is not None:
        text = plan.domain_pddl if part == "domain" else plan.problem_pddl
        return Response(text, media_type="text/plain; charset=utf-8")
    return PddlRead(domain=plan.domain_pddl, problem=plan.problem_pddl)


@router.post("/{plan_id}/execute", status_code=status.HTTP_202_ACCEPTED,
             summary="Execute the plan on the simulated PR2 in a worker process",
             description="Progress arrives as `plan.step`, `plan.replanned` and "
                         "`plan.finished` events; `GET /plans/{id}` has the trace.")
def execute(plan: CurrentPlan, request: Request, session: SessionDep,
            data: ExecuteIn | None = None) -> PlanRead:
    state = request.app.state
    started = execution.start_execution(session=session, plan=plan, data=data or ExecuteIn(),
                                        launch=state.launch_plan_worker,
                                        database_url=state.settings.database_url)
    return service.plan_read(started)


@router.post("/{plan_id}/cancel", summary="Stop an execution between two steps")
def cancel(plan: CurrentPlan, session: SessionDep) -> PlanRead:
    return service.plan_read(execution.cancel_execution(session=session, plan=plan))
