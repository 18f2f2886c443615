"""Alembic environment: runs the static migrations against a connection or a URL.

A caller may hand in a live connection as ``config.attributes["connection"]`` (the
CLI and the tests do), or an engine (pytest-alembic does); otherwise the URL is ``sqlalchemy.url`` from the config, or
``AKG_DATABASE_URL``, or the embedded default.
"""

from __future__ import annotations

import os

from alembic import context
from sqlalchemy import Engine

from graph.db import DEFAULT_DATABASE_URL, make_engine, schema_change
from graph.models import Base

config = context.config
target_metadata = Base.metadata


def _url() -> str:
    return (
        config.get_main_option("sqlalchemy.url")
        or os.environ.get("AKG_DATABASE_URL")
        or DEFAULT_DATABASE_URL
    )


def _run(connection) -> None:
    context.configure(
        connection=connection,
        target_metadata=target_metadata,
        render_as_batch=connection.dialect.name == "sqlite",
        compare_type=True,
        transaction_per_migration=True,
    )
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_offline() -> None:
    context.configure(url=_url(), target_metadata=target_metadata, literal_binds=True)
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    connection = config.attributes.get("connection")
    if isinstance(connection, Engine):  # pytest-alembic hands in an engine
        with schema_change(connection) as live:
            _run(live)
        return
    if connection is not None:
        _run(connection)
        return
    engine = make_engine(_url())
    try:
        with schema_change(engine) as connection:
            _run(connection)
    finally:
        engine.dispose()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
