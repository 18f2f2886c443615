"""SQLite runs with WAL, foreign keys and a busy timeout; the database enforces integrity."""

from __future__ import annotations

import pytest
from sqlalchemy import insert, text
from sqlalchemy.exc import IntegrityError

from graph.db import SQLITE_BUSY_TIMEOUT_MS, make_engine
from graph.models import HasValue, Object, PropertyCategory


def test_sqlite_pragmas(tmp_path):
    engine = make_engine(f"sqlite:///{tmp_path / 'sub' / 'akg.db'}")
    with engine.connect() as connection:
        assert connection.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
        assert connection.exec_driver_sql("PRAGMA foreign_keys").scalar() == 1
        assert connection.exec_driver_sql("PRAGMA busy_timeout").scalar() == SQLITE_BUSY_TIMEOUT_MS
    engine.dispose()
    assert (tmp_path / "sub" / "akg.db").exists()


def test_every_pooled_sqlite_connection_enforces_foreign_keys(tmp_path):
    engine = make_engine(f"sqlite:///{tmp_path / 'akg.db'}")
    with engine.connect() as connection:
        raw = connection.connection.driver_connection
        raw.execute("PRAGMA foreign_keys=OFF")  # as a schema change that died would leave it
        raw.execute("PRAGMA busy_timeout=10")
        first = id(raw)
    with engine.connect() as connection:
        assert id(connection.connection.driver_connection) == first  # the same, pooled
        assert connection.exec_driver_sql("PRAGMA foreign_keys").scalar() == 1
        assert connection.exec_driver_sql("PRAGMA busy_timeout").scalar() == SQLITE_BUSY_TIMEOUT_MS
        assert connection.exec_driver_sql("PRAGMA synchronous").scalar() == 1  # NORMAL
    engine.dispose()


def test_sqlite_transactions_roll_back_ddl_and_savepoints(tmp_path):
    """SQLAlchemy, not the sqlite3 module, owns transactions: savepoints really roll back."""
    engine = make_engine(f"sqlite:///{tmp_path / 'akg.db'}")
    with engine.connect() as connection:
        with connection.begin():
            connection.execute(text("CREATE TABLE t (x INTEGER)"))
            nested = connection.begin_nested()
            connection.execute(text("INSERT INTO t VALUES (1)"))
            nested.rollback()
            connection.execute(text("INSERT INTO t VALUES (2)"))
        assert connection.execute(text("SELECT x FROM t")).scalars().all() == [2]
        connection.rollback()
        transaction = connection.begin()
        connection.execute(text("CREATE TABLE u (x INTEGER)"))
        transaction.rollback()
        assert connection.execute(
            text("SELECT count(*) FROM sqlite_master WHERE name = 'u'")).scalar() == 0
    engine.dispose()


@pytest.mark.dialect
def test_value_must_belong_to_its_category(session):
    """has_value's composite foreign key refuses a value recorded under another category."""
    size = session.query(PropertyCategory).filter_by(name="size").one()
    weight = session.query(PropertyCategory).filter_by(name="weight").one()
    cube = session.query(Object).filter_by(name="Red Cube").one()
    held = session.query(HasValue).filter_by(object_id=cube.id, category_id=size.id).one()
    held.property_value_id = weight.values[0].id
    with pytest.raises(IntegrityError):
        session.flush()
    session.rollback()


@pytest.mark.dialect
def test_one_value_per_category(session):
    size = session.query(PropertyCategory).filter_by(name="size").one()
    cube = session.query(Object).filter_by(name="Red Cube").one()
    with pytest.raises(IntegrityError):
        session.execute(insert(HasValue).values(
            object_id=cube.id, category_id=size.id, property_value_id=size.values[1].id))
    session.rollback()
