"""Migrations build the schema the models describe, and go down and up again, on both backends."""

from __future__ import annotations

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect

from app.migrate import downgrade, migration_state, upgrade
from graph.models import Base
from tests.backends import BACKENDS, fresh_database

TABLES = {"property_category", "property_value", "environment", "object", "has_value",
          "affordance", "actor", "action", "belief", "pool", "model", "pool_history",
          "experiment", "idempotency_key", "ground_truth", "run", "event", "snapshot"}


def _tables(engine) -> set[str]:
    return set(inspect(engine).get_table_names()) - {"alembic_version"}


def _diff(engine) -> list:
    with engine.connect() as connection:
        context = MigrationContext.configure(connection, opts={"compare_type": True})
        return compare_metadata(context, Base.metadata)


@pytest.mark.parametrize("backend", BACKENDS)
def test_upgrade_downgrade_upgrade(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (engine, _):
        assert _tables(engine) == set()
        upgrade(engine)
        assert _tables(engine) == TABLES
        assert _diff(engine) == []
        with engine.connect() as connection:
            current, heads = migration_state(connection)
        assert current == heads and current

        downgrade(engine, "base")
        assert _tables(engine) == set()
        with engine.connect() as connection:
            assert migration_state(connection)[0] == set()

        upgrade(engine)
        assert _tables(engine) == TABLES
        assert _diff(engine) == []


def test_models_and_migrations_agree(engine):
    """The shared test database, built only by migrations, has exactly the models' schema."""
    assert _diff(engine) == []
