"""PostgreSQL: an outcome whose transaction a real deadlock aborts runs again and is
recorded once; a transaction that keeps failing gives up after a bounded number of runs.

The deadlock is made, not mocked: another connection holds the carry belief's row lock
while the outcome holds its experiment's and waits for the belief; that connection then
asks for the experiment. PostgreSQL detects the cycle on the outcome's side (its
``deadlock_timeout`` is the default 1 s; the other connection's is raised to 30 s) and
aborts the outcome's transaction."""

from __future__ import annotations

import threading
import time

import psycopg
import pytest
from sqlalchemy import select, text
from sqlalchemy.exc import OperationalError
from sqlalchemy.orm import sessionmaker

from app.services.consistency import check_store
from graph.db import retrying
from graph.models import Action, Affordance, Belief
from tests.backends import fresh_database
from tests.factories import bundled_app, keyed_client
from tests.app.test_learning_api import _objects, _run_outcome

pytestmark = pytest.mark.postgres


def test_an_outcome_aborted_by_a_deadlock_runs_again_and_counts_once(tmp_path, caplog):
    with fresh_database("postgresql", tmp_path) as (engine, _):
        app = bundled_app(engine, tmp_path)
        sessions = sessionmaker(bind=engine, expire_on_commit=False)
        with keyed_client(app) as client:
            assert client.post("/hypotheses/generate", json={}).status_code == 200
            objects = _objects(client, "toy")
            [experiment] = client.post("/experiments/select", json={
                "environment": "toy", "affordances": ["carry"]}).json()
            assert client.post(f"/experiments/{experiment['id']}/claim",
                               json={"actor": "pr2"}).status_code == 200
            with sessions() as session:
                carry = session.scalars(select(Affordance.id)
                                        .where(Affordance.name == "carry")).one()
                version = session.scalars(select(Belief.version)
                                          .where(Belief.affordance_id == carry)).one()

            answer = {}
            with engine.connect() as other:
                transaction = other.begin()
                other.execute(text("SET LOCAL deadlock_timeout = '30s'"))
                other.execute(text("SELECT id FROM belief WHERE affordance_id = :a FOR UPDATE"),
                              {"a": carry})

                def post():
                    answer["response"] = _run_outcome(client, experiment, objects)

                caplog.set_level("WARNING", logger="akg.db")
                poster = threading.Thread(target=post)
                poster.start()
                time.sleep(0.5)  # the outcome now holds its experiment, waits for the belief
                # The cycle: this connection waits for the experiment the outcome holds.
                other.execute(text("SELECT id FROM experiment WHERE id = :e FOR UPDATE"),
                              {"e": experiment["id"]})
                transaction.rollback()  # lets the outcome's second run through
                poster.join(timeout=60)
            response = answer["response"]
            assert response.status_code == 200, response.text
            assert any("deadlock (attempt 1 of 5)" in r.getMessage() for r in caplog.records)
            with sessions() as session:
                outcomes = session.scalars(select(Action.id).where(
                    Action.source == "experiment")).all()
                assert len(outcomes) == 1
                assert session.scalars(select(Belief.version)
                                       .where(Belief.affordance_id == carry)).one() == version + 1
                assert check_store(session).ok


def test_retries_are_bounded_and_other_errors_are_not_retried(tmp_path):
    with fresh_database("postgresql", tmp_path) as (engine, _):
        sessions = sessionmaker(bind=engine)
        runs = []

        def aborted():
            # A real serialization failure: PostgreSQL raises it for this SQLSTATE.
            runs.append(1)
            session.execute(text("DO $$ BEGIN RAISE EXCEPTION 'conflict' "
                                 "USING ERRCODE = 'serialization_failure'; END $$"))

        with sessions() as session:
            with pytest.raises(OperationalError) as raised:
                retrying(session, aborted, attempts=3, pause=0.001)
            assert isinstance(raised.value.orig, psycopg.errors.SerializationFailure)
            assert len(runs) == 3
            session.rollback()

            runs.clear()

            def broken():
                runs.append(1)
                session.execute(text("SELECT * FROM no_such_table"))

            with pytest.raises(Exception):
                retrying(session, broken, attempts=3, pause=0.001)
            assert len(runs) == 1
