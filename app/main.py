"""The application factory."""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from importlib.metadata import PackageNotFoundError, version

from fastapi import Depends, FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi_offline import FastAPIOffline
from sqlalchemy import Engine

from app.api.routes import (
    actions,
    actors,
    affordances,
    auth,
    cypher,
    demonstrations,
    environments,
    equivalences,
    evaluation,
    events,
    experiments,
    health,
    home,
    hypotheses,
    interchange,
    metrics,
    object_requests,
    objects,
    plans,
    predictions,
    property_schema,
    reports,
    runs,
    surfaces,
)
from app.auth import KeyCache, RateLimitGate, RateLimiter, authorize
from app.auth_gate import GatedRoute
from app.config import Settings, get_settings
from app.dashboard import mount as mount_dashboard
from app.errors import install_error_handlers
from app.limits import page_size_within_limit
from app.metrics import Metrics
from app.event_feed import EventFeed
from app.middleware import RequestIdMiddleware
from app.openapi import document_request_models
from app.services.plan_execution import launch_plan_worker
from app.services.runs import launch_worker
from graph.db import make_engine, make_sessionmaker

__all__ = ["create_app"]

log = logging.getLogger("akg")

DESCRIPTION = """\
The causal affordance knowledge graph: objects and their property values, the
affordances they may offer (carry, place, stack, insert), and the actions observed
in demonstrations and experiments. Errors are RFC 9457 `application/problem+json`.
"""


def _version() -> str:
    try:
        return version("akg")
    except PackageNotFoundError:  # running from a source tree without installing
        return "0+unknown"


def _recover_runs(app: FastAPI) -> None:
    """Runs whose worker died while no server watched are marked interrupted at start."""
    from sqlalchemy.exc import SQLAlchemyError

    from app.services.runs import mark_stale_runs

    try:
        with app.state.write_sessionmaker() as session:
            count = mark_stale_runs(session=session)
    except SQLAlchemyError as error:  # not migrated yet: /ready says so
        log.warning("could not check for interrupted runs: %s", error)
        return
    if count:
        log.warning("marked %d interrupted run(s); POST /runs/{id}/resume to continue", count)


def create_app(settings: Settings | None = None, *, engine: Engine | None = None) -> FastAPI:
    """Build the service; pass ``engine`` to share one (tests), else one is made from settings."""
    settings = settings or get_settings()
    owns_engine = engine is None
    engine = engine or make_engine(settings.database_url)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        if owns_engine:
            _recover_runs(app)
        yield
        cache_connection = getattr(app.state, "cache_connection", None)
        if cache_connection is not None:  # the predictions cache check's (PostgreSQL)
            cache_connection.close()
        reader = getattr(app.state, "cypher_reader", None)
        if reader is not None:
            reader.close()
        if owns_engine:
            engine.dispose()

    # Swagger UI and ReDoc assets are served from the installed package, never a CDN.
    app = FastAPIOffline(title="akg", version=_version(), description=DESCRIPTION,
                         lifespan=lifespan,
                         dependencies=[Depends(authorize), Depends(page_size_within_limit)])
    app.state.settings = settings
    app.state.engine = engine
    app.state.sessionmaker = make_sessionmaker(engine)
    app.state.write_sessionmaker = make_sessionmaker(engine, immediate=True)
    app.state.launch_worker = launch_worker
    app.state.launch_plan_worker = launch_plan_worker
    app.state.metrics = Metrics(app.state)
    app.state.rate_limiter = RateLimiter(settings.rate_limit)
    app.state.key_cache = KeyCache(settings.key_cache_seconds)
    app.state.event_feed = EventFeed(lambda: app.state.sessionmaker)
    install_error_handlers(app)
    app.add_middleware(RateLimitGate)  # innermost: inside the request id and the CORS policy
    if settings.cors_origins:
        # Off by default: the dashboard is served from the API's own origin.
        app.add_middleware(
            CORSMiddleware, allow_origins=list(settings.cors_origins),
            allow_methods=["GET", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"],
            allow_headers=["Content-Type", "Idempotency-Key", "X-Request-ID", "X-API-Key",
                           "Last-Event-ID", "Authorization"],
            expose_headers=["X-Request-ID", "Retry-After", "Location"], max_age=600)
    app.add_middleware(RequestIdMiddleware)
    # FastAPI matches a request against the included routers in order, at a cost per route:
    # the hot paths (robots polling predictions, claiming and posting outcomes) go first.
    for module in (predictions, experiments, health, property_schema, environments, objects,
                   affordances, actors, actions, demonstrations, hypotheses, evaluation, runs,
                   plans, equivalences, surfaces, cypher, interchange, reports, events, metrics, auth,
                   object_requests, home):
        app.include_router(module.router)
    mount_dashboard(app)
    document_request_models(app)
    return app
