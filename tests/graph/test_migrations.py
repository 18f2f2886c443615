"""Migrations build the schema the models describe, and go down and up again, on both backends."""

from __future__ import annotations

import json
from datetime import datetime, timezone

import pytest
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import MetaData, Table, inspect, text
from sqlalchemy.exc import IntegrityError

from app.migrate import alembic_config, downgrade, migration_state, upgrade
from graph.models import Base
from graph.names import name_key
from tests.backends import BACKENDS, fresh_database

TABLES = {"property_category", "property_value", "environment", "object", "has_value",
          "affordance", "actor", "action", "belief", "pool", "model", "pool_history",
          "experiment", "idempotency_key", "ground_truth", "run", "event", "snapshot", "plan",
          "schema_revision", "api_key", "network", "network_variable", "network_edge"}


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


# --- 0005: name keys --------------------------------------------------------------------

NAME_KEYS = "0005"
NAMED = ("property_category", "environment", "object", "affordance", "actor")


def _insert(connection, table: str, **row) -> int:
    target = Table(table, MetaData(), autoload_with=connection)
    now = datetime.now(timezone.utc)
    for column in ("created_at", "updated_at", "recorded_at"):
        if column in target.c:
            row.setdefault(column, now)
    return connection.execute(target.insert().values(**row)).inserted_primary_key[0]


def _seed(connection, *, clash: bool = False) -> dict[str, int]:
    """Rows as schema 0004 holds them (written without the models, which are at head):
    a value held by an object that an action uses, so rebuilding a table would cascade
    or be refused if foreign keys were enforced then."""
    ids = {}
    ids["size"] = _insert(connection, "property_category", name="Size", ordinal=True,
                          position=0, description="")
    ids["small"] = _insert(connection, "property_value", category_id=ids["size"],
                           name="small", rank=0)
    ids["toy"] = _insert(connection, "environment", name="toy", description="")
    ids["cafe"] = _insert(connection, "environment", name="Cafe\u0301", description="")
    for name in ("Mug", "Mug-2"):
        ids[name] = _insert(connection, "object", name=name, environment_id=ids["toy"],
                            attributes={})
        _insert(connection, "has_value", object_id=ids[name], category_id=ids["size"],
                property_value_id=ids["small"])
    ids["mug-cafe"] = _insert(connection, "object", name="mug", environment_id=ids["cafe"],
                              attributes={})
    ids["carry"] = _insert(connection, "affordance", name="carry", roles=["tool"],
                           description="")
    ids["pr2"] = _insert(connection, "actor", name="PR2", kind="robot", embodiment="")
    _insert(connection, "action", affordance_id=ids["carry"], actor_id=ids["pr2"],
            tool_id=ids["Mug"], environment_id=ids["toy"], source="demonstration",
            success=True, effects={})
    if clash:
        ids["TOY"] = _insert(connection, "environment", name="TOY", description="")
        ids["mug"] = _insert(connection, "object", name="mug", environment_id=ids["toy"],
                             attributes={})
    return ids


def _counts(engine) -> dict[str, int]:
    with engine.connect() as connection:
        return {table: connection.execute(text(f"SELECT count(*) FROM {table}")).scalar()
                for table in (*NAMED, "property_value", "has_value", "action")}


def _named_diff(engine) -> list:
    """The differences between models and database in the tables 0005 changes."""
    def table_of(change) -> str:
        change = change[0] if isinstance(change, list) else change  # modify_* come in lists
        if len(change) > 2:
            return change[2]  # (op, schema, table, ...)
        item = change[1]  # a table, constraint or index
        return item.name if change[0].endswith("_table") else item.table.name

    def later(change) -> bool:
        # Columns (and their foreign keys) a later migration adds to these tables (0007:
        # environment.revision, 0013: affordance.presupposes_id, 0016: object.overrides).
        if change[0] == "add_fk":
            return all((change[1].table.name, c.name) in LATER_COLUMNS
                       for c in change[1].columns)
        return change[0] == "add_column" and (change[2], change[3].name) in LATER_COLUMNS
    return [change for change in _diff(engine)
            if table_of(change) in NAMED and not later(change)]


#: (table, column) of the named tables that migrations after 0005 add.
LATER_COLUMNS = {("environment", "revision"), ("affordance", "presupposes_id"),
                 ("object", "overrides")}


def _uniques(engine, table: str) -> set[tuple[str, ...]]:
    return {tuple(u["column_names"]) for u in inspect(engine).get_unique_constraints(table)}


@pytest.mark.parametrize("backend", BACKENDS)
def test_name_keys_upgrade_and_downgrade_keep_the_data(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (engine, _):
        upgrade(engine, "0004")
        with engine.begin() as connection:
            ids = _seed(connection)
        before = _counts(engine)

        upgrade(engine, NAME_KEYS)
        assert _counts(engine) == before
        with engine.connect() as connection:
            keys = dict(connection.execute(text("SELECT name, name_key FROM environment")).all())
            assert keys == {"toy": "toy", "Cafe\u0301": "caf\u00e9"}
            assert connection.execute(text(
                "SELECT name_key FROM actor")).scalar() == "pr2"
        assert ("name_key",) in _uniques(engine, "environment")
        assert ("environment_id", "name_key") in _uniques(engine, "object")
        assert ("name",) not in _uniques(engine, "environment")
        assert _named_diff(engine) == []
        # "Mug" in toy and "mug" in Café share a key in different environments; another
        # case of a name in the same environment is refused by the database itself.
        with engine.connect() as connection, pytest.raises(IntegrityError):
            _insert(connection, "object", name="MUG", name_key="mug",
                    environment_id=ids["toy"], attributes={})

        downgrade(engine, "0004")
        assert _counts(engine) == before
        assert "name_key" not in {c["name"] for c in inspect(engine).get_columns("object")}
        assert ("environment_id", "name") in _uniques(engine, "object")
        assert ("name",) in _uniques(engine, "actor")

        upgrade(engine)
        assert _counts(engine) == before
        assert _named_diff(engine) == []


@pytest.mark.parametrize("backend", BACKENDS)
def test_name_keys_upgrade_refuses_names_that_collide(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (engine, _):
        upgrade(engine, "0004")
        with engine.begin() as connection:
            ids = _seed(connection, clash=True)
        before = _counts(engine)
        with pytest.raises(RuntimeError) as raised:
            upgrade(engine)
        message = str(raised.value)
        assert f"environment rows {ids['toy']} 'toy', {ids['TOY']} 'TOY'" in message
        assert (f"object rows {ids['Mug']} 'Mug', {ids['mug']} 'mug' "
                f"with environment_id={ids['toy']}") in message
        assert "nothing was changed" in message
        with engine.connect() as connection:
            assert migration_state(connection)[0] == {"0004"}
        assert "name_key" not in {c["name"] for c in inspect(engine).get_columns("environment")}
        assert _counts(engine) == before


def test_the_migration_computes_the_models_name_key():
    """0005 keeps its own copy of the key function (migrations never change); it agrees."""
    migration = ScriptDirectory.from_config(alembic_config()).get_revision(NAME_KEYS).module
    for name in ("toy", "TOY", "Cafe\u0301", "CAF\u00c9", "Stra\u00dfe", "\u01f0", "J\u030c",
                 "\u0390", "\u1e9e", "pr2-right-arm"):
        assert migration.name_key(name) == name_key(name)


# --- 0006: observed values ---------------------------------------------------------------

@pytest.mark.parametrize("backend", BACKENDS)
def test_observed_values_are_backfilled_from_the_objects(backend, tmp_path):
    """Actions recorded before 0006 get the values their objects hold at the upgrade."""
    with fresh_database(backend, tmp_path) as (engine, _):
        upgrade(engine, "0004")
        with engine.begin() as connection:
            _seed(connection)
        upgrade(engine, "0006")
        with engine.connect() as connection:
            observed = connection.execute(text("SELECT observed FROM action")).scalar()
        if isinstance(observed, str):  # SQLite's JSON comes back as text
            observed = json.loads(observed)
        assert observed == {"tool": {"Size": "small"}, "affected": None}
        downgrade(engine, "0005")
        with engine.connect() as connection:
            columns = {c["name"] for c in inspect(connection).get_columns("action")}
        assert "observed" not in columns
        upgrade(engine)
