"""Test databases on both backends: a SQLite file, and a private schema on a real PostgreSQL.

PostgreSQL tests use ``AKG_TEST_POSTGRES_URL`` (default: the CI server on 127.0.0.1:5432,
database ``test``). Each database gets its own schema, so tests never touch other data
in that database. Where no server answers the tests are skipped with the reason, unless
``AKG_TEST_POSTGRES_REQUIRED=1`` (set by ``.ci/run``), which turns that into a failure.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from sqlalchemy import Engine, create_engine, text
from sqlalchemy.exc import OperationalError

from graph.db import make_engine

POSTGRES_URL = os.environ.get(
    "AKG_TEST_POSTGRES_URL", "postgresql+psycopg://postgres@127.0.0.1:5432/test"
)
POSTGRES_REQUIRED = os.environ.get("AKG_TEST_POSTGRES_REQUIRED") == "1"
BACKENDS = ["sqlite", pytest.param("postgresql", marks=pytest.mark.postgres)]

_unavailable: str | None = None
_checked = False


def postgres_unavailable() -> str | None:
    """Why PostgreSQL cannot be used, or ``None`` when it answers."""
    global _checked, _unavailable
    if not _checked:
        _checked = True
        probe = create_engine(POSTGRES_URL, connect_args={"connect_timeout": 3})
        try:
            with probe.connect() as connection:
                connection.execute(text("SELECT 1"))
        except OperationalError as error:
            _unavailable = f"PostgreSQL at {POSTGRES_URL} does not answer: {error.orig}"
        finally:
            probe.dispose()
    return _unavailable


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
