"""SQLite's writers queue in turn within a process (issue 38, part 6): the queue is given
back on commit, on rollback, on a connection returned with its transaction open and when
BEGIN itself fails; the time in the queue comes out of the busy timeout, so a write still
ends with "database is locked" (503 contention) once that has run out. Figures:
``bench/sqlite_writers.py``."""

from __future__ import annotations

import sqlite3
import threading

import pytest
from sqlalchemy import text
from sqlalchemy.exc import OperationalError

import graph.db
from graph.db import busy, make_engine, make_sessionmaker, writers_queue


@pytest.fixture
def store(tmp_path):
    engine = make_engine(f"sqlite:///{tmp_path / 'w.db'}")
    with make_sessionmaker(engine, immediate=True)() as s:
        s.execute(text("CREATE TABLE t (a INTEGER)"))
        s.commit()
    yield engine
    engine.dispose()


def test_every_way_a_write_ends_gives_its_place_back(store):
    engine = store
    writes = make_sessionmaker(engine, immediate=True)
    queue = writers_queue(engine)
    with writes() as s:
        s.execute(text("INSERT INTO t VALUES (1)"))
        assert queue.locked()
        s.commit()
    assert not queue.locked()
    with writes() as s:  # closed without a commit: rolled back
        s.execute(text("INSERT INTO t VALUES (2)"))
    assert not queue.locked()
    with writes() as s:
        s.execute(text("INSERT INTO t VALUES (3)"))
        s.rollback()
    assert not queue.locked()
    reads = make_sessionmaker(engine)
    with reads() as s:  # a read does not queue
        s.execute(text("SELECT count(*) FROM t"))
        assert not queue.locked()

    def writer(i: int) -> None:
        for _ in range(25):
            with writes() as s:
                s.execute(text("INSERT INTO t VALUES (:a)"), {"a": i})
                s.commit()

    threads = [threading.Thread(target=writer, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    with reads() as s:
        assert s.execute(text("SELECT count(*) FROM t")).scalar() == 1 + 200
    assert not queue.locked()


def test_a_write_behind_another_process_still_ends_at_the_busy_timeout(store, tmp_path,
                                                                        monkeypatch):
    engine = store
    monkeypatch.setattr(graph.db, "SQLITE_BUSY_TIMEOUT_MS", 200)
    other = sqlite3.connect(tmp_path / "w.db", isolation_level=None)
    try:
        other.execute("BEGIN IMMEDIATE")  # another process holds the write lock
        with make_sessionmaker(engine, immediate=True)() as s:
            with pytest.raises(OperationalError) as caught:
                s.execute(text("INSERT INTO t VALUES (1)"))
        assert busy(caught.value)
        assert not writers_queue(engine).locked()
        other.execute("ROLLBACK")
        with make_sessionmaker(engine, immediate=True)() as s:
            s.execute(text("INSERT INTO t VALUES (1)"))
            s.commit()
    finally:
        other.close()
