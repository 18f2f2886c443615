"""The event streams of one server process, as a bounded resource.

One poll of the ``event`` table per process (every ``POLL_SECONDS`` while any stream is
open) is handed to every open stream, instead of one query per stream each time: the
streams' cost on the database and the event loop no longer grows with their number.
A stream that resumes from an older event first reads what it missed from the database,
up to the event the feed had reached when it joined, then takes the feed's events: no
event is lost or sent twice. Streams are capped in total and per client (a key, or an
address without one); a client that does not read keeps at most ``buffer`` events
waiting, and past that its stream ends (it resumes with ``Last-Event-ID``)."""

from __future__ import annotations

import asyncio
import logging
import threading
from collections import Counter, deque
from collections.abc import Callable, Collection
from dataclasses import dataclass, field

import anyio

from app.exceptions import StreamsFull, TooManyStreams
from graph.repositories.events import events_after, latest_event_id

__all__ = ["EventFeed", "Subscriber", "Row", "POLL_SECONDS"]

POLL_SECONDS = 0.5
log = logging.getLogger("akg.events")
#: (id, kind, payload, ISO time)
Row = tuple[int, str, dict, str]


@dataclass(eq=False)
class Subscriber:
    """One open stream: the events the feed has for it, in order."""

    identity: str
    kinds: frozenset[str]
    #: The newest event id the feed had when this stream joined: older ones it reads
    #: from the database itself.
    live_from: int
    buffer: int
    pending: deque[Row] = field(default_factory=deque)
    overflowed: bool = False
    wake: asyncio.Event = field(default_factory=asyncio.Event)

    def offer(self, row: Row) -> None:
        if self.kinds and row[1] not in self.kinds:
            return
        if len(self.pending) >= self.buffer:
            self.overflowed = True  # a consumer this slow resumes from the database
            self.pending.clear()
        else:
            self.pending.append(row)
        self.wake.set()

    async def next(self, timeout: float) -> Row | None:
        """The next event, or None after ``timeout`` seconds without one (or on overflow)."""
        if not self.pending and not self.overflowed:
            self.wake.clear()
            try:
                await asyncio.wait_for(self.wake.wait(), timeout)
            except TimeoutError:
                return None
        return None if self.overflowed or not self.pending else self.pending.popleft()


class EventFeed:
    """The streams of this process, and the one poll that feeds them."""

    def __init__(self, sessions: Callable[[], Callable], *, buffer: int = 1000,
                 poll_seconds: float = POLL_SECONDS) -> None:
        """``sessions()``: the app's sessionmaker now (tests bind another after start-up)."""
        self.sessions, self.poll_seconds, self.buffer = sessions, poll_seconds, buffer
        self._subscribers: set[Subscriber] = set()
        self._per_client: Counter[str] = Counter()
        self._cursor: int | None = None
        self._task: asyncio.Task | None = None
        self._lock = asyncio.Lock()
        #: One read of the events table at a time per process (the poll, a backlog): short
        #: indexed queries, and a process's streams never hold more than one connection.
        self._reading = threading.Lock()

    @property
    def open_streams(self) -> int:
        return len(self._subscribers)

    async def open(self, identity: str, kinds: Collection[str] = (), *, max_streams: int,
                   max_per_client: int) -> Subscriber:
        """Join the feed, or refuse: 429 past the client's share, 503 when full."""
        if self._per_client[identity] >= max_per_client:
            raise TooManyStreams(
                f"This client has {self._per_client[identity]} event streams open, as many "
                "as AKG_MAX_EVENT_STREAMS_PER_CLIENT allows; close one first.")
        if len(self._subscribers) >= max_streams:
            raise StreamsFull(f"This server process has {len(self._subscribers)} event "
                              "streams open, as many as AKG_MAX_EVENT_STREAMS allows.")
        async with self._lock:
            if self._cursor is None:
                self._cursor = await anyio.to_thread.run_sync(self._latest)
        # No await from here on: the feed's cursor and the new subscriber agree.
        subscriber = Subscriber(identity, frozenset(kinds), self._cursor, self.buffer)
        self._subscribers.add(subscriber)
        self._per_client[identity] += 1
        loop = asyncio.get_running_loop()
        if self._task is None or self._task.done() or self._task.get_loop() is not loop:
            # (a feed outlives an event loop where an app is served by more than one, as
            # in tests: the new loop gets a poll of its own)
            self._task = loop.create_task(self._poll())
        return subscriber

    async def leave(self, subscriber: Subscriber) -> None:
        """Close the stream's place; the last one to leave stops the poll and waits for a
        read in flight, so nothing reads the events table for streams no longer open."""
        self.close(subscriber)
        task = self._task
        if self._subscribers or task is None or task.done():
            return
        if task.get_loop() is not asyncio.get_running_loop():
            return
        self._task, self._cursor = None, None  # a stream that opens meanwhile starts anew
        task.cancel()
        await asyncio.wait([task])

    def close(self, subscriber: Subscriber) -> None:
        if subscriber in self._subscribers:
            self._subscribers.discard(subscriber)
            self._per_client[subscriber.identity] -= 1
            if self._per_client[subscriber.identity] <= 0:
                del self._per_client[subscriber.identity]

    def backlog(self, after: int, until: int, kinds: Collection[str]) -> list[Row]:
        """Up to 500 events in (``after``, ``until``]: what a resuming stream missed."""
        with self._reading, self.sessions()() as session:
            return [_row(e) for e in events_after(session, after, kinds=list(kinds),
                                                  until=until)]

    def _latest(self) -> int:
        with self._reading, self.sessions()() as session:
            return latest_event_id(session)

    def _fetch(self, cursor: int) -> list[Row]:
        rows: list[Row] = []
        with self._reading, self.sessions()() as session:
            while True:
                page = [_row(e) for e in events_after(session, cursor)]
                rows += page
                if len(page) < 500:
                    return rows
                cursor = page[-1][0]

    async def _poll(self) -> None:
        try:
            while self._subscribers:
                try:
                    rows = await anyio.to_thread.run_sync(self._fetch, self._cursor)
                except Exception:  # the database is away: the streams wait, the feed retries
                    log.warning("the event feed could not read events", exc_info=True)
                    rows = []
                for row in rows:
                    self._cursor = row[0]
                    for subscriber in tuple(self._subscribers):
                        subscriber.offer(row)
                await asyncio.sleep(self.poll_seconds)
        finally:
            # Reached without an await after the loop's test: no stream joined meanwhile.
            if self._task is asyncio.current_task():
                self._task = None
                if not self._subscribers:
                    self._cursor = None


def _row(event) -> Row:
    return (event.id, event.kind, event.payload, event.at.isoformat())
