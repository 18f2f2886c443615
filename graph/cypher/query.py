"""Answering Cypher from the projection, through read-only connections only.

A :class:`Reader` keeps the current snapshot open read-only with a few connections (one
per concurrent query), runs a query with its parameters (values, never text: they cannot
change a query's structure), a timeout and a row cap, and turns the engine's values into
JSON: nodes as ``{id, labels, properties}``, relationships as ``{id, type, start, end,
properties}``, paths as ``{nodes, relationships}``.
"""

from __future__ import annotations

import base64
import math
import queue
import re
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import date, datetime, time as clock, timedelta
from decimal import Decimal
from typing import Any
from uuid import UUID

import ladybug

from graph.cypher.build import Manifest, Projection
from graph.cypher.snapshot import open_database
from graph.cypher.dialect import column_names, translate
from graph.cypher.guards import (GuardError, check_query, is_explain, quote_reserved_types,
                                 strip_literals)
from graph.cypher.schema import NODE_TABLES, REL_TABLES, node_columns
from graph.errors import GraphError, InvalidQuery, QueryTimeout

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
    """One snapshot opened read-only, with its idle connections and id lookups."""

    def __init__(self, manifest: Manifest, path: str, connections: int) -> None:
        self.manifest = manifest
        self.database = open_database(path, read_only=True)
        self.idle: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self.size = connections
        self.created = 0
        self.in_use = 0
        self.lock = threading.Lock()
        self._tables: dict[int, str] | None = None
        certainty = list(manifest.certainty_columns.values())
        self._columns = {label: {c for c, _ in node_columns(label, certainty)}
                         for label in NODE_TABLES}
        self._keys: dict[str, dict[int, int]] = {}

    def columns(self, label: str) -> set[str]:
        """The properties of a label's nodes (a match over several labels gives every
        label's columns, the others' as nulls)."""
        return self._columns.get(label, set())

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

    def node_key(self, conn: Any, internal: dict[str, int]) -> str:
        """``Label:id`` of a node given the engine's internal id."""
        with self.lock:
            if self._tables is None:
                result = conn.execute("CALL show_tables() RETURN id, name, type")
                self._tables = {r[0]: r[1] for r in result.get_all() if r[2] == "NODE"}
            label = self._tables.get(internal["table"], "?")
            keys = self._keys.get(label)
        if keys is None:
            result = conn.execute(f"MATCH (n:`{label}`) RETURN offset(id(n)), n.id")
            keys = {int(o): int(i) for o, i in result.get_all()}
            with self.lock:
                self._keys[label] = keys
        return f"{label}:{keys.get(internal['offset'], internal['offset'])}"


class Reader:
    """Runs queries on the projection's current snapshot."""

    def __init__(self, projection: Projection, *, connections: int = 4) -> None:
        self.projection = projection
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
        store's state, when not given)."""
        parameters = parameters or {}
        _check_text(query)
        written, quoted = query, quote_reserved_types(query)
        try:
            query = translate(quoted)
        except GuardError as error:
            raise InvalidQuery(error.detail, field="query") from None
        for name in parameters:
            if not _PARAMETER.match(name):
                raise InvalidQuery(f"{name!r} is not a parameter name (letters, digits, _).",
                                   field=f"parameters.{name}")
        handle, conn = self._acquire(manifest)
        manifest = handle.manifest
        started = time.perf_counter()
        try:
            conn.set_query_timeout(int(timeout_ms))
            try:
                result = conn.execute(query, parameters) if parameters else conn.execute(query)
            except RuntimeError as error:
                raise _engine_error(error, timeout_ms, query, quoted) from None
            if isinstance(result, list):  # several statements: refused in _check_text
                raise InvalidQuery("One statement per query.", field="query")
            columns = list(result.get_column_names())
            if not is_explain(written):
                columns = column_names(written, columns)
            rows, truncated = [], False
            while result.has_next():
                if len(rows) >= limit:
                    truncated = True
                    break
                rows.append([_json(v, handle, conn) for v in result.get_next()])
            result.close()
        finally:
            self._release(handle, conn)
        elapsed = (time.perf_counter() - started) * 1000
        return Answer(columns, rows, truncated, manifest.as_of, round(elapsed, 3))


def _check_text(query: str) -> None:
    if not query.strip():
        raise InvalidQuery("The query is empty.", field="query")
    try:
        check_query(query)
    except GuardError as error:
        raise InvalidQuery(error.detail, field="query", position=error.position) from None
    body = strip_literals(query).strip().rstrip(";")
    if ";" in body:
        raise InvalidQuery("One statement per query: remove the ';' between statements.",
                           field="query", position=query.find(";"))


_POSITION = re.compile(r"\(line: (\d+), offset: (\d+)\)")


def _engine_error(error: RuntimeError, timeout_ms: int, ran: str, written: str
                  ) -> GraphError:
    """The engine's error as a problem; ``ran`` is the query as the engine ran it,
    ``written`` as the caller wrote it (with only the reserved types quoted)."""
    message = str(error)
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
                    "toBoolean, split, rand, head, last and tail.")
    if ran != written:
        # The engine's positions and excerpts are of the query as it ran.
        message += f" The engine ran it with Neo4j's spellings translated: {ran}"
    return InvalidQuery(message, field="query", **extra)


def _json(value: Any, handle: _Handle, conn: Any) -> Any:
    """An engine value as JSON data."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, datetime):
        return value.isoformat() + ("Z" if value.tzinfo is None else "")
    if isinstance(value, (date, clock)):
        return value.isoformat()
    if isinstance(value, timedelta):
        return value.total_seconds()
    if isinstance(value, Decimal):
        return float(value)
    if isinstance(value, UUID):
        return str(value)
    if isinstance(value, (bytes, bytearray)):
        return base64.b64encode(value).decode()
    if isinstance(value, (list, tuple)):
        return [_json(v, handle, conn) for v in value]
    if isinstance(value, dict):
        nodes, rels = value.get("_NODES", value.get("_nodes")), value.get("_RELS", value.get("_rels"))
        if nodes is not None and rels is not None:  # a path
            return {"nodes": [_json(n, handle, conn) for n in nodes],
                    "relationships": [_json(r, handle, conn) for r in rels]}
        if "_SRC" in value and "_DST" in value:
            start = handle.node_key(conn, value["_SRC"])
            end = handle.node_key(conn, value["_DST"])
            kind = value.get("_LABEL")
            own = {p for p, _ in REL_TABLES.get(kind, ((), []))[1]}
            props = {k: _json(v, handle, conn) for k, v in value.items() if k in own}
            return {"id": f"{kind}:{start}>{end}", "type": kind, "start": start, "end": end,
                    "properties": props}
        if "_ID" in value and "_LABEL" in value:
            label = value["_LABEL"]
            own = handle.columns(label)
            props = {k: _json(v, handle, conn) for k, v in value.items() if k in own}
            return {"id": f"{label}:{props.get('id')}", "labels": [value["_LABEL"]],
                    "properties": props}
        return {str(k): _json(v, handle, conn) for k, v in value.items()}
    return str(value)
