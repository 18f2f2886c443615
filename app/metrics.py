"""Prometheus metrics (``GET /metrics``, prometheus-client's text format).

Two kinds:

- **requests**, counted by this process as it answers them: ``akg_requests_total`` and
  ``akg_request_duration_seconds`` by method, route template (``/objects/{object_id}``,
  never the raw path; ``unmatched`` for paths no route takes) and status. With several
  server processes (``AKG_WORKERS``) each counts its own; a scrape reads the one that
  answers it.
- **the store**, read from the database at every scrape, so every process reports the
  same: experiments by status, actions by source and outcome, each pool's models and
  entropy, runs and plan executions by status, and the Cypher projection's version and
  lag (``akg_cypher_projection_lag_seconds``: 0 when its snapshot reflects the store,
  else the age of that snapshot, the longest an answer can be behind).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from datetime import datetime, timezone
from typing import Any

from prometheus_client import CONTENT_TYPE_LATEST, CollectorRegistry, Counter, Histogram, \
    generate_latest
from prometheus_client.core import GaugeMetricFamily
from prometheus_client.registry import Collector
from sqlalchemy import func, select
from sqlalchemy.exc import SQLAlchemyError

from graph.models import EXPERIMENT_STATUSES, RUN_STATUSES, Action, Affordance, Experiment, \
    Plan, Pool, Run

__all__ = ["Metrics", "CONTENT_TYPE"]

CONTENT_TYPE = CONTENT_TYPE_LATEST
log = logging.getLogger("akg.metrics")

#: Request latency buckets (s): robots' polls answer in milliseconds, a plan in seconds.
BUCKETS = (0.002, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0)
PLAN_EXECUTIONS = ("queued", "running", "done", "failed", "cancelled", "interrupted")


class Metrics:
    """One app's registry: its request counters and the store's gauges."""

    def __init__(self, state: Any) -> None:
        self.registry = CollectorRegistry()
        self.requests = Counter("akg_requests", "HTTP requests answered, by route template "
                                "and status.", ["method", "route", "status"],
                                registry=self.registry)
        self.latency = Histogram("akg_request_duration_seconds", "Time to answer a request "
                                 "(until its last byte was handed to the server).",
                                 ["method", "route"], buckets=BUCKETS, registry=self.registry)
        self.registry.register(_Store(state))

    def observe(self, method: str, route: str, status: int, seconds: float) -> None:
        self.requests.labels(method, route, str(status)).inc()
        self.latency.labels(method, route).observe(seconds)

    def render(self) -> bytes:
        return generate_latest(self.registry)


class _Store(Collector):
    """Gauges read from the store at each scrape."""

    def __init__(self, state: Any) -> None:
        self.state = state

    def collect(self) -> Iterator[GaugeMetricFamily]:
        started = time.perf_counter()
        up = GaugeMetricFamily("akg_store_up", "1 if the store answered this scrape's "
                               "queries, else 0 (not reachable, or not migrated).")
        try:
            with self.state.sessionmaker() as session:
                families = list(_store_families(session, self.state))
                session.rollback()
        except SQLAlchemyError as error:
            log.warning("metrics: the store did not answer: %s", error)
            up.add_metric([], 0)
            yield up
            return
        up.add_metric([], 1)
        yield up
        yield from families
        took = GaugeMetricFamily("akg_metrics_store_seconds", "Time this scrape spent "
                                 "reading the store.")
        took.add_metric([], time.perf_counter() - started)
        yield took


def _by(session, column, *where) -> dict[Any, int]:
    stmt = select(column, func.count()).group_by(column)
    for condition in where:
        stmt = stmt.where(condition)
    return {k: int(n) for k, n in session.execute(stmt).all()}


def _store_families(session, state) -> Iterator[GaugeMetricFamily]:
    experiments = GaugeMetricFamily("akg_experiments", "Experiments by status.",
                                    labels=["status"])
    counts = _by(session, Experiment.status)
    for status in EXPERIMENT_STATUSES:
        experiments.add_metric([status], counts.get(status, 0))
    yield experiments

    actions = GaugeMetricFamily("akg_actions", "Recorded actions (demonstrations and "
                                "experiment outcomes) by source and outcome.",
                                labels=["source", "success"])
    rows = session.execute(select(Action.source, Action.success, func.count())
                           .group_by(Action.source, Action.success)).all()
    seen = {(s, bool(ok)): int(n) for s, ok, n in rows}
    for source in ("demonstration", "experiment"):
        for ok in (True, False):
            actions.add_metric([source, str(ok).lower()], seen.get((source, ok), 0))
    yield actions

    models = GaugeMetricFamily("akg_pool_models", "Models in each hypothesis pool.",
                               labels=["affordance", "role"])
    entropy = GaugeMetricFamily("akg_pool_entropy_bits", "Entropy of each pool's model "
                                "weights (bits).", labels=["affordance", "role"])
    for name, role, size, bits in session.execute(
            select(Affordance.name, Pool.role, Pool.size, Pool.entropy_bits)
            .join(Affordance, Affordance.id == Pool.affordance_id)
            .order_by(Affordance.name, Pool.role)).all():
        models.add_metric([name, role], size)
        entropy.add_metric([name, role], bits)
    yield models
    yield entropy

    runs = GaugeMetricFamily("akg_runs", "Learning runs by status.", labels=["status"])
    counts = _by(session, Run.status)
    for status in RUN_STATUSES:
        runs.add_metric([status], counts.get(status, 0))
    yield runs

    plans = GaugeMetricFamily("akg_plan_executions", "Plan executions on the simulated "
                              "PR2 by status.", labels=["status"])
    counts = _by(session, Plan.execution_status, Plan.execution_status.is_not(None))
    for status in PLAN_EXECUTIONS:
        plans.add_metric([status], counts.get(status, 0))
    yield plans

    yield from _projection(session, state)


def _projection(session, state) -> Iterator[GaugeMetricFamily]:
    from app.services.cypher import reader_of
    from graph.cypher.extract import store_state

    manifest = reader_of(state).projection.manifest()
    version = GaugeMetricFamily("akg_cypher_projection_version", "Version of the Cypher "
                                "projection's published snapshot (0: none yet).")
    lag = GaugeMetricFamily("akg_cypher_projection_lag_seconds", "0 when the Cypher "
                            "projection reflects the store; else the age of its snapshot.")
    if manifest is None:
        version.add_metric([], 0)
        yield version
        return
    version.add_metric([], manifest.version)
    yield version
    behind = store_state(session).digest != manifest.digest
    built = datetime.fromisoformat(manifest.built_at)
    lag.add_metric([], (datetime.now(timezone.utc) - built).total_seconds() if behind else 0.0)
    yield lag
