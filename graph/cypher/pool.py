"""The query workers: a few processes that run users' Cypher, so that no query can take
the API process down with it.

:class:`QueryPool` hands each query to an idle worker (:mod:`graph.cypher.worker`,
started with the ``spawn`` method: a fresh interpreter that shares nothing with the
API process) and waits for its answer until the query's ``timeout_ms``. A worker that
has not answered by then is killed, whatever the engine is doing, and the query answers
:class:`~graph.errors.QueryTimeout`; one that dies (a crash of the engine, its memory or
CPU limit) answers :class:`~graph.errors.QueryFailed`. Either way the slot gets a new
worker and no other query is affected. When every worker is busy a query waits for one
up to its own timeout, then answers :class:`~graph.errors.QueryBusy`; the timeout counts
again from when a worker takes the query.
"""

from __future__ import annotations

import multiprocessing
import signal
import threading
import time
from typing import Any

from graph.cypher.worker import Limits, serve
from graph.errors import QueryBusy, QueryFailed, QueryTimeout

__all__ = ["QueryPool", "Limits", "KILL_GRACE_MS"]

#: How long past a query's timeout its worker is given to deliver an answer the engine's
#: own timeout made (the engine stops itself at ``timeout_ms``; the kill is for when it
#: cannot).
KILL_GRACE_MS = 100
_CONTEXT = multiprocessing.get_context("spawn")


class _Worker:
    def __init__(self, limits: Limits) -> None:
        self.channel, child = _CONTEXT.Pipe()
        self.process = _CONTEXT.Process(target=serve, args=(child, limits), daemon=True,
                                        name="akg-query-worker")
        self.process.start()
        child.close()

    def stop(self, *, kill: bool = False) -> None:
        if kill:
            self.process.kill()
        else:
            try:
                self.channel.send(None)
            except OSError:
                pass
        self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.channel.close()


class QueryPool:
    """``size`` worker processes under ``limits``, started when first needed."""

    def __init__(self, size: int = 2, limits: Limits | None = None) -> None:
        self.size = size
        self.limits = limits or Limits()
        self._slots = threading.BoundedSemaphore(size)
        self._idle: list[_Worker] = []
        self._busy: set[_Worker] = set()
        self._lock = threading.Lock()
        self._closed = False
        #: Workers replaced since the pool started (killed at a timeout, or dead).
        self.replaced = 0

    def run(self, request: dict[str, Any], *, timeout_ms: int) -> tuple:
        """The worker's reply to ``request`` (see :func:`graph.cypher.worker.answer`)."""
        if not self._slots.acquire(timeout=timeout_ms / 1000):
            raise QueryBusy(f"All {self.size} query workers stayed busy for the query's "
                            f"{timeout_ms} ms; try again shortly (AKG_CYPHER_WORKERS sets "
                            "how many there are).", field="query", retry_after=1)
        worker, keep = None, False
        try:
            worker = self._take()
            with self._lock:
                self._busy.add(worker)
            try:
                worker.channel.send(request)
            except OSError:   # it died before it could take the query
                raise QueryFailed(_death(self._dead(worker), self.limits),
                                  field="query") from None
            # The engine's clock starts about now (a new worker's start-up is not the
            # query's time).
            sent = time.monotonic()
            if not worker.channel.poll((timeout_ms + KILL_GRACE_MS) / 1000):
                elapsed = round((time.monotonic() - sent) * 1000, 3)
                self._discard(worker, kill=True)
                raise QueryTimeout(f"The query did not finish within {timeout_ms} ms and "
                                   "was stopped; narrow it or raise timeout_ms.",
                                   field="timeout_ms", timeout_ms=timeout_ms,
                                   elapsed_ms=elapsed)
            try:
                reply = worker.channel.recv()
            except (EOFError, OSError):
                raise QueryFailed(_death(self._dead(worker), self.limits),
                                  field="query") from None
            if reply[0] == "memory":
                self._discard(worker)   # its heap may be fragmented beyond use
            else:
                keep = True
            return reply
        finally:
            with self._lock:
                self._busy.discard(worker)  # type: ignore[arg-type]
                if keep:
                    self._idle.append(worker)  # type: ignore[arg-type]
            self._slots.release()

    def _take(self) -> _Worker:
        with self._lock:
            while self._idle:
                worker = self._idle.pop()
                if worker.process.is_alive():
                    return worker
                self.replaced += 1
                worker.stop(kill=True)
        return _Worker(self.limits)

    def _discard(self, worker: _Worker, *, kill: bool = False) -> None:
        self.replaced += 1
        # Joined beside the request: the answer does not wait for the process to go.
        threading.Thread(target=worker.stop, kwargs={"kill": kill}, daemon=True).start()

    def _dead(self, worker: _Worker) -> int | None:
        self.replaced += 1
        worker.process.join(timeout=5)
        code = worker.process.exitcode
        worker.channel.close()
        return code

    def pids(self) -> list[int]:
        """The process ids of the workers now running (idle or busy)."""
        with self._lock:
            return [w.process.pid for w in (*self._idle, *self._busy)
                    if w.process.pid is not None and w.process.is_alive()]

    def close(self) -> None:
        with self._lock:
            idle, self._idle = self._idle, []
        for worker in idle:
            worker.stop()


def _death(code: int | None, limits: Limits) -> str:
    """Why a worker ended, as a sentence for the caller."""
    if code is not None and code < 0:
        number = -code
        if number == signal.SIGXCPU:
            return (f"The query used more than the query worker's {limits.cpu_seconds} CPU "
                    "seconds and was stopped (AKG_CYPHER_WORKER_CPU_SECONDS).")
        name = signal.Signals(number).name if number in signal.Signals._value2member_map_ \
            else str(number)
        return (f"The query engine's process ended ({name}) while running this query; "
                "nothing was changed, and the next query gets a new process. Simplify the "
                "query (or report it: it is a fault of the engine).")
    return ("The query engine's process ended while running this query (exit code "
            f"{code}); nothing was changed, and the next query gets a new process.")
