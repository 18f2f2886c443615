"""Fixtures: a migrated database with the bundled data per backend, per-test rollback, the app;
and the tiers (tests/README.md).

Every test runs in a transaction that is rolled back at its end; services' commits
release savepoints inside it (SQLAlchemy's ``join_transaction_mode="create_savepoint"``).

A test that uses a database (``engine``, ``database``) runs on SQLite; marked ``dialect``
it runs on PostgreSQL as well (and is then ``postgres`` there). Tests in ``tests/sim/`` are
``sim``. A test that connects to PyBullet without ``sim``, or starts ``akg`` or Python in
a subprocess without ``process``, fails and says so: the fast tier stays what it says.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import Connection, Engine
from sqlalchemy.orm import Session, sessionmaker

from app.config import PROJECT_ROOT, Settings
from app.main import create_app
from app.migrate import upgrade
from app.services.bundled_data import load_bundled_data
from app.services.keys import create_key
from tests.backends import BACKENDS, Templates, drop_worker_database, fresh_database

DATA_DIR = PROJECT_ROOT / "data"
TESTS = Path(__file__).resolve().parent

#: The fixtures that open a database, and the scope each is parametrised at.
_DATABASE_FIXTURES = {"engine": "session", "database": "function"}


def backends_of(definition) -> list:
    """The databases a test runs on: SQLite; PostgreSQL too when it is marked ``dialect``
    (or those it names); each with toy learned when it is marked ``learned``."""
    dialect = definition.get_closest_marker("dialect")
    chosen = [("sqlite", ())] if dialect is None else [
        (b.values[0], b.marks) if hasattr(b, "values") else (b, ()) for b in BACKENDS]
    if dialect is not None and dialect.args:
        chosen = [(name, marks) for name, marks in chosen if name in dialect.args]
    if definition.get_closest_marker("learned") is not None:
        return [pytest.param(f"{name}-learned", marks=marks, id=f"{name}-learned")
                for name, marks in chosen]
    return [pytest.param(name, marks=marks, id=name) for name, marks in chosen]


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """SQLite for every test with a database; PostgreSQL too for those marked ``dialect``."""
    backends = backends_of(metafunc.definition)
    # A test that parametrises the name itself (a planner's "engine") means its own thing.
    named = {name.strip() for marker in metafunc.definition.iter_markers("parametrize")
             for name in (marker.args[0].split(",") if isinstance(marker.args[0], str)
                          else marker.args[0])}
    for name, scope in _DATABASE_FIXTURES.items():
        if name in metafunc.fixturenames and name not in named:
            metafunc.parametrize(name, backends, indirect=True, scope=scope)
            return


#: Markers of the tests that take longest, by how early they are started.
_FIRST = ("slow", "browser", "process", "sim", "fuzz")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if (TESTS / "sim") in Path(item.fspath).parents:
            item.add_marker(pytest.mark.sim)
    # The long tests first: the workers of a parallel run then end together, instead of
    # one of them starting a minute-long test when the others are done. (The order is the
    # same in every worker, as pytest-xdist needs; within a tier it is the files' order.)
    def rank(item: pytest.Item) -> int:
        return next((i for i, name in enumerate(_FIRST) if item.get_closest_marker(name)),
                    len(_FIRST))

    items.sort(key=rank)


def pytest_sessionfinish(session: pytest.Session) -> None:
    drop_worker_database()


_TIER_ERROR = ("{what} in a test not marked {marker!r}: mark it (tests/README.md) so that "
               "`make test-fast` leaves it out")


_OUR_PACKAGES = {"app", "graph", "learning", "planner", "sim", "tests", "examples", "bench"}


def _runs_our_code(arguments: list[str]) -> bool:
    """Whether ``python ARGUMENTS`` runs akg's code (a script of the repository, ``-c``, or
    ``-m`` one of its packages); a planner's driver (``-m pyperplan``, fast-downward's
    script) belongs to the library that starts it."""
    if not arguments:
        return True
    first = arguments[0]
    if first == "-c":
        return True
    if first == "-m":
        return len(arguments) > 1 and arguments[1].split(".")[0] in _OUR_PACKAGES
    path = Path(first).resolve()
    return PROJECT_ROOT in path.parents and ".venv" not in path.parts


@pytest.fixture(autouse=True)
def _tier_guard(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail a test that does what its markers say it does not (the fast tier's promise)."""
    if request.node.get_closest_marker("sim") is None:
        import pybullet

        def guarded_connect(*args, **kwargs):
            raise AssertionError(_TIER_ERROR.format(what="pybullet.connect", marker="sim"))

        monkeypatch.setattr(pybullet, "connect", guarded_connect)
    if request.node.get_closest_marker("process") is None:
        popen_init = subprocess.Popen.__init__

        def guarded_init(self, args, *rest, **kwargs):
            argv = ([os.fsdecode(args)] if isinstance(args, (str, bytes, os.PathLike))
                    else [os.fsdecode(a) for a in args])
            name = Path(argv[0].split()[0]).name
            if name == "akg" or (name.startswith("python") and _runs_our_code(argv[1:])):
                raise AssertionError(_TIER_ERROR.format(what=f"a {name} subprocess",
                                                        marker="process"))
            popen_init(self, args, *rest, **kwargs)

        monkeypatch.setattr(subprocess.Popen, "__init__", guarded_init)


@pytest.fixture(scope="session")
def engine(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Engine]:
    """A database migrated to head with the bundled data loaded, shared by one backend's tests
    (``<backend>-learned``: with toy learned too, shared by the tests marked ``learned``)."""
    backend, _, learned = request.param.partition("-")
    folder = tmp_path_factory.mktemp("db")
    with fresh_database(backend, folder) as (engine, _):
        migrated_with_bundled_data(engine)
        with sessionmaker(bind=engine)() as session:
            ADMIN_KEYS[engine] = create_key(session=session, name="tests-admin",
                                            scopes=["admin"]).secret
        if learned:
            _learn_toy(engine, folder)
        yield engine


def _learn_toy(engine: Engine, folder: Path) -> None:
    """Hypotheses from toy's demonstrations, then the information-gain loop against the
    committed toy calibration (table executor) to the stopping rule, committed: what the
    tests marked ``learned`` start from (made once per session, each test rolled back)."""
    from app.worker import execute_run
    from graph import beliefs

    app = create_app(Settings(database_url=str(engine.url), rate_limit=""), engine=engine)
    app.state.cypher_root = folder / "cypher"
    app.state.launch_worker = lambda url, run_id: 0  # the run is executed here, below
    with TestClient(app, headers={"Authorization": f"Bearer {ADMIN_KEYS[engine]}"}) as client:
        assert client.post("/hypotheses/generate", json={}).status_code == 200
        run = client.post("/runs", json={"environment": "toy", "max_experiments": 200})
        assert run.status_code == 202, run.text
        assert execute_run(app.state.sessionmaker, run.json()["id"]) == "done"
    beliefs._CACHE.clear()


def migrated_with_bundled_data(engine: Engine) -> None:
    """Migrate ``engine``'s database to head and load the bundled data into it."""
    upgrade(engine)
    with sessionmaker(bind=engine)() as session:
        load_bundled_data(session=session, data_dir=DATA_DIR)


@pytest.fixture(scope="session")
def templates(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Templates]:
    """Migrated databases with the bundled data, built once per session (per worker) and
    copied for each test that needs a committed database of its own (``database``)."""
    made = Templates(tmp_path_factory.mktemp("templates"), migrated_with_bundled_data)
    try:
        yield made
    finally:
        made.close()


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
