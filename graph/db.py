"""Engines and sessions for SQLite (embedded default) and PostgreSQL (production).

SQLite connections run in WAL mode with foreign keys on and a busy timeout, and
SQLAlchemy, not the sqlite3 module, decides where transactions begin, so that
savepoints and transactional DDL behave as on PostgreSQL. On PostgreSQL, a transaction
that a serialization failure or a deadlock aborted runs again (:func:`retrying`).
"""

from __future__ import annotations

import logging
import random
import threading
import time
import weakref
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.exc import DBAPIError
from sqlalchemy.orm import Session, sessionmaker

from graph import DEFAULT_DATABASE_URL

T = TypeVar("T")
#: Where a connection keeps the writers' queue it holds a place in (its record's info).
_WRITER = "akg_sqlite_writer"
#: Each SQLite engine's queue of writers (:func:`writers_queue`).
_WRITERS: "weakref.WeakKeyDictionary[Engine, threading.Lock]" = weakref.WeakKeyDictionary()


def writers_queue(engine: Engine) -> threading.Lock | None:
    """The lock the writers of a SQLite engine take in turn in this process (None on
    PostgreSQL)."""
    return _WRITERS.get(engine)
log = logging.getLogger("akg.db")

#: PostgreSQL's SQLSTATEs after which the whole transaction may simply run again.
RETRYABLE = {"40001": "serialization failure", "40P01": "deadlock"}
#: How many times a transaction runs before its last retryable error is raised.
TRANSACTION_ATTEMPTS = 5

__all__ = [
    "RETRYABLE",
    "TRANSACTION_ATTEMPTS",
    "retryable",
    "busy",
    "writers_queue",
    "retrying",
    "DEFAULT_DATABASE_URL",
    "SQLITE_BUSY_TIMEOUT_MS",
    "make_engine",
    "make_sessionmaker",
    "schema_change",
    "read_one_snapshot",
]

#: Writers queue on SQLite's single write lock; under load (several robots on a busy
#: laptop) a few seconds of waiting is normal, so a writer gives up only after 15 s (503).
SQLITE_BUSY_TIMEOUT_MS = 15_000


def make_engine(url: str, **kwargs: Any) -> Engine:
    """Create an engine for ``url``; for SQLite, create the file's folder and set pragmas.

    Parameters
    ----------
    url
        ``sqlite:///path.db`` or ``postgresql+psycopg://user@host:port/db``.
    kwargs
        Passed on to :func:`sqlalchemy.create_engine`.
    """
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite":
        kwargs.setdefault("pool_pre_ping", True)
        # Enough connections for the server's worker threads without queueing requests.
        kwargs.setdefault("pool_size", 10)
        kwargs.setdefault("max_overflow", 30)
        engine = create_engine(parsed, **kwargs)
        _configure_postgresql(engine)
        return engine

    database = parsed.database
    if database and database != ":memory:" and not database.startswith("file:"):
        Path(database).expanduser().parent.mkdir(parents=True, exist_ok=True)
    connect_args = kwargs.pop("connect_args", {})
    connect_args.setdefault("timeout", SQLITE_BUSY_TIMEOUT_MS / 1000)
    # Sessions may be used from FastAPI's worker threads, one at a time.
    connect_args.setdefault("check_same_thread", False)
    engine = create_engine(parsed, connect_args=connect_args, **kwargs)
    _configure_sqlite(engine)
    return engine


def _configure_postgresql(engine: Engine) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:
        # The service's queries are small and indexed; on tables without statistics yet
        # the planner may overestimate one and JIT-compile it, which took 160 ms of a
        # 0.1 ms lookup. Interactive queries gain nothing from JIT: turn it off.
        with dbapi_connection.cursor() as cursor:
            cursor.execute("SET jit = off")
        dbapi_connection.commit()


def _configure_sqlite(engine: Engine) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_connection: Any, _record: Any) -> None:
        # Take transaction control away from the sqlite3 module (it would otherwise
        # commit before DDL and break savepoints); SQLAlchemy emits BEGIN below.
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    @event.listens_for(engine, "checkout")
    def _on_checkout(dbapi_connection: Any, _record: Any, _proxy: Any) -> None:
        # Checked on every checkout from the pool: a schema change turns foreign keys off
        # on its connection (schema_change) and on again after; one that died between
        # would hand a connection that enforces nothing to the next request.
        cursor = dbapi_connection.cursor()
        try:
            if cursor.execute("PRAGMA foreign_keys").fetchone()[0] != 1:
                log.warning("a pooled SQLite connection had foreign keys off; turned on")
                cursor.execute("PRAGMA foreign_keys=ON")
            if cursor.execute("PRAGMA busy_timeout").fetchone()[0] < SQLITE_BUSY_TIMEOUT_MS:
                cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
        finally:
            cursor.close()

    # The writers of this process queue here, in turn, before they ask SQLite for its
    # write lock: SQLite's busy handler lets a waiter sleep while later ones take the lock,
    # so under 8 robots some writes waited out the whole busy timeout. Only one writer per
    # process then waits on SQLite (for the other processes').
    writers = threading.Lock()
    _WRITERS[engine] = writers

    @event.listens_for(engine, "begin")
    def _on_begin(connection: Any) -> None:
        # Writers that must not interleave (claims, outcomes) ask for IMMEDIATE: the
        # write lock is taken at BEGIN, so two of them serialise instead of deadlocking.
        mode = connection.get_execution_options().get("sqlite_begin", "DEFERRED")
        if mode != "IMMEDIATE":
            connection.exec_driver_sql(f"BEGIN {mode}")
            return
        # The time in the queue comes out of the busy timeout: a write waits at most that
        # long in all, as without the queue (then 503 contention).
        budget = SQLITE_BUSY_TIMEOUT_MS / 1000
        started = time.monotonic()
        if writers.acquire(timeout=budget):
            connection.connection.info[_WRITER] = writers
        left_ms = max(1, round((budget - (time.monotonic() - started)) * 1000))
        connection.exec_driver_sql(f"PRAGMA busy_timeout={left_ms}")
        try:
            connection.exec_driver_sql("BEGIN IMMEDIATE")
        except Exception:
            _release(connection.connection.info)
            raise
        finally:
            connection.exec_driver_sql(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")

    def _release(info: dict) -> None:
        held = info.pop(_WRITER, None)
        if held is not None:
            held.release()

    @event.listens_for(engine, "commit")
    def _on_commit(connection: Any) -> None:
        _release(connection.connection.info)

    @event.listens_for(engine, "rollback")
    def _on_rollback(connection: Any) -> None:
        _release(connection.connection.info)

    # A connection returned to the pool (or dropped) with its transaction open gives its
    # place in the queue back too.
    @event.listens_for(engine.pool, "reset")
    def _on_reset(_dbapi_connection: Any, record: Any, _reset_state: Any) -> None:
        _release(record.info)

    @event.listens_for(engine.pool, "checkin")
    def _on_checkin(_dbapi_connection: Any, record: Any) -> None:
        _release(record.info)

    @event.listens_for(engine.pool, "invalidate")
    def _on_invalidate(_dbapi_connection: Any, record: Any, *_: Any) -> None:
        _release(record.info)


def read_one_snapshot(session: Session) -> None:
    """Make every read of ``session``'s next transaction see one snapshot of the store:
    REPEATABLE READ on PostgreSQL (SQLite's transactions already read one). A session
    joined to an outer transaction (as in tests) reads in that one, unchanged."""
    bind = session.get_bind()
    if isinstance(bind, Engine) and bind.dialect.name == "postgresql":
        session.connection(execution_options={"isolation_level": "REPEATABLE READ"})


def make_sessionmaker(engine: Engine, *, immediate: bool = False) -> sessionmaker[Session]:
    """Sessions that keep loaded objects usable after commit (responses read them).

    ``immediate`` sessions take SQLite's write lock when their transaction begins.
    """
    bind = engine.execution_options(sqlite_begin="IMMEDIATE") if immediate else engine
    return sessionmaker(bind=bind, expire_on_commit=False)


@contextmanager
def schema_change(engine: Engine) -> Iterator[Connection]:
    """A connection in one transaction for migrations; committed when the block ends.

    SQLite cannot drop a constraint or make a column NOT NULL in place, so migrations
    rebuild such tables (Alembic's batch mode: copy, drop the old table, rename). With
    foreign keys enforced that drop is refused, or cascades, when rows refer to the
    table. SQLite ignores ``PRAGMA foreign_keys`` inside a transaction, so it is turned
    off before BEGIN and on again afterwards, and ``PRAGMA foreign_key_check`` must
    find every reference intact before the transaction commits.
    """
    with engine.connect() as connection:
        if connection.dialect.name != "sqlite":
            with connection.begin():
                yield connection
            return
        driver = connection.connection.driver_connection
        driver.execute("PRAGMA foreign_keys=OFF")
        try:
            with connection.begin():
                yield connection
                broken = connection.exec_driver_sql("PRAGMA foreign_key_check").all()
                if broken:
                    raise RuntimeError(f"The migration broke foreign keys: {broken[:10]}")
        finally:
            driver.execute("PRAGMA foreign_keys=ON")


def retryable(error: BaseException) -> str | None:
    """What PostgreSQL aborted the transaction for, when running it again may succeed."""
    if not isinstance(error, DBAPIError):
        return None
    return RETRYABLE.get(getattr(error.orig, "sqlstate", None) or "")


def busy(error: BaseException) -> bool:
    """Whether SQLite gave up waiting for another writer (its busy timeout ran out)."""
    if not isinstance(error, DBAPIError):
        return False
    text = str(error.orig).lower()
    return "database is locked" in text or "database table is locked" in text


def retrying(session: Session, work: Callable[[], T], *,
             attempts: int = TRANSACTION_ATTEMPTS, pause: float = 0.02) -> T:
    """``work()`` (a whole transaction on ``session``, committed at its end), run again
    after a serialization failure or a deadlock: the session is rolled back and, after a
    short randomised pause that doubles each time, ``work`` runs from the start. After
    ``attempts`` runs the last error is raised (the API answers 503 with Retry-After)."""
    for attempt in range(1, attempts + 1):
        try:
            return work()
        except DBAPIError as error:
            why = retryable(error)
            if why is None or attempt == attempts:
                raise
            session.rollback()
            wait = pause * 2 ** (attempt - 1) * random.uniform(0.5, 1.5)
            log.warning("transaction aborted by a %s (attempt %d of %d); running it again "
                        "in %.0f ms", why, attempt, attempts, wait * 1000)
            time.sleep(wait)
    raise AssertionError("unreachable")
