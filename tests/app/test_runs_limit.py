"""At most ``max_active_runs`` runs are queued or running: each is a worker process."""

from __future__ import annotations

import pytest

from graph.models import Run
from tests.factories import assert_problem


def _start(client):
    return client.post("/runs", json={"environment": "toy", "max_experiments": 5})


@pytest.mark.dialect
def test_runs_beyond_the_limit_are_429_until_one_ends(client, app, session):
    assert app.state.settings.max_active_runs == 2  # the default
    first, second = (_start(client).json() for _ in range(2))
    assert [first["status"], second["status"]] == ["queued", "queued"]
    refused = _start(client)
    body = assert_problem(refused, 429, "runs")
    assert refused.headers["Retry-After"].isdigit()
    assert body["active"] == [first["id"], second["id"]]
    assert app.state.launched == [first["id"], second["id"]]  # no third worker started
    # A cancelled run frees its place.
    assert client.post(f"/runs/{first['id']}/cancel").json()["status"] == "cancelled"
    third = _start(client)
    assert third.status_code == 202, third.text
    # An interrupted run resumes only when there is a place for it.
    interrupted = session.get(Run, second["id"])
    interrupted.status = "interrupted"
    session.commit()
    fourth = _start(client).json()
    body = assert_problem(client.post(f"/runs/{second['id']}/resume"), 429, "runs")
    assert body["active"] == [third.json()["id"], fourth["id"]]
    assert client.post(f"/runs/{fourth['id']}/cancel").status_code == 200
    resumed = client.post(f"/runs/{second['id']}/resume")
    assert resumed.status_code == 202 and resumed.json()["status"] == "queued"
    assert app.state.launched == [first["id"], second["id"], third.json()["id"], fourth["id"],
                                  second["id"]]


def test_the_limit_is_a_setting(client, app, monkeypatch):
    monkeypatch.setattr(app.state.settings, "max_active_runs", 1)
    assert _start(client).status_code == 202
    assert_problem(_start(client), 429, "runs")


def test_max_active_runs_comes_from_the_environment(monkeypatch):
    from app.config import Settings

    monkeypatch.setenv("AKG_MAX_ACTIVE_RUNS", "5")
    assert Settings().max_active_runs == 5
    monkeypatch.delenv("AKG_MAX_ACTIVE_RUNS")
    assert Settings().max_active_runs == 2


@pytest.mark.process
@pytest.mark.dialect
def test_concurrent_starts_on_two_servers_admit_no_more_than_the_limit(database):
    """Runs are admitted one at a time (PostgreSQL: an advisory lock; SQLite: the write
    lock), so concurrent starts through two server processes cannot both take the last
    place."""
    from concurrent.futures import ThreadPoolExecutor

    import httpx2 as httpx

    from tests.app.servers import child_url, headers_for, servers

    with servers(child_url(database), count=2) as bases:
        with httpx.Client(base_url=bases[0], timeout=60, headers=headers_for(bases[0])) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200

        def start(i: int) -> int:
            with httpx.Client(base_url=bases[i % 2], timeout=60, headers=headers_for(bases[i % 2])) as http:
                return http.post("/runs", json={"environment": "toy", "max_experiments": 1,
                                                "pace_seconds": 2}).status_code

        with ThreadPoolExecutor(8) as pool:
            codes = list(pool.map(start, range(8)))
    assert sorted(codes) == [202, 202] + [429] * 6, codes
