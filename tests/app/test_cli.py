"""The ``akg`` console script, run as a real process: migrate, load-data (twice), serve."""

from __future__ import annotations

import httpx2 as httpx
import pytest

from tests.app.servers import akg, child_url, servers
from tests.backends import BACKENDS, fresh_database
from tests.factories import migration_head

pytestmark = pytest.mark.process


@pytest.mark.parametrize("backend", BACKENDS)
def test_migrate_then_load_data_twice(backend, tmp_path):
    with fresh_database(backend, tmp_path) as (engine, _):
        url = child_url(engine)
        migrated = akg("migrate", url=url)
        assert migrated.returncode == 0, migrated.stderr
        assert f"revision {migration_head()}" in migrated.stdout
        first = akg("load-data", url=url)
        assert first.returncode == 0, first.stderr
        assert "objects" in first.stdout and "created  53" in first.stdout
        second = akg("load-data", url=url)
        assert second.returncode == 0, second.stderr
        lines = [line.split() for line in second.stdout.splitlines() if "created" in line]
        assert lines and all(line[line.index("created") + 1] == "0" for line in lines)


def test_load_data_reports_a_bad_data_dir(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    result = akg("load-data", "--data-dir", str(tmp_path / "nowhere"), url=url)
    assert result.returncode == 1
    assert "property_schema.json: missing" in result.stderr


def test_serve_answers_over_http(tmp_path):
    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=1) as [base]:
        assert httpx.get(f"{base}/ready").json()["status"] == "ready"
        toy = httpx.get(f"{base}/objects", params={"environment": "toy"}).json()
        assert toy["total"] == 15
        missing = httpx.get(f"{base}/objects/424242")
        assert missing.status_code == 404
        assert missing.headers["content-type"].startswith("application/problem+json")


@pytest.mark.slow
def test_http_commands_drive_the_loop(tmp_path):
    """demonstrate, generate, select, claim, outcome, predict and run, over HTTP."""
    import json as _json

    from tests.app.test_runs import toy_labels

    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    # The laptop's way (make run): `akg keys local` keeps an admin key in a file, which
    # the HTTP commands read when AKG_API_KEY is not set.
    keyfile = {"AKG_LOCAL_KEY_FILE": str(tmp_path / "local-admin.key")}
    made = akg("keys", "local", url=url, env=keyfile)
    assert made.returncode == 0 and "created" in made.stderr, made.stderr
    secret = made.stdout.strip()
    assert (tmp_path / "local-admin.key").stat().st_mode & 0o777 == 0o600
    again = akg("keys", "local", url=url, env=keyfile)
    assert again.stdout.strip() == secret and "using" in again.stderr
    headers = {"Authorization": f"Bearer {secret}"}
    with servers(url, count=1) as [base]:
        def cli(*args):
            result = akg(*args, "--url", base, url=url, env=keyfile)
            assert result.returncode == 0, result.stdout + result.stderr
            return result.stdout

        anonymous = akg("demonstrate", "--affordance", "carry", "--tool", "Red Cube",
                        "--environment", "toy", "--url", base, url=url)
        assert anonymous.returncode == 1 and "error 401" in anonymous.stdout

        assert "Red Cube" in cli("demonstrate", "--affordance", "carry", "--tool", "Red Cube",
                                 "--environment", "toy")
        pools = _json.loads(cli("generate", "--json"))["pools"]
        assert {p["affordance"] for p in pools} == {"carry", "place", "stack", "insert"}
        assert "consistent" in cli("generate", "--affordance", "carry")
        [proposed] = _json.loads(cli("select", "--environment", "toy", "--json"))
        claimed = _json.loads(cli("claim", "--actor", "pr2", "--json"))
        assert claimed["id"] == proposed["id"] and claimed["claimed_by"] == "pr2"
        first = cli("outcome", str(claimed["id"]), "--failure", "--key", "cli-1", "--json")
        assert cli("outcome", str(claimed["id"]), "--failure", "--key", "cli-1", "--json") == first
        table = cli("predict", "--environment", "breakfast", "--affordance", "carry")
        assert "Cereal Box" in table and "certainty" in table
        refused = akg("outcome", str(claimed["id"]), "--success", "--url", base, url=url,
                      env=keyfile)
        assert refused.returncode == 1 and "error 409" in refused.stdout
        httpx.put(f"{base}/ground-truth", headers=headers, json={"environment": "toy",
                                                "labels": toy_labels(httpx.Client(base_url=base))})
        final = _json.loads(cli("run", "--environment", "toy", "--max-experiments", "60",
                                "--json"))
        assert final["status"] == "done" and final["experiments_done"] > 0
        # the run's carry attempts succeed for some objects and not others
        printed = cli("equivalences", "--affordance", "carry", "--environment", "toy",
                      "--theta", "0.5")
        assert "P(effect) per configuration" in printed and "network" in printed
        assert "pr2" in printed and "equivalent pairs" in printed
        printed = cli("plan", "--environment", "breakfast", "--trust", "0.2")
        assert "steps" in printed and "left out" in printed and "/pddl" in printed
        assert "Honey Wheat" in printed and "cannot carry" in printed
        strict = akg("plan", "--environment", "breakfast", "--planner", "pyperplan", "--slots",
                     "0", "--strict", "--url", base, url=url, env=keyfile)
        assert strict.returncode == 1 and "unsolvable" in strict.stdout
        # One object, one slot: the plan worker process runs it on the simulated PR2.
        names = [o["name"] for o in httpx.get(f"{base}/objects", params={
            "environment": "breakfast", "limit": 100}).json()["items"] if o["name"] != "Tray"]
        one = httpx.post(f"{base}/plans", timeout=60, headers=headers, json={
            "environment": "breakfast", "trust": 0.99, "overrides": [
                {"affordance": a, "tool": n, "certainty": 1.0 if n == "Butter" else 0.0}
                for n in names for a in ("carry", "place")]}).json()
        assert [s["action"] for s in one["steps"]] == ["pick", "carry", "place"]
        executed = akg("execute", str(one["id"]), "--url", base, url=url, env=keyfile)
        assert "steps" in executed.stdout and "Butter" in executed.stdout, executed.stdout
        followed = httpx.get(f"{base}/plans/{one['id']}").json()
        assert followed["execution_status"] in ("done", "failed")
        assert executed.returncode == (0 if followed["execution_status"] == "done" else 1)
        assert len(followed["trace"]["steps"]) >= 1


def test_equivalence_trials_are_stored_once_and_answer_the_operator(tmp_path):
    """The simulator's trials become actions through the API; a rerun stores nothing."""
    import json as _json

    from tests.app.servers import headers_for

    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=1) as [base]:
        key = headers_for(base)["Authorization"].removeprefix("Bearer ")

        def cli(*args):
            result = akg(*args, "--url", base, url=url, key=key, timeout=300)
            assert result.returncode == 0, result.stdout + result.stderr
            return result.stdout

        first = _json.loads(cli("equivalence-trials", "push_pull", "--trials", "2", "--json"))
        assert first == {"experiment": "push_pull", "environment": "equivalence",
                         "trials": 4, "stored": 4}
        again = _json.loads(cli("equivalence-trials", "push_pull", "--trials", "2", "--json"))
        assert again["stored"] == 0
        actions = httpx.get(f"{base}/actions", params={"limit": 100}).json()["items"]
        stored = [a for a in actions if a["environment"] == "equivalence"]
        assert {a["affordance"] for a in stored} == {"push", "pull"}
        assert all("final_x" in a["effects"] and "object_x_start" in a["effects"]
                   for a in stored)
        printed = cli("equivalences", "--environment", "equivalence", "--variable",
                      "final_x", "--lower", "0.68", "--upper", "0.76", "--theta", "0.5")
        assert "P(effect) per configuration" in printed and "push" in printed


def test_grasp_trials_are_stored_once_and_feed_the_grasp_density(tmp_path):
    """Grasps from sampled approaches become ``grasp`` actions through the API (not carry
    evidence); a rerun stores nothing; the object's grasp density counts the carried."""
    import json as _json

    from tests.app.servers import headers_for

    url = f"sqlite:///{tmp_path / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=1) as [base]:
        key = headers_for(base)["Authorization"].removeprefix("Bearer ")

        def cli(*args):
            result = akg(*args, "--url", base, url=url, key=key, timeout=300)
            assert result.returncode == 0, result.stdout + result.stderr
            return result.stdout

        first = _json.loads(cli("grasp-trials", "breakfast", "--trials", "3", "--object",
                                "Butter", "--json"))
        assert first["objects"] == 1 and first["trials"] == 3 and first["stored"] == 3
        again = _json.loads(cli("grasp-trials", "breakfast", "--trials", "3", "--object",
                                "Butter", "--json"))
        assert again["stored"] == 0
        actions = httpx.get(f"{base}/actions", params={"limit": 100, "source": "experiment"}
                            ).json()["items"]
        grasps = [a for a in actions if a["affordance"] == "grasp"]
        assert len(grasps) == 3
        # The approach is said exactly when the grasp came along the drawn one.
        assert all((a["effects"]["approach"] is not None) == a["effects"]["steered"]
                   for a in grasps)
        assert all(len(a["effects"]["approach"]) == 3 for a in grasps
                   if a["effects"]["steered"])
        assert not [a for a in actions if a["affordance"] == "carry"]
        butter = httpx.get(f"{base}/objects", params={"environment": "breakfast",
                                                      "name": "Butter"}).json()["items"][0]
        density = httpx.get(f"{base}/objects/{butter['id']}/grasp-density").json()
        assert density["grasps"] == sum(a["success"] and a["effects"]["steered"]
                                        for a in grasps)
        missing = akg("grasp-trials", "breakfast", "--object", "Unicorn", "--url", base,
                      url=url, key=key)
        assert missing.returncode == 2 and "Unicorn" in missing.stdout + missing.stderr
