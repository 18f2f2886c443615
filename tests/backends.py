"""Test databases on both backends: a SQLite file, and a private schema on a real PostgreSQL.

PostgreSQL tests use ``AKG_TEST_POSTGRES_URL`` (default: the CI server on 127.0.0.1:5432,
database ``test``). Under pytest-xdist each worker has a database of its own on that server
(``<database>_<worker>_<run>``, made on first use and dropped when the worker ends), so one
worker's advisory locks and connections never meet another's, nor another run's; within it
each test database is a schema of its own. Where no server answers the tests are skipped with the
reason, unless ``AKG_TEST_POSTGRES_REQUIRED=1`` (set by ``.ci/run``), which turns that into
a failure.

Which tests run on PostgreSQL at all is the ``dialect`` marker's business (tests/README.md).
"""

from __future__ import annotations

import os
import shutil
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from sqlalchemy import Connection, Engine, create_engine, text
from sqlalchemy.engine import make_url
from sqlalchemy.exc import OperationalError

from graph.db import make_engine

SERVER_URL = os.environ.get(
    "AKG_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test"
)
POSTGRES_REQUIRED = os.environ.get("AKG_TEST_POSTGRES_REQUIRED") == "1"
#: The pytest-xdist worker this process is ("gw0", ...), or "" when pytest runs alone.
WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")
#: The run the worker belongs to: two runs at once on one server never share a database.
RUN = os.environ.get("PYTEST_XDIST_TESTRUNUID", "")[:8]


def _with_database(url: str, name: str) -> str:
    """``url`` with its database replaced by ``name``."""
    return make_url(url).set(database=name).render_as_string(hide_password=False)


#: Where this process's PostgreSQL test databases live (its worker's own database).
POSTGRES_URL = (_with_database(SERVER_URL, f"{make_url(SERVER_URL).database}_{WORKER}_{RUN}")
                if WORKER else SERVER_URL)
BACKENDS = ["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)]

_unavailable: str | None = None
_checked = False


def postgres_unavailable() -> str | None:
    """Why PostgreSQL cannot be used, or ``None`` when it answers."""
    global _checked, _unavailable
    if not _checked:
        _checked = True
        probe = create_engine(SERVER_URL, connect_args={"connect_timeout": 3},
                              isolation_level="AUTOCOMMIT")
        try:
            with probe.connect() as connection:
                connection.execute(text("SELECT 1"))
                if POSTGRES_URL != SERVER_URL:
                    connection.execute(text(
                        f'CREATE DATABASE "{make_url(POSTGRES_URL).database}"'))
        except OperationalError as error:
            _unavailable = f"PostgreSQL at {SERVER_URL} does not answer: {error.orig}"
        finally:
            probe.dispose()
    return _unavailable


@contextmanager
def _admin(url: str) -> Iterator[Connection]:
    """A connection to ``url`` outside transactions (CREATE and DROP DATABASE need one)."""
    engine = create_engine(url, isolation_level="AUTOCOMMIT")
    try:
        with engine.connect() as connection:
            yield connection
    finally:
        engine.dispose()


def _drop(connection: Connection, name: str) -> None:
    connection.execute(text("SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                            "WHERE datname = :name AND pid <> pg_backend_pid()"),
                       {"name": name})
    connection.execute(text(f'DROP DATABASE IF EXISTS "{name}"'))


def drop_worker_database() -> None:
    """Drop this worker's own database, if it made one (at the end of the session)."""
    if POSTGRES_URL == SERVER_URL or not _checked or _unavailable is not None:
        return
    with _admin(SERVER_URL) as connection:
        _drop(connection, make_url(POSTGRES_URL).database)


def require_postgres() -> None:
    reason = postgres_unavailable()
    if reason is None:
        return
    if POSTGRES_REQUIRED:
        pytest.fail(f"AKG_TEST_POSTGRES_REQUIRED=1 but {reason}")
    pytest.skip(reason)


@contextmanager
def fresh_database(backend: str, folder: Path) -> Iterator[tuple[Engine, str]]:
    """An empty database of ``backend``; yields an engine and a URL-like description."""
    if backend == "sqlite":
        url = f"sqlite:///{folder / f'akg-{uuid.uuid4().hex[:8]}.db'}"
        engine = make_engine(url)
        try:
            yield engine, url
        finally:
            engine.dispose()
        return
    require_postgres()
    schema = f"akg_test_{os.getpid()}_{uuid.uuid4().hex[:8]}"
    admin = create_engine(POSTGRES_URL)
    with admin.begin() as connection:
        connection.execute(text(f'CREATE SCHEMA "{schema}"'))
    engine = make_engine(POSTGRES_URL, connect_args={"options": f"-csearch_path={schema}"})
    try:
        yield engine, f"{POSTGRES_URL} (schema {schema})"
    finally:
        engine.dispose()
        with admin.begin() as connection:
            connection.execute(text(f'DROP SCHEMA "{schema}" CASCADE'))
        admin.dispose()


class Templates:
    """A migrated database with the bundled data, per backend, built once (per worker, on
    first use) by ``build`` and copied for each test that needs a committed database of its
    own: a file copy on SQLite, ``CREATE DATABASE ... TEMPLATE`` on PostgreSQL. Migrating
    and loading take seconds; a copy, a fraction of one."""

    def __init__(self, folder: Path, build: Callable[[Engine], None]) -> None:
        self.folder, self.build = folder, build
        self._sqlite: Path | None = None
        self._postgres: str | None = None

    @contextmanager
    def copy(self, backend: str, folder: Path) -> Iterator[Engine]:
        """A database of ``backend`` equal to the template; dropped afterwards."""
        if backend == "sqlite":
            target = folder / f"akg-{uuid.uuid4().hex[:8]}.db"
            shutil.copyfile(self._sqlite_template(), target)
            engine = make_engine(f"sqlite:///{target}")
            try:
                yield engine
            finally:
                engine.dispose()
            return
        require_postgres()
        template = self._postgres_template()
        name = f"{template}_{uuid.uuid4().hex[:8]}"
        with _admin(POSTGRES_URL) as connection:
            connection.execute(text(f'CREATE DATABASE "{name}" TEMPLATE "{template}"'))
        engine = make_engine(_with_database(POSTGRES_URL, name))
        try:
            yield engine
        finally:
            engine.dispose()
            with _admin(POSTGRES_URL) as connection:
                _drop(connection, name)

    def close(self) -> None:
        if self._postgres is not None:
            with _admin(POSTGRES_URL) as connection:
                _drop(connection, self._postgres)

    def _sqlite_template(self) -> Path:
        if self._sqlite is None:
            path = self.folder / "template.db"
            engine = make_engine(f"sqlite:///{path}")
            try:
                self.build(engine)
                with engine.connect() as connection:  # all of it in the file itself
                    connection.exec_driver_sql("PRAGMA wal_checkpoint(TRUNCATE)")
            finally:
                engine.dispose()
            self._sqlite = path
        return self._sqlite

    def _postgres_template(self) -> str:
        if self._postgres is None:
            name = f"{make_url(POSTGRES_URL).database}_tpl_{os.getpid()}"
            with _admin(POSTGRES_URL) as connection:
                _drop(connection, name)
                connection.execute(text(f'CREATE DATABASE "{name}"'))
            engine = make_engine(_with_database(POSTGRES_URL, name))
            try:
                self.build(engine)
            finally:
                engine.dispose()  # a template may have no connection when it is copied
            self._postgres = name
        return self._postgres
