"""A query worker: the process that runs users' Cypher, apart from the API process.

:func:`serve` is the whole life of one worker (started by :mod:`graph.cypher.pool`):
it confines itself (OS limits on memory, CPU and file writes, no core files, a working
directory and ``HOME`` that hold nothing), then answers requests from its channel one
at a time: open the named snapshot read-only (the last few are kept open), run the
query on a fresh connection with the engine's own timeout and hop bound, and send back
the rows as JSON data. Whatever the engine does to this process (a crash, a runaway
allocation, an expression its timeout cannot interrupt) ends this process only; the
pool answers the request and starts another.
"""

from __future__ import annotations

import base64
import math
import os
import resource
import signal
import tempfile
import time
from collections import OrderedDict
from dataclasses import dataclass
from datetime import date, datetime, time as clock, timedelta
from decimal import Decimal
from typing import Any
from uuid import UUID

__all__ = ["Limits", "serve", "answer", "KEPT_SNAPSHOTS"]

#: Snapshots a worker keeps open: the engine reserves address space for each, so one; a
#: query of another snapshot closes it and opens that one.
KEPT_SNAPSHOTS = 1


@dataclass(frozen=True)
class Limits:
    """What one worker may use. ``memory_bytes``: its address space (``RLIMIT_AS``);
    ``cpu_seconds``: CPU time per query (``RLIMIT_CPU``, raised before each); ``threads``:
    the engine's threads per query; ``max_hops``: the engine's own bound on a
    variable-length pattern (beside the guard's)."""

    memory_bytes: int = 2 << 30
    cpu_seconds: int = 60
    threads: int = 1
    max_hops: int = 10

    @property
    def database_bytes(self) -> int:
        """The largest snapshot a worker opens: the engine reserves address space for
        it at every open (8 TB by default, more than any limit allows), a power of two;
        a quarter of the worker's."""
        return 1 << max(24, (self.memory_bytes // 4).bit_length() - 1)

    @property
    def buffer_pool_bytes(self) -> int:
        """The engine's page cache: an eighth of the worker's memory, at most 256 MB."""
        return min(256 << 20, self.memory_bytes // 8)


def _confine(limits: Limits) -> None:
    empty = tempfile.mkdtemp(prefix="akg-query-worker-")
    os.chdir(empty)
    os.environ["HOME"] = empty
    for name in list(os.environ):
        if name.startswith(("AKG_", "PG", "DATABASE")):
            del os.environ[name]   # no secret of the service's in a query's reach
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    # The engine's progress bar would print here; the limit below would fail any write
    # to a server's stdout redirected to a file.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)
    # The read-only engine writes no file; a query that tries (COPY ... TO) fails with
    # EFBIG instead of writing (SIGXFSZ would end the process instead).
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))
    resource.setrlimit(resource.RLIMIT_AS, (limits.memory_bytes, limits.memory_bytes))


def _cpu_budget(seconds: int) -> None:
    """Let the coming query use ``seconds`` of CPU (the limit counts the whole process)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    used = math.ceil(usage.ru_utime + usage.ru_stime)
    _, hard = resource.getrlimit(resource.RLIMIT_CPU)
    soft = used + seconds
    resource.setrlimit(resource.RLIMIT_CPU, (soft, hard if hard != resource.RLIM_INFINITY
                                             and hard >= soft else resource.RLIM_INFINITY))


class _Snapshot:
    """One snapshot opened read-only, and the lookups its answers need."""

    def __init__(self, path: str, certainty: list[str], limits: Limits) -> None:
        import ladybug

        from graph.cypher.schema import NODE_TABLES, node_columns

        self.database = ladybug.Database(path, read_only=True,
                                         buffer_pool_size=limits.buffer_pool_bytes,
                                         max_num_threads=limits.threads,
                                         max_db_size=limits.database_bytes)
        self._columns = {label: {c for c, _ in node_columns(label, certainty)}
                         for label in NODE_TABLES}
        self._tables: dict[int, str] | None = None
        self._keys: dict[str, dict[int, int]] = {}

    def columns(self, label: str) -> set[str]:
        return self._columns.get(label, set())

    def node_key(self, conn: Any, internal: dict[str, int]) -> str:
        """``Label:id`` of a node given the engine's internal id."""
        if self._tables is None:
            result = conn.execute("CALL show_tables() RETURN id, name, type")
            self._tables = {r[0]: r[1] for r in result.get_all() if r[2] == "NODE"}
        label = self._tables.get(internal["table"], "?")
        keys = self._keys.get(label)
        if keys is None:
            result = conn.execute(f"MATCH (n:`{label}`) RETURN offset(id(n)), n.id")
            keys = self._keys[label] = {int(o): int(i) for o, i in result.get_all()}
        return f"{label}:{keys.get(internal['offset'], internal['offset'])}"

    def close(self) -> None:
        self.database.close()


def answer(snapshots: OrderedDict[str, _Snapshot], request: dict[str, Any],
           limits: Limits) -> tuple:
    """One request's reply: ``("ok", columns, rows, truncated, elapsed_ms)``,
    ``("engine", message)`` for an error the engine raised on the query, or ``("open",
    message)`` when the snapshot could not be opened (cleaned away, say)."""
    import ladybug

    path = request["path"]
    snapshot = snapshots.get(path)
    if snapshot is None:
        while len(snapshots) >= KEPT_SNAPSHOTS:
            snapshots.popitem(last=False)[1].close()
        try:
            snapshot = snapshots[path] = _Snapshot(path, request["certainty"], limits)
        except RuntimeError as error:
            return ("open", str(error))
    snapshots.move_to_end(path)
    started = time.perf_counter()
    conn = ladybug.Connection(snapshot.database)   # fresh: no setting outlives a query
    try:
        conn.set_query_timeout(int(request["timeout_ms"]))
        conn.execute(f"CALL var_length_extend_max_depth={int(limits.max_hops)}")
        parameters = request["parameters"]
        try:
            result = conn.execute(request["query"], parameters) if parameters else \
                conn.execute(request["query"])
        except RuntimeError as error:
            message = str(error)
            if "bad_alloc" in message or ("Buffer manager" in message and "memory" in message):
                return ("memory", _out_of_memory(limits))
            return ("engine", message)
        if isinstance(result, list):
            return ("engine", "One statement per query.")
        columns = list(result.get_column_names())
        rows, truncated, limit = [], False, request["limit"]
        while result.has_next():
            if len(rows) >= limit:
                truncated = True
                break
            rows.append([_json(v, snapshot, conn) for v in result.get_next()])
        result.close()
    finally:
        conn.close()
    return ("ok", columns, rows, truncated, (time.perf_counter() - started) * 1000)


def _out_of_memory(limits: Limits) -> str:
    return (f"The query needed more memory than a query worker has "
            f"({limits.memory_bytes >> 20} MB, AKG_CYPHER_WORKER_MEMORY_MB); narrow it.")


def serve(channel: Any, limits: Limits) -> None:
    """Answer requests from ``channel`` until it closes or sends ``None``."""
    _confine(limits)
    snapshots: OrderedDict[str, _Snapshot] = OrderedDict()
    while True:
        try:
            request = channel.recv()
        except (EOFError, OSError):
            break
        if request is None:
            break
        _cpu_budget(limits.cpu_seconds)
        try:
            reply = answer(snapshots, request, limits)
        except MemoryError:
            reply = ("memory", _out_of_memory(limits))
        channel.send(reply)
    for snapshot in snapshots.values():
        snapshot.close()


def _json(value: Any, snapshot: _Snapshot, conn: Any) -> Any:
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
        return [_json(v, snapshot, conn) for v in value]
    if isinstance(value, dict):
        return _structure(value, snapshot, conn)
    return str(value)


def _structure(value: dict, snapshot: _Snapshot, conn: Any) -> Any:
    """A node, relationship, path or map as JSON data."""
    from graph.cypher.schema import REL_TABLES

    nodes, rels = value.get("_NODES", value.get("_nodes")), value.get("_RELS", value.get("_rels"))
    if nodes is not None and rels is not None:  # a path
        return {"nodes": [_json(n, snapshot, conn) for n in nodes],
                "relationships": [_json(r, snapshot, conn) for r in rels]}
    if "_SRC" in value and "_DST" in value:
        start = snapshot.node_key(conn, value["_SRC"])
        end = snapshot.node_key(conn, value["_DST"])
        kind = value.get("_LABEL")
        own = {p for p, _ in REL_TABLES.get(kind, ((), []))[1]}
        props = {k: _json(v, snapshot, conn) for k, v in value.items() if k in own}
        return {"id": f"{kind}:{start}>{end}", "type": kind, "start": start, "end": end,
                "properties": props}
    if "_ID" in value and "_LABEL" in value:
        label = value["_LABEL"]
        own = snapshot.columns(label)
        props = {k: _json(v, snapshot, conn) for k, v in value.items() if k in own}
        return {"id": f"{label}:{props.get('id')}", "labels": [value["_LABEL"]],
                "properties": props}
    return {str(k): _json(v, snapshot, conn) for k, v in value.items()}
