"""Cypher queries over the projection of the store (graph.cypher), one per app."""

from __future__ import annotations

import hashlib
import threading
from pathlib import Path
from typing import Any

from sqlalchemy.engine import make_url

from app.config import Settings
from app.exceptions import InvalidSetting
from app.schemas.cypher import CypherIn
from graph.cypher.build import Projection
from graph.cypher.snapshot import count_tables
from graph.cypher.extract import ModelBound
from graph.cypher.pool import Limits, QueryPool
from graph.cypher.query import Reader

__all__ = ["projection_root", "reader_of", "pool_of", "run_query", "projection_status"]

_LOCK = threading.Lock()
#: The query workers of this process, by their size and limits: apps in one process with
#: the same settings share them (a server has one app; a test session has many).
_POOLS: dict[tuple[int, Limits], QueryPool] = {}
_POOLS_LOCK = threading.Lock()


def pool_of(settings: Settings) -> QueryPool:
    """The query workers for ``settings`` (started at their first query)."""
    limits = Limits(memory_bytes=settings.cypher_worker_memory_mb << 20,
                    cpu_seconds=settings.cypher_worker_cpu_seconds)
    key = (settings.cypher_workers, limits)
    with _POOLS_LOCK:
        pool = _POOLS.get(key)
        if pool is None:
            pool = _POOLS[key] = QueryPool(settings.cypher_workers, limits)
    return pool


def projection_root(settings: Settings) -> Path:
    """Where a database's projection lives: ``AKG_CYPHER_DIR``, else beside a SQLite file
    (``akg.db`` -> ``akg.cypher/``), else ``var/cypher/<database digest>/``."""
    if settings.cypher_dir is not None:
        return Path(settings.cypher_dir)
    url = make_url(settings.database_url)
    if url.get_backend_name() == "sqlite" and url.database and url.database != ":memory:" \
            and not url.database.startswith("file:"):
        path = Path(url.database).expanduser()
        return path.with_name(path.stem + ".cypher")
    key = url.render_as_string(hide_password=True)
    return Path("var") / "cypher" / hashlib.blake2b(key.encode(), digest_size=8).hexdigest()


def reader_of(state: Any) -> Reader:
    """The app's reader (made at first use, from the app's sessions and settings)."""
    reader = getattr(state, "cypher_reader", None)
    if reader is not None:
        return reader
    with _LOCK:
        reader = getattr(state, "cypher_reader", None)
        if reader is None:
            settings: Settings = state.settings
            root = getattr(state, "cypher_root", None) or projection_root(settings)
            bound = ModelBound(floor=settings.cypher_model_floor, cap=settings.cypher_model_cap)
            reader = Reader(Projection(root, state.sessionmaker, bound=bound),
                            pool_of(settings))
            state.cypher_reader = reader
    return reader


def run_query(*, state: Any, data: CypherIn) -> dict[str, Any]:
    settings: Settings = state.settings
    limit = data.limit or settings.cypher_max_rows
    if limit > settings.cypher_max_rows:
        raise InvalidSetting(f"limit may be at most {settings.cypher_max_rows} "
                             "(AKG_CYPHER_MAX_ROWS).", field="limit")
    timeout = data.timeout_ms or settings.cypher_timeout_ms
    if timeout > settings.cypher_max_timeout_ms:
        raise InvalidSetting(f"timeout_ms may be at most {settings.cypher_max_timeout_ms} "
                             "(AKG_CYPHER_MAX_TIMEOUT_MS).", field="timeout_ms")
    answer = reader_of(state).run(data.query, dict(data.parameters), limit=limit,
                                  timeout_ms=timeout)
    return {"columns": answer.columns, "rows": answer.rows, "truncated": answer.truncated,
            "as_of": answer.as_of, "elapsed_ms": answer.elapsed_ms}


def projection_status(*, state: Any) -> dict[str, Any]:
    reader = reader_of(state)
    manifest = reader.projection.current()
    bound = reader.projection.bound
    counts = manifest.counts
    if not counts:  # an update: counted on its snapshot
        with reader.snapshot(manifest) as (_, conn):
            counts = count_tables(conn)
    return {"as_of": manifest.as_of, "kind": manifest.kind, "elapsed_ms": manifest.elapsed_ms,
            "counts": counts, "changes": manifest.changes, "models": manifest.models,
            "certainty_columns": manifest.certainty_columns, "model_floor": bound.floor,
            "model_cap": bound.cap}
