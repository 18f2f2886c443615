"""Fixtures for tests that run real server and worker processes on a committed database."""

from __future__ import annotations

import pytest
from sqlalchemy.orm import sessionmaker

from app.migrate import upgrade
from app.services.bundled_data import load_bundled_data
from tests.backends import fresh_database
from tests.conftest import DATA_DIR


@pytest.fixture
def database(request, tmp_path):
    """A fresh database (SQLite; PostgreSQL too for a test marked ``dialect``), migrated,
    with the bundled data committed."""
    with fresh_database(request.param, tmp_path) as (engine, _):
        upgrade(engine)
        with sessionmaker(bind=engine)() as session:
            load_bundled_data(session=session, data_dir=DATA_DIR)
        yield engine
