"""The query workers on their own: a query that outlives its timeout is killed with its
worker, a worker killed mid-query answers that query only, every worker busy answers
QueryBusy, nothing set on a connection reaches the next query, and a worker cannot
write files or see the service's settings. Requests go to the pool directly, as if the
guards had let them through (the guards are tested in test_cypher_guards.py)."""

from __future__ import annotations

import os
import signal
import threading
import time

import ladybug
import pytest

from graph.cypher.pool import KILL_GRACE_MS, Limits, QueryPool
from graph.errors import QueryBusy, QueryFailed, QueryTimeout

#: Work inside one expression, which the engine's own timeout interrupts only seconds late
#: (about 3.5 s of a 100 ms timeout), in little memory.
SLOW = "RETURN list_sum(list_transform(range(1, 1000000), x -> list_sum(range(x, x + 1000))))"
#: Work the engine's timeout does stop (between batches of rows).
LONG = "UNWIND range(1, 1000000) AS i UNWIND range(1, 1000000) AS j RETURN count(*)"


@pytest.fixture(scope="module")
def snapshot(tmp_path_factory) -> str:
    path = str(tmp_path_factory.mktemp("pool") / "db.lbug")
    database = ladybug.Database(path)
    conn = ladybug.Connection(database)
    conn.execute("CREATE NODE TABLE Object(id INT64, name STRING, PRIMARY KEY(id))")
    conn.execute("CREATE (:Object {id: 1, name: 'mug'})")
    conn.close()
    database.close()
    return path


@pytest.fixture(scope="module")
def pool():
    pool = QueryPool(2, Limits(memory_bytes=1 << 30))
    yield pool
    pool.close()


def _ask(pool, snapshot, query, timeout_ms=2000):
    return pool.run({"path": snapshot, "query": query, "parameters": {}, "limit": 100,
                     "timeout_ms": timeout_ms, "certainty": []}, timeout_ms=timeout_ms)


def test_a_query_past_its_timeout_is_killed_and_the_next_one_answers(pool, snapshot):
    assert _ask(pool, snapshot, "MATCH (o:Object) RETURN o.name")[:3] == (
        "ok", ["o.name"], [["mug"]])
    before, replaced = set(pool.pids()), pool.replaced
    started = time.monotonic()
    with pytest.raises(QueryTimeout) as caught:
        _ask(pool, snapshot, SLOW, timeout_ms=300)
    took = (time.monotonic() - started) * 1000
    assert 300 <= caught.value.extra["elapsed_ms"] <= took
    assert took < 300 + KILL_GRACE_MS + 500
    assert pool.replaced == replaced + 1
    assert _ask(pool, snapshot, "MATCH (o:Object) RETURN count(o)")[2] == [[1]]
    assert set(pool.pids()) != before   # the killed worker's place has a new one


def test_a_worker_killed_mid_query_fails_that_query_only(pool, snapshot):
    outcome: dict = {}

    def slow() -> None:
        try:
            outcome["reply"] = _ask(pool, snapshot, SLOW, timeout_ms=20_000)
        except QueryFailed as error:
            outcome["error"] = error

    other = _ask(pool, snapshot, "RETURN 1")   # both workers started
    assert other[0] == "ok"
    thread = threading.Thread(target=slow)
    thread.start()
    deadline = time.monotonic() + 10
    while not pool._busy and time.monotonic() < deadline:
        time.sleep(0.01)
    [busy] = [w.process.pid for w in pool._busy]
    time.sleep(0.2)
    os.kill(busy, signal.SIGKILL)
    # Meanwhile the other worker answers, before and after the kill.
    others = [_ask(pool, snapshot, "MATCH (o:Object) RETURN count(o)")[2] for _ in range(5)]
    thread.join(timeout=30)
    assert others == [[[1]]] * 5
    assert "SIGKILL" in outcome["error"].detail
    assert _ask(pool, snapshot, "MATCH (o:Object) RETURN o.name")[2] == [["mug"]]
    assert busy not in pool.pids()


def test_with_every_worker_busy_a_query_waits_its_timeout_then_answers_busy(snapshot):
    pool = QueryPool(1)
    try:
        replies: list = []

        def long() -> None:
            try:
                replies.append(_ask(pool, snapshot, LONG, timeout_ms=3000))
            except QueryTimeout as error:   # the kill came before the engine stopped
                replies.append(("engine", "interrupted", error))
        thread = threading.Thread(target=long)
        thread.start()
        time.sleep(0.5)
        started = time.monotonic()
        with pytest.raises(QueryBusy) as caught:
            _ask(pool, snapshot, "RETURN 1", timeout_ms=200)
        assert time.monotonic() - started < 1.5
        assert caught.value.extra["retry_after"] == 1
        thread.join()
        assert replies[0][0] == "engine" and "interrupted" in replies[0][1].lower()
        assert _ask(pool, snapshot, "RETURN 1")[0] == "ok"
    finally:
        pool.close()


def test_nothing_set_on_a_connection_reaches_the_next_query(pool, snapshot):
    for _ in range(3):   # on either worker
        assert _ask(pool, snapshot, "CALL threads=7")[0] == "ok"
        assert _ask(pool, snapshot, "CALL timeout=0")[0] == "ok"
    for _ in range(4):
        threads = _ask(pool, snapshot, "CALL current_setting('threads') RETURN *")[2]
        assert threads == [["1"]]
        depth = _ask(pool, snapshot,
                     "CALL current_setting('var_length_extend_max_depth') RETURN *")[2]
        assert depth == [["10"]]


def test_a_worker_writes_no_file_and_holds_no_setting_of_the_service(pool, snapshot,
                                                                     tmp_path):
    target = tmp_path / "stolen.csv"
    reply = _ask(pool, snapshot, f"COPY (MATCH (o:Object) RETURN o.name) TO '{target}'")
    assert reply[0] == "engine" and "too large" in reply[1].lower(), reply
    assert not target.exists() or target.stat().st_size == 0
    home = _ask(pool, snapshot, "CALL current_setting('home_directory') RETURN *")[2][0][0]
    assert "akg-query-worker-" in home and os.listdir(home) == []


def test_a_query_beyond_the_workers_memory_or_cpu_ends_there(snapshot):
    """RLIMIT_AS: the engine's allocation fails and the query answers "memory" (the worker
    is replaced, its heap may be fragmented); RLIMIT_CPU: the worker is ended by SIGXCPU
    and the query answers QueryFailed saying so. The next query answers either way."""
    pool = QueryPool(1, Limits(memory_bytes=1 << 30, cpu_seconds=1))
    try:
        big = _ask(pool, snapshot, "RETURN size(list_transform(range(1, 2000), "
                   "x -> range(1, 1000000)))", timeout_ms=20_000)
        assert big[0] == "memory" and "1024 MB" in big[1]
        assert pool.replaced == 1
        # Ten times SLOW: the budget is 1 s past the CPU the worker used, rounded up, so
        # up to 2 s; SLOW alone took close to that and sometimes answered.
        with pytest.raises(QueryFailed) as caught:
            _ask(pool, snapshot, SLOW.replace("range(1, 1000000)", "range(1, 10000000)"),
                 timeout_ms=20_000)
        assert "CPU seconds" in caught.value.detail
        assert _ask(pool, snapshot, "MATCH (o:Object) RETURN count(o)")[2] == [[1]]
    finally:
        pool.close()
