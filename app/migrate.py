"""Running and inspecting the Alembic migrations from the service and the CLI."""

from __future__ import annotations

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Connection, Engine

from app.config import PROJECT_ROOT
from graph.db import schema_change

__all__ = ["alembic_config", "upgrade", "downgrade", "migration_state"]


def alembic_config(connection: Connection | None = None, url: str | None = None) -> Config:
    """An Alembic config for this project's ``migrations/``, bound to a connection or URL."""
    config = Config(str(PROJECT_ROOT / "alembic.ini"))
    config.set_main_option("script_location", str(PROJECT_ROOT / "migrations"))
    if url is not None:
        config.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    if connection is not None:
        config.attributes["connection"] = connection
    return config


def upgrade(engine: Engine, revision: str = "head") -> None:
    with schema_change(engine) as connection:
        command.upgrade(alembic_config(connection), revision)


def downgrade(engine: Engine, revision: str = "base") -> None:
    with schema_change(engine) as connection:
        command.downgrade(alembic_config(connection), revision)


def migration_state(connection: Connection) -> tuple[set[str], set[str]]:
    """The revisions the database is at, and the heads of the migration scripts."""
    current = set(MigrationContext.configure(connection).get_current_heads())
    heads = set(ScriptDirectory.from_config(alembic_config()).get_heads())
    return current, heads
