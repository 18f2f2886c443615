"""Answering Cypher from the projection: users' queries in the query workers, the
service's own reads (exports, counts) through read-only connections here.

:meth:`Reader.run` checks a query on its tokens (:mod:`graph.cypher.guards`), writes
Neo4j's spellings in Ladybug's (:mod:`graph.cypher.dialect`), and hands it with its
parameters (values, never text: they cannot change a query's structure), a timeout and
a row cap to a :class:`~graph.cypher.pool.QueryPool`, whose worker process opens the
current snapshot read-only and turns the engine's values into JSON: nodes as ``{id,
labels, properties}``, relationships as ``{id, type, start, end, properties}``, paths as
``{nodes, relationships}``. The API process never runs a user's query itself.
"""

from __future__ import annotations

import queue
import re
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import ladybug

from graph.cypher.build import Manifest, Projection
from graph.cypher.dialect import column_names, translate
from graph.cypher.guards import BoundExceeded, GuardError, check_query, quote_reserved_types
from graph.cypher.idioms import Unsupported, rewrite_idioms
from graph.cypher.pool import QueryPool
from graph.cypher.snapshot import open_database
from graph.errors import (GraphError, InvalidQuery, QueryFailed, QueryTimeout, QueryTooLarge,
                          UnsupportedQuery)

__all__ = ["Answer", "Reader", "InvalidQuery", "QueryTimeout", "MAX_ROWS", "DEFAULT_TIMEOUT_MS"]

MAX_ROWS = 10_000
DEFAULT_TIMEOUT_MS = 2_000
_PARAMETER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass
class Answer:
    columns: list[str]
    rows: list[list[Any]]
    truncated: bool
    as_of: dict[str, Any]
    elapsed_ms: float


class _Handle:
    """One snapshot opened read-only here, with its idle connections (for the service's
    own reads: exports and counts)."""

    def __init__(self, manifest: Manifest, path: str, connections: int) -> None:
        self.manifest = manifest
        self.database = open_database(path, read_only=True)
        self.idle: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self.size = connections
        self.created = 0
        self.in_use = 0
        self.lock = threading.Lock()

    def take(self) -> Any:
        with self.lock:
            self.in_use += 1
            try:
                return self.idle.get_nowait()
            except queue.Empty:
                self.created += 1
                return ladybug.Connection(self.database)

    def give(self, conn: Any) -> None:
        with self.lock:
            self.in_use -= 1
        self.idle.put(conn)

    def close(self) -> None:
        while True:
            try:
                self.idle.get_nowait().close()
            except queue.Empty:
                break
        self.database.close()


class Reader:
    """Runs queries on the projection's current snapshot: users' in ``pool``'s workers,
    the service's own (:meth:`snapshot`) here."""

    def __init__(self, projection: Projection, pool: QueryPool, *,
                 connections: int = 4) -> None:
        self.projection = projection
        self.pool = pool
        self.connections = connections
        self._handles: dict[str, _Handle] = {}
        self._current: str | None = None
        self._lock = threading.Lock()

    def _acquire(self, manifest: Manifest | None) -> tuple[_Handle, Any]:
        """A connection to ``manifest``'s snapshot (the current one when not given). A
        snapshot another process has cleaned away since its manifest was read is replaced
        by the current one."""
        for attempt in range(2):
            chosen = manifest or self.projection.current()
            with self._lock:
                handle = self._handles.get(chosen.file)
                if handle is None:
                    path = str(self.projection.root / chosen.file)
                    try:
                        handle = _Handle(chosen, path, self.connections)
                    except RuntimeError:
                        if attempt or manifest is not None:
                            raise
                        continue
                    self._handles[chosen.file] = handle
                    self._current = chosen.file
                    for name, old in list(self._handles.items()):
                        if name != chosen.file and old.in_use == 0:
                            old.close()
                            del self._handles[name]
                return handle, handle.take()
        raise AssertionError("unreachable")

    def _release(self, handle: _Handle, conn: Any) -> None:
        with self._lock:
            handle.give(conn)
            stale = handle.manifest.file != self._current
            if stale and handle.in_use == 0 and self._handles.get(handle.manifest.file) is handle:
                handle.close()
                del self._handles[handle.manifest.file]

    def close(self) -> None:
        with self._lock:
            for handle in self._handles.values():
                handle.close()
            self._handles.clear()

    @contextmanager
    def snapshot(self, manifest: Manifest | None = None) -> Iterator[tuple[Manifest, Any]]:
        """(manifest, a read-only connection) of the current snapshot, for exports."""
        handle, conn = self._acquire(manifest)
        try:
            yield handle.manifest, conn
        finally:
            self._release(handle, conn)

    def run(self, query: str, parameters: dict[str, Any] | None = None, *,
            limit: int = MAX_ROWS, timeout_ms: int = DEFAULT_TIMEOUT_MS,
            manifest: Manifest | None = None) -> Answer:
        """Answer ``query`` on ``manifest``'s snapshot (the current one, brought up to the
        store's state, when not given), in a query worker."""
        parameters = parameters or {}
        if not query.strip():
            raise InvalidQuery("The query is empty.", field="query")
        try:
            checked = check_query(query)
            written = quote_reserved_types(checked.text)
            quoted = quote_reserved_types(rewrite_idioms(checked.text))
            ran = translate(quoted)
        except Unsupported as error:
            raise UnsupportedQuery(error.detail, field="query", position=error.position) \
                from None
        except BoundExceeded as error:
            raise QueryTooLarge(error.detail, field="query", position=error.position,
                                bound=error.bound) from None
        except GuardError as error:
            raise InvalidQuery(error.detail, field="query", position=error.position) from None
        for name in parameters:
            if not _PARAMETER.match(name):
                raise InvalidQuery(f"{name!r} is not a parameter name (letters, digits, _).",
                                   field=f"parameters.{name}")
        for attempt in range(2):
            chosen = manifest or self.projection.current()
            request = {"path": str(self.projection.root / chosen.file), "query": ran,
                       "parameters": parameters, "limit": limit,
                       "timeout_ms": int(timeout_ms),
                       "certainty": list(chosen.certainty_columns.values())}
            reply = self.pool.run(request, timeout_ms=int(timeout_ms))
            # A snapshot another process cleaned away since its manifest was read is
            # replaced by the current one.
            if reply[0] != "open" or manifest is not None or attempt:
                break
        manifest = chosen
        if reply[0] == "open":
            raise QueryFailed("The query workers could not open the projection's snapshot: "
                              + reply[1], field="query")
        if reply[0] == "memory":
            raise QueryFailed(reply[1], field="query", bound="memory")
        if reply[0] != "ok":
            raise _engine_error(reply[1], timeout_ms, ran, written)
        _, columns, rows, truncated, elapsed = reply
        if checked.explain is None:
            columns = column_names(checked.text, columns)
        return Answer(columns, rows, truncated, manifest.as_of, round(elapsed, 3))


_POSITION = re.compile(r"\(line: (\d+), offset: (\d+)\)")


def _engine_error(message: str, timeout_ms: int, ran: str, written: str) -> GraphError:
    """The engine's error as a problem; ``ran`` is the query as the engine ran it,
    ``written`` as the caller wrote it (with only the reserved types quoted)."""
    if message.strip().rstrip(".").lower().endswith("interrupted"):
        return QueryTimeout(f"The query did not finish within {timeout_ms} ms and was "
                            "stopped; narrow it or raise timeout_ms.", field="timeout_ms",
                            timeout_ms=timeout_ms)
    if "read-only" in message.lower():
        return InvalidQuery("The Cypher endpoint only reads: " + message, field="query")
    extra: dict[str, Any] = {}
    match = _POSITION.search(message)
    if match and ran == written:
        extra = {"line": int(match.group(1)), "offset": int(match.group(2))}
    if "does not exist" in message and message.startswith("Catalog exception: function"):
        message += (" Ladybug's functions: CALL show_functions() RETURN DISTINCT name; "
                    "akg also reads Neo4j's type, labels, toString, toInteger, toFloat, "
                    "toBoolean, split, rand, head, last, tail, reduce, exists, elementId, "
                    "datetime, shortestPath and allShortestPaths.")
    if ran != written:
        # The engine's positions and excerpts are of the query as it ran.
        message += f" The engine ran it with Neo4j's spellings translated: {ran}"
    return InvalidQuery(message, field="query", **extra)
