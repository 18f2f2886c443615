"""Resource limits as settings (issue 16, point 2 and test 7): bodies, batches, pages,
prediction sizes, runs per key, and the per-key rate limit; a flooding key gets 429 while
another robot's typical latency stays as it was."""

from __future__ import annotations

import multiprocessing
import statistics
import time

import httpx2 as httpx
import pytest

from app.auth import RateLimiter
from app.services.keys import create_key
from tests.app.servers import admin_key, servers
from tests.factories import RED_CUBE, assert_problem


def _limited(app, **limits) -> None:
    app.state.settings = app.state.settings.model_copy(update=limits)


def test_the_body_limit_is_a_setting_for_declared_and_chunked_bodies(app, client):
    _limited(app, max_body_bytes=2048)
    body = b'{"name": "' + b"x" * 4096 + b'"}'
    refused = assert_problem(client.post("/environments", content=body,
                                         headers={"content-type": "application/json"}),
                             413, field="body")
    assert "2048" in refused["detail"]

    def chunks():
        for _ in range(8):
            yield b"x" * 512

    assert_problem(client.post("/environments", content=chunks(),
                               headers={"content-type": "application/json"}), 413, field="body")
    assert client.post("/environments", json={"name": "small"}).status_code == 201


def test_batches_pages_and_predictions_are_bounded_by_settings(app, client):
    _limited(app, max_batch_items=2, max_page_size=10)
    before = client.get("/objects", params={"environment": "toy", "limit": 10}).json()["total"]
    toy = client.get("/environments", params={"name": "toy"}).json()["items"][0]["id"]
    items = [{"name": f"limit-{i}", "environment_id": toy, "properties": RED_CUBE}
             for i in range(3)]
    body = assert_problem(client.post("/objects/bulk", json={"items": items}), 422,
                          field="items")
    assert "AKG_MAX_BATCH_ITEMS" in body["detail"]
    assert client.get("/objects", params={"environment": "toy", "limit": 10}).json()["total"] == before
    demos = [{"affordance": "carry", "tool": "Red Cube", "environment": "toy",
              "actor": "human-teleop", "external_id": f"limit-demo-{i}"} for i in range(3)]
    assert_problem(client.post("/demonstrations", json={"items": demos}), 422, field="items")
    assert_problem(client.get("/objects", params={"limit": 11}), 422, field="limit")
    assert client.get("/objects", params={"limit": 10}).status_code == 200
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    adhoc = [{"name": f"new {i}", "properties": RED_CUBE} for i in range(3)]
    assert_problem(client.post("/predictions", json={"objects": adhoc, "affordances": ["carry"]}),
                   422, field="objects")
    assert client.post("/predictions", json={"objects": adhoc[:2],
                                             "affordances": ["carry"]}).status_code == 200
    # the work of ranking pairs: 15 toy objects make 210 ordered pairs
    client.post("/hypotheses/generate", json={"affordances": ["stack"]})
    _limited(app, max_ranked_pairs=200)
    assert_problem(client.post("/predictions", json={"environment": "toy",
                                                     "affordances": ["stack"]}),
                   422, field="environment")
    _limited(app, max_ranked_pairs=210)
    assert client.post("/predictions", json={"environment": "toy",
                                             "affordances": ["stack"]}).status_code == 200


def test_runs_per_key(app, client, session):
    _limited(app, max_runs_per_key=1, max_active_runs=5)
    client.post("/hypotheses/generate", json={})
    first = client.post("/runs", json={"environment": "toy", "max_experiments": 2})
    assert first.status_code == 202, first.text
    refused = assert_problem(client.post("/runs", json={"environment": "toy"}), 429,
                             field="runs")
    assert refused["active"] == [first.json()["id"]]
    assert "AKG_MAX_RUNS_PER_KEY" in refused["detail"] and refused and \
        int(client.post("/runs", json={"environment": "toy"}).headers["retry-after"]) > 0
    other = create_key(session=session, name="second-writer", scopes=["write"]).secret
    assert client.post("/runs", json={"environment": "toy"},
                       headers={"Authorization": f"Bearer {other}"}).status_code == 202


@pytest.mark.dialect
def test_a_greedy_robot_cannot_lease_every_experiment_away_from_another(app, client):
    """Issue 38, part 4: one robot key leased every open experiment for 24 h and the other
    robots got 204. An actor holds at most AKG_MAX_CLAIMS_PER_ACTOR experiments at once,
    each for at most AKG_MAX_LEASE_SECONDS; past either, its claim is refused and
    nothing is claimed, while another robot still gets work."""
    _limited(app, max_claims_per_actor=2, max_lease_seconds=600)
    client.post("/hypotheses/generate", json={})
    proposed = client.post("/experiments/select", json={"environment": "toy", "k": 6}).json()
    assert len(proposed) == 6
    assert client.post("/actors", json={"name": "pr2-b", "kind": "robot"}).status_code == 201
    greedy = [client.post("/experiments/next", json={"actor": "pr2", "ttl_seconds": 600})
              for _ in range(2)]
    assert [r.status_code for r in greedy] == [200, 200]
    held = sorted(r.json()["id"] for r in greedy)
    refused = assert_problem(client.post("/experiments/next", json={
        "actor": "pr2", "ttl_seconds": 600}), 429, field="actor")
    assert sorted(refused["held"]) == held and "AKG_MAX_CLAIMS_PER_ACTOR" in refused["detail"]
    wait = client.post("/experiments/next", json={"actor": "pr2", "ttl_seconds": 600})
    assert 1 <= int(wait.headers["retry-after"]) <= 600
    still_open = next(e["id"] for e in proposed if e["id"] not in held)
    assert_problem(client.post(f"/experiments/{still_open}/claim", json={"actor": "pr2"}),
                   429, field="actor")
    assert_problem(client.post("/experiments/next", json={"actor": "pr2-b",
                                                           "ttl_seconds": 601}),
                   422, field="ttl_seconds")
    listed = client.get("/experiments", params={"status": "claimed", "limit": 100}).json()
    assert sorted(e["id"] for e in listed["items"]) == held  # the refusals claimed nothing
    other = client.post("/experiments/next", json={"actor": "pr2-b", "ttl_seconds": 600})
    assert other.status_code == 200, other.text
    # an outcome frees a place
    assert client.post(f"/experiments/{held[0]}/outcome",
                       json={"actor": "pr2", "success": True}).status_code == 200
    assert client.post("/experiments/next", json={"actor": "pr2"}).status_code == 200


def test_the_rate_limit_counts_per_key_and_per_address(app, client, anonymous, session):
    app.state.rate_limiter = RateLimiter("5/minute")
    for _ in range(5):
        assert client.get("/environments").status_code == 200
    refused = assert_problem(client.get("/environments"), 429, field="Authorization")
    assert 1 <= int(client.get("/environments").headers["retry-after"]) <= 60
    assert "5 per 1 minute" in refused["detail"]
    other = create_key(session=session, name="quiet-robot", scopes=["read"]).secret
    assert client.get("/environments",
                      headers={"Authorization": f"Bearer {other}"}).status_code == 200
    # without a key, the client's address is what is counted; /health is never limited
    for _ in range(5):
        assert anonymous.get("/environments").status_code == 200
    assert_problem(anonymous.get("/environments"), 429)
    assert anonymous.get("/health").status_code == 200


def test_a_bad_rate_is_refused_at_start():
    from pydantic import ValidationError

    from app.config import Settings

    with pytest.raises(ValidationError, match="rate_limit"):
        Settings(rate_limit="lots")
    assert Settings(rate_limit="").rate_limit == ""


def _flood(base: str, secret: str, seconds: float, counts) -> None:
    """A client that sends as fast as it can for ``seconds`` (a process of its own)."""
    codes: dict[int, int] = {}
    deadline = time.monotonic() + seconds
    with httpx.Client(base_url=base, timeout=30,
                      headers={"Authorization": f"Bearer {secret}"}) as http:
        while time.monotonic() < deadline:
            code = http.get("/experiments", params={"limit": 5}).status_code
            codes[code] = codes.get(code, 0) + 1
    counts.update(codes)


def _latencies(base: str, secret: str, n: int) -> list[float]:
    """A robot's polling: ``n`` requests, 20 a second; milliseconds each."""
    out = []
    with httpx.Client(base_url=base, timeout=30,
                      headers={"Authorization": f"Bearer {secret}"}) as http:
        for _ in range(n):
            started = time.perf_counter()
            assert http.get("/experiments", params={"limit": 5}).status_code == 200
            out.append((time.perf_counter() - started) * 1000)
            time.sleep(0.05)
    return out


def _p99(values: list[float]) -> float:
    return statistics.quantiles(values, n=100)[98]


@pytest.mark.process
@pytest.mark.slow
def test_a_flooding_key_gets_429_while_another_robots_latency_holds(tmp_path, capsys):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    from tests.app.servers import akg

    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    robot, flooder = admin_key(url), admin_key(url)
    # 20 a second for each key: the robot polls at about 17 (20 a second, less its
    # requests' time); the flooder, in a loop, is held 100 ms at each 429
    # (AKG_RATE_LIMIT_DELAY_MS) and refused before routing once it is known to be over.
    with servers(url, count=1, env={"AKG_RATE_LIMIT": "20/second"}) as [base]:
        _latencies(base, robot, 20)                                  # warm up
        quiet = _latencies(base, robot, 200)
        with multiprocessing.Manager() as manager:
            counts = manager.dict()
            flood = multiprocessing.get_context("spawn").Process(
                target=_flood, args=(base, flooder, 14.0, counts))
            flood.start()
            time.sleep(1.0)
            loud = _latencies(base, robot, 200)
            flood.join(timeout=60)
            codes = dict(counts)
        refused = httpx.get(f"{base}/experiments",
                            headers={"Authorization": f"Bearer {flooder}"})
    with capsys.disabled():
        print(f"\nflooding key: {codes} in 14 s; robot p99 quiet {_p99(quiet):.1f} ms, "
              f"during the flood {_p99(loud):.1f} ms (median {statistics.median(quiet):.1f} "
              f"→ {statistics.median(loud):.1f} ms)")
    assert codes.get(429, 0) > 0 and codes.get(200, 0) > 0
    assert codes.get(200, 0) <= 20 * 15                              # the limit held
    assert refused.status_code in (200, 429)
    # The robot's typical request, not its slowest two of 200: on a 2-core machine one
    # scheduling hiccup sets the p99 (CI once saw 42 -> 113 ms from two such requests),
    # while a flood that reached the routes would queue every robot request behind it.
    # The p99 figures are printed above for the record.
    assert statistics.median(loud) <= 2 * statistics.median(quiet)


@pytest.mark.process
def test_a_client_cannot_pick_the_address_its_rate_limit_counts(tmp_path):
    """Issue 38, D5: the per-address limit trusted X-Forwarded-For from anyone (uvicorn
    trusts it from 127.0.0.1 by default), so a new value each time was never limited.
    Forwarding headers now count only from the proxies AKG_FORWARDED_ALLOW_IPS lists."""
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    from tests.app.servers import akg

    assert akg("migrate", url=url).returncode == 0

    def spoofed(base: str) -> list[int]:
        with httpx.Client(base_url=base, timeout=30) as http:
            return [http.get("/environments",
                             headers={"X-Forwarded-For": f"10.9.{i // 250}.{i % 250 + 1}"}
                             ).status_code for i in range(12)]

    with servers(url, count=1, env={"AKG_RATE_LIMIT": "5/minute",
                                    "AKG_RATE_LIMIT_DELAY_MS": "0"}) as [base]:
        codes = spoofed(base)
    assert codes[:5] == [200] * 5 and set(codes[5:]) == {429}, codes
    # from a listed proxy (here the test itself, on 127.0.0.1), each client counts apart
    with servers(url, count=1, env={"AKG_RATE_LIMIT": "5/minute",
                                    "AKG_FORWARDED_ALLOW_IPS": "127.0.0.1"}) as [base]:
        assert set(spoofed(base)) == {200}
