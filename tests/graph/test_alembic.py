"""pytest-alembic's standard checks of the migrations, on both backends: one head, an
upgrade from base to head one revision at a time, the models matching the migrated
schema, and every revision going down and up again. Its runner is built here (its
documented ``create_alembic_fixture`` way) because its automatic collector cannot be
built by pytest 9 (``-p no:pytest_alembic`` in pyproject.toml)."""

from __future__ import annotations

import pytest
from pytest_alembic import tests as standard
from pytest_alembic.config import Config
from pytest_alembic.runner import runner

from app.migrate import alembic_config
from tests.backends import BACKENDS, fresh_database


@pytest.fixture(params=BACKENDS)
def alembic_runner(request, tmp_path):
    with fresh_database(request.param, tmp_path) as (engine, _):
        with runner(config=Config.from_raw_config(alembic_config()), engine=engine) as context:
            yield context


def test_single_head_revision(alembic_runner):
    standard.test_single_head_revision(alembic_runner)


def test_upgrade(alembic_runner):
    standard.test_upgrade(alembic_runner)


def test_model_definitions_match_ddl(alembic_runner):
    standard.test_model_definitions_match_ddl(alembic_runner)


def test_up_down_consistency(alembic_runner):
    standard.test_up_down_consistency(alembic_runner)



def _rows(engine) -> dict[str, list[dict]]:
    """Every table's rows (as plain data), by table, at the database's revision now."""
    from sqlalchemy import inspect, text

    out = {}
    with engine.connect() as connection:
        for table in inspect(connection).get_table_names():
            if table != "alembic_version":
                out[table] = [{k: _plain(v) for k, v in row._mapping.items()}
                              for row in connection.execute(text(f'SELECT * FROM "{table}"'))]
    return out


def _plain(value):
    import json
    from datetime import datetime

    if isinstance(value, (bytes, memoryview)):
        return bytes(value).hex()
    if isinstance(value, datetime):
        return value.replace(tzinfo=None).isoformat()
    if isinstance(value, str) and value[:1] in "[{":
        try:  # JSON kept as text (SQLite) or as jsonb (PostgreSQL): compared as data
            return json.loads(value)
        except ValueError:
            return value
    return value


def _checksum(rows: list[dict], columns: list[str]) -> tuple[int, str]:
    """(count, sha256 of the rows' ``columns`` in sorted order)."""
    import hashlib
    import json

    digest = hashlib.sha256()
    for line in sorted(json.dumps([r[c] for c in columns], sort_keys=True, default=str)
                       for r in rows):
        digest.update(line.encode())
    return len(rows), digest.hexdigest()


@pytest.mark.parametrize("backend", BACKENDS)
def test_an_upgrade_keeps_the_data_of_the_previous_revision(backend, tmp_path):
    """A store filled through the API, taken back to the previous revision, then upgraded
    to head: every table keeps its rows (row counts, and checksums of the columns both
    revisions have)."""
    from alembic.script import ScriptDirectory

    from app.migrate import downgrade, upgrade
    from tests.app.test_learning_api import _objects, _run_outcome
    from tests.factories import bundled_app, keyed_client

    script = ScriptDirectory.from_config(alembic_config())
    previous = script.get_revision(script.get_current_head()).down_revision
    with fresh_database(backend, tmp_path) as (engine, _):
        app = bundled_app(engine, tmp_path)
        with keyed_client(app) as client:
            assert client.post("/hypotheses/generate", json={}).status_code == 200
            objects = _objects(client, "toy")
            for i in range(3):
                [experiment] = client.post("/experiments/select", json={
                    "environment": "toy", "affordances": ["stack" if i else "carry"],
                    "strategy": "random", "seed": i}).json()
                client.post(f"/experiments/{experiment['id']}/claim", json={"actor": "pr2"})
                assert _run_outcome(client, experiment, objects).status_code == 200
        downgrade(engine, previous)
        before = _rows(engine)
        assert all(before[t] for t in ("action", "model", "belief", "experiment", "event"))
        upgrade(engine)
        after = _rows(engine)
        assert set(after) >= set(before)
        for table, rows in before.items():
            columns = sorted(set(rows[0]) & set(after[table][0])) if rows else []
            assert _checksum(after[table], columns) == _checksum(rows, columns), table
