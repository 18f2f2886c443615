"""Fixtures: a migrated database with the bundled data per backend, per-test rollback, the app.

Every test runs in a transaction that is rolled back at its end; services' commits
release savepoints inside it (SQLAlchemy's ``join_transaction_mode="create_savepoint"``).
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import Connection, Engine
from sqlalchemy.orm import Session, sessionmaker

from app.config import PROJECT_ROOT, Settings
from app.main import create_app
from app.migrate import upgrade
from app.services.bundled_data import load_bundled_data
from app.services.keys import create_key
from tests.backends import BACKENDS, fresh_database

DATA_DIR = PROJECT_ROOT / "data"


@pytest.fixture(scope="session", params=BACKENDS)
def engine(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Engine]:
    """A database migrated to head with the bundled data loaded, shared by one backend's tests."""
    with fresh_database(request.param, tmp_path_factory.mktemp("db")) as (engine, _):
        upgrade(engine)
        with sessionmaker(bind=engine)() as session:
            load_bundled_data(session=session, data_dir=DATA_DIR)
            ADMIN_KEYS[engine] = create_key(session=session, name="tests-admin",
                                            scopes=["admin"]).secret
        yield engine


#: The committed admin key of each test database, which the ``client`` fixture sends.
ADMIN_KEYS: dict[Engine, str] = {}


@pytest.fixture
def admin_key(engine: Engine) -> str:
    return ADMIN_KEYS[engine]


@pytest.fixture
def backend(engine: Engine) -> str:
    return engine.dialect.name


@pytest.fixture
def connection(engine: Engine) -> Iterator[Connection]:
    with engine.connect() as connection:
        transaction = connection.begin()
        try:
            yield connection
        finally:
            transaction.rollback()


@pytest.fixture
def sessions(connection: Connection) -> sessionmaker[Session]:
    return sessionmaker(
        bind=connection, join_transaction_mode="create_savepoint", expire_on_commit=False
    )


@pytest.fixture
def session(sessions: sessionmaker[Session]) -> Iterator[Session]:
    with sessions() as session:
        yield session


@pytest.fixture
def app(engine: Engine, sessions: sessionmaker[Session], tmp_path):
    # No rate limit: tests send requests as fast as they can (tests/app/test_limits.py
    # checks the limit).
    app = create_app(Settings(database_url=str(engine.url), rate_limit=""), engine=engine)
    app.state.sessionmaker = sessions
    # The test's data is rolled back at its end: its Cypher projection is its own.
    app.state.cypher_root = tmp_path / "cypher"
    app.state.write_sessionmaker = sessions
    # The test's data is uncommitted, so a worker process could not see it: in-process
    # tests record the launch instead (tests/app/test_runs.py runs real workers).
    app.state.launched = []
    app.state.launch_worker = lambda url, run_id: app.state.launched.append(run_id) or 0
    app.state.launch_plan_worker = lambda url, plan_id: app.state.launched.append(plan_id) or 0
    return app


@pytest.fixture
def client(app, admin_key: str) -> Iterator[TestClient]:
    """The app, called with an admin key (tests/app/test_auth.py calls it with others)."""
    with TestClient(app, headers={"Authorization": f"Bearer {admin_key}"}) as client:
        yield client


@pytest.fixture
def anonymous(app) -> Iterator[TestClient]:
    """The app, called without a key."""
    with TestClient(app) as client:
        yield client
