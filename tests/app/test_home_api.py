"""The root sends people to the dashboard; the dashboard's files are served from the
package (no CDN), and the lists and reports it reads are public REST endpoints."""

from __future__ import annotations

import re

from tests.factories import assert_problem


def test_root_redirects_to_the_dashboard(client):
    response = client.get("/", follow_redirects=False)
    assert response.status_code == 307
    assert response.headers["location"] == "/dashboard/"
    page = client.get("/")
    assert page.status_code == 200 and "<title>akg dashboard</title>" in page.text
    assert "/" not in client.get("/openapi.json").json()["paths"]


def test_the_dashboard_loads_nothing_from_another_host(client):
    html = client.get("/dashboard/").text
    sources = re.findall(r'(?:src|href)="([^"]+)"', html)
    assert sources and all(not re.match(r"^(https?:)?//", s) for s in sources), sources
    for asset in ("app.js", "style.css"):
        body = client.get(f"/dashboard/{asset}")
        assert body.status_code == 200
        assert not re.search(r"https?://(?!www\.w3\.org/2000/svg)", body.text), asset


def test_runs_experiments_and_plans_are_listed_newest_first(client):
    client.post("/hypotheses/generate", json={"affordances": ["carry"]})
    made = client.post("/experiments/select", json={"environment": "toy", "k": 3}).json()
    page = client.get("/experiments", params={"limit": 2}).json()
    assert page["total"] == 3 and [e["id"] for e in page["items"]] == [
        made[2]["id"], made[1]["id"]]
    assert client.get("/experiments", params={"status": "done"}).json()["total"] == 0
    assert client.get("/experiments", params={"environment": "breakfast"}).json()["total"] == 0
    assert client.get("/runs").json() == {"items": [], "total": 0, "limit": 50, "offset": 0}
    assert client.get("/plans").json()["total"] == 0
    assert_problem(client.get("/experiments", params={"status": "lost"}), 422, "status")
    assert_problem(client.get("/experiments", params={"environment": "mars"}), 404,
                   "environment")
    assert_problem(client.get("/runs", params={"limit": 0}), 422, "limit")


def test_reports_are_listed_and_only_their_files_served(client, tmp_path):
    client.app.state.settings = client.app.state.settings.model_copy(
        update={"reports_dir": tmp_path})
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "report.md").write_text("# akg evaluation: study\n\nfigures\n")
    (tmp_path / "study" / "fig8_accuracy.png").write_bytes(b"\x89PNG\r\n")
    (tmp_path / "study" / "notes.txt").write_text("not served")
    (tmp_path / "empty").mkdir()
    [report] = client.get("/reports").json()
    assert report["name"] == "study" and report["title"] == "akg evaluation: study"
    assert report["files"] == ["fig8_accuracy.png", "report.md"]
    assert report["figures"] == ["fig8_accuracy.png"]
    md = client.get("/reports/study/report.md")
    assert md.status_code == 200 and md.headers["content-type"].startswith("text/markdown")
    assert client.get("/reports/study/fig8_accuracy.png").headers["content-type"] == "image/png"
    assert_problem(client.get("/reports/study/notes.txt"), 404, "file")
    assert_problem(client.get("/reports/empty/report.md"), 404, "name")
    assert client.get("/reports/study/..%2F..%2Fpyproject.toml").status_code == 404
