"""The dashboard in a real browser: Playwright driving Debian's Chromium (``make test``
installs it; Playwright's own browser download does not work here) against a real
``akg serve`` on a fresh SQLite database with the bundled data. Every view loads with
data and without console errors, at 1280x800 and at a phone's width; a Cypher query fills
the table; a learning run started from the page moves its progress bar and the pool chart;
a prediction cell shows its explanation; the plan view shows the tray task's steps.
Screenshots of each view go to ``test-artifacts/dashboard/`` (not committed)."""

from __future__ import annotations

import os
import shutil
from contextlib import contextmanager
from pathlib import Path

import httpx2 as httpx
import pytest
from sqlalchemy.orm import sessionmaker

from app.migrate import upgrade
from app.services.bundled_data import load_bundled_data
from graph.db import make_engine
from tests.app.servers import headers_for, servers
from tests.conftest import DATA_DIR

CHROMIUM = os.environ.get("AKG_CHROMIUM") or shutil.which("chromium")
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts" / "dashboard"
VIEWS = ["overview", "explorer", "learning", "experiments", "predictions", "plans",
         "networks", "placement", "cypher", "reports"]

if CHROMIUM is None:
    if os.environ.get("AKG_TEST_BROWSER_REQUIRED"):
        raise RuntimeError("AKG_TEST_BROWSER_REQUIRED is set but no chromium was found "
                           "(make test installs Debian's chromium; or set AKG_CHROMIUM)")
    pytest.skip("no chromium (make test installs Debian's package)", allow_module_level=True)

from playwright.sync_api import expect, sync_playwright  # noqa: E402

pytestmark = [pytest.mark.browser, pytest.mark.process, pytest.mark.xdist_group("dashboard")]


@contextmanager
def _served(tmp_path_factory, name: str, env: dict[str, str] | None = None):
    """A real server on a fresh SQLite store with the bundled data; its base URL."""
    path = tmp_path_factory.mktemp(name) / "akg.db"
    engine = make_engine(f"sqlite:///{path}")
    upgrade(engine)
    with sessionmaker(bind=engine)() as session:
        load_bundled_data(session=session, data_dir=DATA_DIR)
        session.commit()
    engine.dispose()
    with servers(f"sqlite:///{path}", count=1, env=env) as [url]:
        yield url


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    with _served(tmp_path_factory, "dashboard") as url:
        with httpx.Client(base_url=url, timeout=120, headers=headers_for(url)) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
            # something in every list: proposed experiments, one with its outcome, a plan
            [done, *_] = http.post("/experiments/select", json={"environment": "toy",
                                                                 "k": 3}).json()
            assert http.post(f"/experiments/{done['id']}/claim",
                             json={"actor": "pr2"}).status_code == 200
            assert http.post(f"/experiments/{done['id']}/outcome",
                             json={"actor": "pr2", "success": True}).status_code == 200
            assert http.post("/plans", json={"environment": "breakfast"}).status_code == 201
            # a stored network: the PR2 carries one toy object and drops another
            toy = http.get("/objects", params={"environment": "toy", "limit": 2}).json()
            pr2 = http.get("/actors", params={"name": "pr2"}).json()["items"][0]["id"]
            carry = http.get("/affordances", params={"name": "carry"}).json()["items"][0]
            for k in range(12):
                obj = toy["items"][k % 2]
                assert http.post("/actions", json={
                    "affordance_id": carry["id"], "actor_id": pr2, "tool_id": obj["id"],
                    "source": "experiment", "success": k % 2 == 0,
                    "effects": {"lifted_m": 0.15 if k % 2 == 0 else 0.0}}).status_code == 201
            assert http.post("/networks", json={
                "name": "carry", "effect": {"affordance": "carry"}}).status_code == 201
            # grasps of breakfast's apple that say which way the hand came
            apple = http.get("/objects", params={"environment": "breakfast",
                                                 "name": "Apple"}).json()["items"][0]
            for k in range(6):
                tilt = 0.1 * k
                assert http.post("/actions", json={
                    "affordance_id": carry["id"], "actor_id": pr2, "tool_id": apple["id"],
                    "source": "experiment", "success": True,
                    "effects": {"approach": [tilt, 0.0, -(1 - tilt * tilt) ** 0.5]}}
                ).status_code == 201
        yield url


@pytest.fixture(scope="module")
def browser():
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


@pytest.fixture
def page(browser):
    context, page = _watched(browser, 1280, 800)
    yield page
    context.close()


def _watched(browser, width: int, height: int):
    """A new browser context and page whose console errors collect in ``page.errors``."""
    context = browser.new_context(viewport={"width": width, "height": height})
    page = context.new_page()
    page.errors = []
    page.on("console", lambda m: m.type == "error" and page.errors.append(m.text))
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    return context, page


def _open(page, base: str, name: str) -> None:
    page.goto(f"{base}/dashboard/#{name}")
    expect(page.locator(f'main[data-view="{name}"][data-ready="true"]')).to_be_attached(
        timeout=30_000)


def _login(page, base: str) -> None:
    """Log in with the server's admin key, as a person would: paste it into the form."""
    _open(page, base, "login")
    page.fill("#api-key", headers_for(base)["Authorization"].removeprefix("Bearer "))
    page.click("#login-form button[type=submit]")
    expect(page.locator("#who-name")).to_contain_text("admin", timeout=30_000)


@pytest.mark.parametrize("width, height", [(1280, 800), (390, 844)])
def test_every_view_loads_with_data_and_without_console_errors(browser, base, width, height):
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    context, page = _watched(browser, width, height)
    try:
        page.goto(f"{base}/")
        assert page.url.endswith("/dashboard/")
        for name in VIEWS:
            _open(page, base, name)
            main = page.locator("main")
            expect(main.locator("h2")).to_be_visible()
            assert not main.locator(".error").count(), (name, main.inner_text())
            # with data: a table with rows, or the graph with nodes
            if name == "explorer":
                expect(main.locator("#graph g.node").nth(1)).to_be_attached()
            else:
                expect(main.locator("tbody tr").first).to_be_attached()
            page.screenshot(path=ARTIFACTS / f"{name}-{width}.png", full_page=True)
        assert page.errors == []
        # every control has a name a keyboard or screen-reader user can find
        for name in VIEWS:
            _open(page, base, name)
            for control in page.locator("main select, main input, main textarea").all():
                assert control.evaluate(
                    "el => !!(el.labels && el.labels.length) || !!el.getAttribute('aria-label')"
                ), (name, control.evaluate("el => el.outerHTML"))
    finally:
        context.close()


def test_a_cypher_query_returns_rows_in_the_table(page, base):
    _open(page, base, "cypher")
    page.fill("#cypher-query", "MATCH (o:Object)-[:IN]->(e:Environment {name: $env}) "
                               "RETURN o.name ORDER BY o.name")
    page.fill("#cypher-params", '{"env": "toy"}')
    page.click("#cypher-form button[type=submit]")
    rows = page.locator("#cypher-result tbody tr")
    expect(rows).to_have_count(15)
    expect(rows.first).to_have_text("Beach Ball")
    assert page.errors == []
    # nodes in the answer are drawn as a graph too, and show their properties on click
    page.fill("#cypher-query", "MATCH (o:Object {name: $name})-[r:HAS_VALUE]->(v) RETURN o, r, v")
    page.fill("#cypher-params", '{"name": "Red Cube"}')
    page.click("#cypher-form button[type=submit]")
    expect(page.locator("#cypher-result tbody tr")).to_have_count(11)
    expect(page.locator("#cypher-graph g.node")).to_have_count(12)
    expect(page.locator("#cypher-graph line")).to_have_count(11)
    page.locator("#cypher-graph g.node[data-id^='Object:']").click()
    expect(page.locator("#cypher-result")).to_contain_text("Object Red Cube")
    # a write is refused, and the page says so (the browser logs the 400 it was answered)
    page.fill("#cypher-query", "MATCH (o:Object) DELETE o")
    page.click("#cypher-form button[type=submit]")
    expect(page.locator("#cypher-result .error")).to_contain_text("400")
    assert all("400" in e for e in page.errors)


def test_a_table_run_moves_the_progress_bar_and_the_pool_chart(browser, page, base):
    _open(page, base, "learning")
    chart = page.locator("#pool-chart polyline[data-series='carry/tool']")
    before = chart.get_attribute("points")
    runner = browser.new_page()
    try:
        _login(runner, base)
        _open(runner, base, "experiments")
        runner.select_option("#run-environment", "toy")
        runner.select_option("#run-executor", "table")
        runner.fill("#run-max", "12")
        runner.fill("#run-pace", "0.3")
        runner.click("#run-form button[type=submit]")
        progress = runner.locator("#run-progress")
        runner.wait_for_function(
            "() => document.querySelector('#run-progress').value >= 2", timeout=60_000)
        first = float(progress.evaluate("el => el.value"))
        runner.wait_for_function(
            f"() => document.querySelector('#run-progress').value > {first}", timeout=60_000)
        expect(runner.locator("#experiment-list tbody tr").first).to_be_attached()
        # the learning page, open all along, redrew its chart from the events
        page.wait_for_function(
            "before => { const l = document.querySelector(\"#pool-chart polyline[data-series='carry/tool']\");"
            " return l && l.getAttribute('points') !== before; }", arg=before, timeout=60_000)
        runner.click("#run-cancel")
        expect(runner.locator("#run-info")).to_contain_text("cancelled", timeout=30_000)
    finally:
        runner.close()
    assert page.errors == []


def test_a_prediction_cell_shows_its_explanation(page, base):
    _open(page, base, "predictions")
    page.select_option("#prediction-environment", "breakfast")
    cell = page.locator("#prediction-matrix td.cell").first
    expect(cell).to_be_visible()
    cell.click()
    explanation = page.locator("#explanation")
    expect(explanation).to_be_visible()
    expect(explanation).to_contain_text("certainty")
    # the threshold slider relabels every cell without asking again
    def labels():
        return [t.split() for t in page.locator("#prediction-matrix td.cell").all_inner_texts()]
    def agree(cells, t):  # a cell shown at the threshold may fall either side of it
        return all(abs(float(c) - t) < 0.006 or (m == "✓") == (float(c) >= t) for c, m in cells)
    low = labels()
    assert agree(low, 0.33)
    page.locator("#threshold").fill("0.95")
    page.wait_for_function("() => document.querySelector('#threshold').value === '0.95'")
    high = labels()
    assert agree(high, 0.95)
    assert sum(m == "✓" for _, m in high) < sum(m == "✓" for _, m in low)
    # ask about a new object: choices come from the schema
    for category, value in {"size": "small", "weight": "light", "color": "red",
                            "material": "plastic", "rigidity": "hard", "concavity": "none",
                            "surface": "smooth", "shape": "cube", "height": "raised"}.items():
        page.select_option(f"#ask-form select[name={category}]", value)
    page.click("#ask-form button[type=submit]")
    expect(page.locator("#ask-answer tbody tr")).to_have_count(4)
    assert page.errors == []


def test_the_plan_view_shows_the_tray_tasks_steps(page, base):
    _login(page, base)
    _open(page, base, "plans")
    page.select_option("#plan-environment", "breakfast")
    before = page.locator("#plan-view h3").first.inner_text()   # the newest plan, shown
    page.click("#plan-form button[type=submit]")
    page.wait_for_function("before => document.querySelector('#plan-view h3').textContent"
                           " !== before", arg=before, timeout=60_000)
    heading = page.locator("#plan-view h3").first
    expect(heading).to_contain_text("solved")
    steps = page.locator("#plan-view table").first.locator("tbody tr")
    expect(steps.first).to_be_attached()
    assert steps.count() >= 2
    expect(page.locator("#plan-view pre").first).to_contain_text("define")
    assert page.errors == []


def test_the_placement_view_draws_the_tray_from_above_and_the_sphere_of_approaches(page, base):
    _open(page, base, "placement")
    expected = httpx.get(f"{base}/surfaces/breakfast.tray/place-density",
                         params={"object": "Apple", "resolution": 0.01},
                         headers=headers_for(base), timeout=120).json()
    surface = page.locator("#place-map")
    expect(surface).to_be_visible(timeout=30_000)
    assert surface.locator("rect.cell").count() == expected["rows"] * expected["columns"]
    assert surface.locator("rect.cell.invalid").count() == \
        sum(row.count(0) for row in expected["occupancy"])
    expect(surface.locator("#place-point")).to_be_attached()
    sphere = page.locator("#grasp-sphere")
    expect(sphere).to_be_visible()
    assert sphere.locator("circle.sample").count() == 2 * 200    # two views of 200 draws
    assert sphere.locator("line.mean").count() == 2
    # Another surface: the table, coarser, with the objects standing on it.
    page.select_option("#placement-surface", "breakfast.table")
    expect(page.locator("#placement h3").first).to_contain_text("breakfast.table",
                                                                timeout=30_000)
    assert page.locator("#place-map rect.cell.invalid").count() > 0
    assert page.errors == []


def test_the_network_view_draws_the_stored_structure(page, base):
    network = httpx.get(f"{base}/networks", headers=headers_for(base)).json()["items"][0]
    assert network["edges"]
    _open(page, base, "networks")
    graph = page.locator("#network-graph")
    expect(graph).to_be_visible()
    assert graph.locator("g.node").count() == len(network["variables"])
    drawn = {(e.get_attribute("data-parent"), e.get_attribute("data-child"))
             for e in graph.locator("line.edge").all()}
    assert drawn == {tuple(e) for e in network["edges"]}
    assert page.errors == []


@pytest.fixture(scope="module")
def big_pool(tmp_path_factory):
    """A store whose one pool holds 2^20 = 1,048,576 models: 9 binary categories added to
    the 11, and three demonstrations alike in every value, so every category can be
    constrained."""
    with _served(tmp_path_factory, "big") as url:
        with httpx.Client(base_url=url, timeout=300, headers=headers_for(url)) as http:
            for k in range(9):
                assert http.post("/property-categories", json={
                    "name": f"extra{k}", "values": ["a", "b"],
                    "default_value": "a"}).status_code == 201
            assert http.post("/affordances", json={"name": "lift",
                                                   "roles": ["tool"]}).status_code == 201
            for demo in ("toy-lift-1", "toy-lift-2", "toy-lift-3"):
                assert http.post("/demonstrations", json={
                    "affordance": "lift", "actor": "human-teleop", "environment": "toy",
                    "tool": "Red Cube", "external_id": demo}).status_code == 201
            generated = http.post("/hypotheses/generate", json={"affordances": ["lift"]})
            assert generated.status_code == 200, generated.text
            assert generated.json()["pools"][0]["size"] == 2 ** 20
        yield url


def test_the_dashboard_stays_usable_with_a_million_model_pool(page, big_pool):
    """The pages list a page of models and cap the graph; none waits on the whole pool."""
    _open(page, big_pool, "learning")
    expect(page.locator("#models")).to_contain_text("1048576 models listed")
    expect(page.locator("#models tbody tr")).to_have_count(10)
    # a value thousands of the pool's projected models require: at most 40 neighbours drawn
    last = httpx.get(f"{big_pool}/property-categories").json()[-1]
    _open(page, big_pool, "explorer")
    page.select_option("#explore-label", "PropertyValue")
    page.fill("#explore-name", str(last["values"][0]["id"]))
    page.click("main form button[type=submit]")
    expect(page.locator("#status")).to_contain_text("cap", timeout=30_000)
    assert page.locator("#graph g.node").count() == 41
    _open(page, big_pool, "overview")
    expect(page.locator("main .card").nth(4)).to_contain_text("1")
    assert page.errors == []


def test_a_plan_executed_from_the_page_shows_its_trace_with_pictures(page, base):
    """The simulated PR2 runs the plan in a worker process; the page follows the trace."""
    _login(page, base)
    _open(page, base, "plans")
    page.select_option("#plan-environment", "breakfast")
    before = page.locator("#plan-view h3").first.inner_text()   # the newest plan, shown
    page.click("#plan-form button[type=submit]")
    page.wait_for_function("before => document.querySelector('#plan-view h3').textContent"
                           " !== before", arg=before, timeout=60_000)
    expect(page.locator("#plan-view h3").first).to_contain_text("solved")
    page.click("#plan-execute")
    rows = page.locator("#plan-trace tbody tr")
    expect(rows.first).to_be_attached(timeout=240_000)
    expect(rows.first.locator("img").first).to_be_visible(timeout=30_000)
    # A picture is in the table before its bytes arrive; it must then load (a broken one never does).
    page.wait_for_function("() => { const img = document.querySelector('#plan-trace img');"
                           " return img && img.complete && img.naturalWidth > 0; }", timeout=30_000)
    first = page.locator("#plan-trace img").first.evaluate_handle("img => img")
    page.wait_for_timeout(2_500)                  # two redraws of the trace while it runs or after
    assert page.locator("#plan-trace img").first.evaluate(
        "(img, first) => img === first && img.naturalWidth > 0", first), "a picture was fetched again"
    assert page.errors == []


def test_changes_need_a_key_that_the_page_keeps_out_of_urls_and_storage(page, base):
    """Without a key a change is refused with the reason; a wrong key is refused at log-in;
    the right one is kept in the tab's sessionStorage only (no URL, no localStorage, no
    cookie), and logging out forgets it."""
    _open(page, base, "experiments")
    page.click("#run-form button[type=submit]")
    expect(page.locator("#run-info .error")).to_contain_text("401", timeout=30_000)
    _open(page, base, "login")
    page.fill("#api-key", "akg_not-a-key")
    page.click("#login-form button[type=submit]")
    expect(page.locator("#login-message .error")).to_contain_text("401")
    _login(page, base)
    secret = headers_for(base)["Authorization"].removeprefix("Bearer ")
    assert secret not in page.url
    assert page.evaluate("() => sessionStorage.getItem('akg.key')") == secret
    assert page.evaluate("() => JSON.stringify(localStorage)") == "{}"
    assert page.context.cookies() == []
    page.click("#logout")
    expect(page.locator("#login")).to_be_visible()
    assert page.evaluate("() => sessionStorage.getItem('akg.key')") is None
    assert page.errors == [] or all("401" in e for e in page.errors)


@pytest.fixture(scope="module")
def closed(tmp_path_factory):
    """A server whose reads need a key too (AKG_READ_ACCESS=key)."""
    with _served(tmp_path_factory, "closed", env={"AKG_READ_ACCESS": "key"}) as url:
        with httpx.Client(base_url=url, timeout=120, headers=headers_for(url)) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
        yield url


def test_where_reads_need_a_key_the_page_asks_for_one_and_then_streams_events(page, closed):
    """The page asks for a key, then shows every view; the event stream (read through
    fetch, as EventSource cannot send the key) redraws the pools after an outcome."""
    assert httpx.get(f"{closed}/pools").status_code == 401
    page.goto(f"{closed}/dashboard/#learning")
    expect(page.locator("#login-form")).to_be_visible(timeout=30_000)
    _login(page, closed)
    _open(page, closed, "learning")
    before = page.locator("#pool-table").inner_text()
    with httpx.Client(base_url=closed, timeout=60, headers=headers_for(closed)) as http:
        [proposed] = http.post("/experiments/select", json={
            "environment": "toy", "affordances": ["carry"]}).json()
        assert http.post(f"/experiments/{proposed['id']}/claim",
                         json={"actor": "pr2"}).status_code == 200
        assert http.post(f"/experiments/{proposed['id']}/outcome",
                         json={"actor": "pr2", "success": False}).status_code == 200
    page.wait_for_function("before => document.querySelector('#pool-table').innerText"
                           " !== before", arg=before, timeout=30_000)
    for name in VIEWS:
        _open(page, closed, name)
        assert not page.locator("main .error").count(), (name, page.locator("main").inner_text())
    assert [e for e in page.errors if "401" not in e] == []


def test_an_object_request_is_listed_with_what_to_bring_and_fulfilled_from_the_page(page, base):
    """The ideal object as a person meets it (issue 37, part 3): the experiments view lists
    the open request with the values it constrains; the id of an object with them, typed
    into the row's form, fulfils it, and the row goes. A request that appears while the id is
    being typed redraws the list without wiping what was typed."""
    with httpx.Client(base_url=base, timeout=60, headers=headers_for(base)) as http:
        [request] = http.post("/experiments/select", json={"environment": "toy", "mode": "ideal",
                                                            "affordances": ["carry"]}).json()
        wanted = http.get(f"/object-requests/{request['id']}").json()["roles"]["tool"]
        toy = next(e for e in http.get("/environments").json()["items"] if e["name"] == "toy")
        brought = http.post("/objects", json={
            "name": "Brought For The Request", "environment_id": toy["id"],
            "properties": {c: allowed[0] for c, allowed in wanted["alternatives"].items()}})
        assert brought.status_code == 201, brought.text
    _login(page, base)
    _open(page, base, "experiments")
    field = f'input[aria-label="tool object id for request {request["id"]}"]'
    row = page.locator("#object-requests tr").filter(has=page.locator(field))
    expect(row).to_contain_text("tool:", timeout=30_000)
    fixed = [c for c, allowed in wanted["alternatives"].items() if len(allowed) == 1]
    expect(row).to_contain_text(f"{fixed[0]} {wanted['alternatives'][fixed[0]][0]}")
    row.locator("input").fill(str(brought.json()["id"]))
    with httpx.Client(base_url=base, timeout=60, headers=headers_for(base)) as http:
        [other] = http.post("/experiments/select", json={"environment": "toy", "mode": "ideal",
                                                          "affordances": ["place"]}).json()
    expect(page.locator(f'#object-requests input[aria-label="tool object id for request '
                        f'{other["id"]}"]')).to_have_count(1, timeout=30_000)
    expect(row.locator("input")).to_have_value(str(brought.json()["id"]))
    row.locator("button").click()
    expect(page.locator(f'#object-requests input[aria-label="tool object id for request '
                        f'{request["id"]}"]')).to_have_count(0, timeout=30_000)
    with httpx.Client(base_url=base, timeout=60, headers=headers_for(base)) as http:
        assert http.get(f"/object-requests/{request['id']}").json()["status"] == "fulfilled"
    assert page.errors == []
