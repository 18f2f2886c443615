"""The worker process of a plan's execution: ``python -m app.plan_worker PLAN_ID``
(:func:`app.services.plan_execution.execute_plan`)."""

from __future__ import annotations

import logging
import sys

from app.config import get_settings
from app.services.plan_execution import execute_plan
from graph.db import make_engine, make_sessionmaker
from graph.models import Plan
from graph.types import utcnow

log = logging.getLogger("akg.plan_worker")


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    plan_id = int(args[0])
    settings = get_settings()
    logging.basicConfig(level=settings.log_level.upper())
    engine = make_engine(settings.database_url)
    sessions = make_sessionmaker(engine, immediate=True)
    try:
        status = execute_plan(sessions, plan_id)
    except Exception as error:  # recorded on the plan, then the worker exits non-zero
        log.exception("plan %s failed", plan_id)
        with sessions() as session:
            plan = session.get(Plan, plan_id)
            if plan is not None:
                plan.execution_status = "failed"
                plan.heartbeat_at = utcnow()
                plan.trace = {**(plan.trace or {}), "ended": f"{type(error).__name__}: {error}"}
                session.commit()
        return 1
    finally:
        engine.dispose()
    log.info("plan %s %s", plan_id, status)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
