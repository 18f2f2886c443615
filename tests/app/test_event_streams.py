"""Event streams as a bounded resource (issue 38, part 1 and D2, D7), on a real server:
streams are capped per client and per process (429 / 503 with Retry-After) while
``/health`` answers; a closed stream frees its place; every stream gets each event once,
whether it reads what it missed or what arrives; a stream opened with a key ends once the
key is revoked. The feed's buffer for a reader that does not read is tested on its own."""

from __future__ import annotations

import json
import threading
import time
from contextlib import ExitStack

import httpx2 as httpx
import pytest

from app.event_feed import Subscriber
from tests.app.servers import admin_key, akg, servers
from tests.factories import assert_problem

pytestmark = pytest.mark.process


def _store(tmp_path) -> str:
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    return url


def _open(http: httpx.Client, stack: ExitStack, **headers) -> httpx.Response:
    return stack.enter_context(http.stream("GET", "/events", params={"after": 10**9},
                                           headers=headers))


def _until(check, timeout: float = 20.0):
    deadline = time.monotonic() + timeout
    while not (result := check()):
        assert time.monotonic() < deadline
        time.sleep(0.1)
    return result


def test_streams_are_capped_per_client_and_per_process_while_health_answers(tmp_path):
    url = _store(tmp_path)
    key = admin_key(url)
    env = {"AKG_MAX_EVENT_STREAMS": "5", "AKG_MAX_EVENT_STREAMS_PER_CLIENT": "3"}
    with servers(url, count=1, env=env) as [base], ExitStack() as stack, \
            httpx.Client(base_url=base, timeout=30) as http:
        anonymous = [_open(http, stack) for _ in range(3)]
        assert [r.status_code for r in anonymous] == [200] * 3
        refused = http.get("/events")
        assert_problem(refused, 429, "events")
        assert int(refused.headers["retry-after"]) > 0
        assert "AKG_MAX_EVENT_STREAMS_PER_CLIENT" in refused.json()["detail"]
        keyed = [_open(http, stack, Authorization=f"Bearer {key}") for _ in range(2)]
        assert [r.status_code for r in keyed] == [200] * 2
        full = http.get("/events", headers={"Authorization": f"Bearer {admin_key(url)}"})
        assert_problem(full, 503, "events")
        assert int(full.headers["retry-after"]) > 0
        assert http.get("/health").status_code == 200
        anonymous[0].close()  # its place is freed once the server sees it go
        _until(lambda: http.get("/events", params={"wait": 0.1}).status_code == 200)


def test_every_stream_gets_each_event_once_missed_or_live(tmp_path):
    url = _store(tmp_path)
    key = admin_key(url)
    auth = {"Authorization": f"Bearer {key}"}
    with servers(url, count=1) as [base], httpx.Client(base_url=base, timeout=30,
                                                       headers=auth) as http:
        assert http.post("/hypotheses/generate", json={}).status_code == 200
        seen: dict[str, list[int]] = {"from 0": [], "live": []}

        def read(name: str, params: dict) -> None:
            with httpx.Client(base_url=base, timeout=30, headers=auth) as mine, \
                    mine.stream("GET", "/events", params={**params, "wait": 3}) as response:
                for line in response.iter_lines():
                    if line.startswith("id:"):
                        seen[name].append(int(line[3:]))

        latest = _latest(http)
        readers = [threading.Thread(target=read, args=("from 0", {})),
                   threading.Thread(target=read, args=("live", {"after": latest}))]
        for reader in readers:
            reader.start()
        time.sleep(1.0)
        proposed = http.post("/experiments/select", json={"environment": "toy", "k": 3})
        assert proposed.status_code == 201
        for reader in readers:
            reader.join(timeout=30)
        every = _all_ids(http)
        assert seen["from 0"] == every
        assert seen["live"] == [i for i in every if i > latest] and len(seen["live"]) == 3


def _all_ids(http) -> list[int]:
    with http.stream("GET", "/events", params={"wait": 0.5}) as response:
        return [int(line[3:]) for line in response.iter_lines() if line.startswith("id:")]


def _latest(http) -> int:
    return max(_all_ids(http))


def test_a_stream_ends_when_its_key_is_revoked(tmp_path):
    """D7: a stream opened before its key was revoked kept delivering."""
    url = _store(tmp_path)
    made = akg("keys", "create", "watcher", "--scope", "read", "--json", url=url)
    secret = json.loads(made.stdout)["secret"]
    env = {"AKG_READ_ACCESS": "key", "AKG_KEY_CACHE_SECONDS": "1"}
    with servers(url, count=1, env=env) as [base], httpx.Client(base_url=base,
                                                                timeout=30) as http:
        ended = threading.Event()

        def watch() -> None:
            with http.stream("GET", "/events", headers={"Authorization": f"Bearer {secret}"}
                             ) as response:
                assert response.status_code == 200
                for _ in response.iter_lines():
                    pass
            ended.set()

        watcher = threading.Thread(target=watch, daemon=True)
        watcher.start()
        time.sleep(2.5)
        assert not ended.is_set()
        assert akg("keys", "revoke", "watcher", url=url).returncode == 0
        assert ended.wait(timeout=10), "the stream went on after its key was revoked"
        assert_problem(http.get("/events", headers={"Authorization": f"Bearer {secret}"}),
                       401, "Authorization")


def test_a_reader_that_does_not_read_keeps_a_bounded_buffer_then_resumes():
    subscriber = Subscriber("address:x", frozenset({"pool.changed"}), live_from=0, buffer=3)
    for i in range(1, 4):
        subscriber.offer((i, "pool.changed", {}, "t"))
    subscriber.offer((4, "experiment.proposed", {}, "t"))  # not its kind: not kept
    assert [row[0] for row in subscriber.pending] == [1, 2, 3] and not subscriber.overflowed
    subscriber.offer((5, "pool.changed", {}, "t"))
    assert subscriber.overflowed and not subscriber.pending  # its stream ends; it resumes
