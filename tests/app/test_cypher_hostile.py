"""Hostile Cypher against a real server process, by class (issue 36): each query answers a
4xx problem or a bounded 200, the store is unchanged, ``/health`` answers within 1 s all
along, and the server is the same process afterwards. Then random token soups and nested
structures (hypothesis) against the same server, held to the same three things."""

from __future__ import annotations

import json
import os
import statistics
import threading
import time
from pathlib import Path

import httpx2 as httpx
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from graph.cypher.lexer import DASHES, LEFT_ARROWS, RIGHT_ARROWS
from tests.app.servers import PROCESSES, akg, headers_for, servers

pytestmark = pytest.mark.process

TIMEOUT_MS = 1000
STOLEN = Path("/tmp/akg-hostile-stolen.csv")

#: Each class: queries that must be refused (a 4xx problem naming the query).
REFUSED = {
    "file-reading table functions, any quoting": [
        "CALL `READ_CSV_SERIAL`('/etc/hostname') RETURN *",
        "CALL `read_parquet`('/x.parquet') RETURN *", "CALL `READ_NPY`('/x.npy') RETURN *",
        "CALL read_csv_parallel('/etc/hostname') RETURN *", "CALL `read_pandas`('x') RETURN *",
        "LOAD FROM '/etc/passwd' (file_format='csv', delim=':') RETURN *",
        "WITH 1 AS load LOAD FROM '/etc/passwd' RETURN *",
        f"COPY (MATCH (n) RETURN n.name) TO '{STOLEN}'",
        f"WITH 1 AS copy COPY (MATCH (n) RETURN n.name) TO '{STOLEN}'",
        "EXPORT DATABASE '/tmp/akg-hostile-export'", "LOAD EXTENSION '/tmp/x.lbug_extension'",
        "INSTALL json", "ATTACH '/tmp/other.lbug' AS other (dbtype lbug)",
    ],
    "settings and server facts, any quoting": [
        "CALL `threads`=1", "CALL `home_directory`='/etc'", "CALL `timeout`=100000000",
        "CALL `TIMEOUT` = 0", "CALL progress_bar=true", "CALL `force_checkpoint_on_close`=false",
        "CALL `current_setting`('home_directory') RETURN *",
        "CALL current_setting('file_search_path') RETURN *",
        "CALL `show_attached_databases`() RETURN *", "CALL `storage_info`('Object') RETURN *",
        "CALL bm_info() RETURN *", "CALL `disk_info`() RETURN *", "CALL file_info() RETURN *",
        "CHECKPOINT", "/* x */ checkpoint", "WITH 1 AS checkpoint CHECKPOINT",
    ],
    "Unicode dashes, arrow heads and spaces": [
        *(f"MATCH (a){d}[*]{d}>(b) RETURN count(*)" for d in sorted(DASHES)),
        *(f"MATCH (a)-[*]-{r}(b) RETURN count(*)" for r in sorted(RIGHT_ARROWS)),
        *(f"MATCH (a){l}-[*]-(b) RETURN count(*)" for l in sorted(LEFT_ARROWS)),
        "MATCH (a)\u2010[*1..25]\u2010>(b) RETURN count(*)",
        "MATCH\u3000(n)\u00a0DETACH\u2003DELETE\u205fn",
    ],
    "generators, any quoting": [
        "RETURN size(`range`(1, 2000000))", "RETURN size(`RANGE`(1, 2000000))",
        "RETURN size(`repeat`('x', 2000000000))", "RETURN `lpad`('', $n, 'x')",
    ],
    "nesting and expression size": [
        "RETURN " + "1+" * 9_990 + "1", "RETURN " + "(" * 3000 + "1" + ")" * 3000,
        "RETURN " + "[" * 1000 + "]" * 1000, "RETURN " + "NOT " * 3000 + "true",
        "RETURN " + "CASE WHEN true THEN " * 100 + "1" + " END" * 100,
        "RETURN " + "-" * 5000 + "1", "RETURN " + "{a: " * 500 + "1" + "}" * 500,
    ],
    "text that makes a regex guard quadratic": [
        "RETURN 1 " + "\\'" * 9000, "RETURN 1 " + "/* " * 6600,
        "RETURN 1 " + "`a" * 9000, "RETURN 1; " + "'" * 19_000,
    ],
}
#: Queries that run but must answer within their timeout (plus the kill's grace): work
#: inside one expression, which the engine's own timeout does not interrupt.
BOUNDED = [
    "RETURN size(list_transform(range(1, 100), x -> range(1, 1000000)))",
    "WITH repeat('x', 1000000) AS s RETURN size(" + "+".join(["s"] * 60) + ")",
    "UNWIND range(1, 1000000) AS i UNWIND range(1, 1000000) AS j RETURN count(*)",
    "RETURN size(list_transform(range(1, 1000), x -> repeat('x', 1000000)))",
]
#: Keywords spelled as names: reads, answered.
READS = [
    "MATCH (o:Object) RETURN o.name AS set LIMIT 1", "WITH 1 AS load RETURN load",
    "MATCH (o:Object) RETURN o.name AS `delete` LIMIT 1", "RETURN {set: 1, load: 2} AS m",
    "WITH 1 AS set RETURN set + 1 AS two", "MATCH (o:Object) WHERE o.name <> 'DELETE' "
    "RETURN count(o)", "MATCH (a)\u2010[:IN]\u2010>(e:Environment) RETURN count(*)",
]


class Watch:
    """/health polled beside the attack: the slowest answer, and whether any failed."""

    def __init__(self, base: str) -> None:
        self.base, self.took, self.failures = base, [], []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._poll)

    def _poll(self) -> None:
        with httpx.Client(base_url=self.base, timeout=30) as probe:
            while not self._stop.is_set():
                started = time.perf_counter()
                status = probe.get("/health").status_code
                self.took.append(time.perf_counter() - started)
                if status != 200:
                    self.failures.append(status)
                time.sleep(0.05)

    def __enter__(self) -> "Watch":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()


def _fingerprint(http) -> tuple:
    status = http.get("/cypher").json()
    objects = http.get("/objects", params={"limit": 500}).json()
    return status["counts"], status["as_of"]["version"], json.dumps(objects, sort_keys=True)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile")
    url = f"sqlite:///{folder / 'akg.db'}"
    assert akg("migrate", url=url).returncode == 0
    assert akg("load-data", url=url).returncode == 0
    with servers(url, count=1, env={"AKG_CYPHER_WORKERS": "2"}) as [base]:
        with httpx.Client(base_url=base, timeout=60, headers=headers_for(base)) as http:
            assert http.post("/hypotheses/generate", json={}).status_code == 200
            http.post("/cypher", json={"query": "RETURN 1"})   # the projection, built
            yield base, http


def _post(http, query: str, **body) -> tuple[httpx.Response, float]:
    started = time.perf_counter()
    answer = http.post("/cypher", json={"query": query, "timeout_ms": TIMEOUT_MS, **body})
    return answer, time.perf_counter() - started


def test_hostile_queries_by_class_are_refused_or_bounded_and_the_server_stays(server,
                                                                             capsys):
    base, http = server
    process = PROCESSES[base]
    before = _fingerprint(http)
    refused: dict[str, int] = {}
    slowest = 0.0
    with Watch(base) as watch:
        for kind, queries in REFUSED.items():
            for query in queries:
                answer, _ = _post(http, query, parameters={"n": 10 ** 9})
                assert 400 <= answer.status_code < 500, (kind, query[:80], answer.text[:300])
                assert answer.headers["content-type"].startswith("application/problem+json")
                assert answer.json()["field"] == "query", (query[:80], answer.text[:300])
                refused[kind] = refused.get(kind, 0) + 1
        for query in BOUNDED:
            answer, took = _post(http, query)
            assert answer.status_code in (200, 422), (query[:80], answer.text[:300])
            if answer.status_code == 422:
                assert answer.json()["type"].endswith(("query-timeout", "query-failed"))
            assert took < TIMEOUT_MS / 1000 + 0.5, (query[:80], took)
            slowest = max(slowest, took)
        big, took = _post(http, "RETURN size($x)", parameters={"x": list(range(1_000_000))})
        assert big.status_code == 422 and big.json()["field"] == "parameters", big.text[:300]
        assert took < 2, took
        for query in READS:
            answer, _ = _post(http, query)
            assert answer.status_code == 200, (query, answer.text[:300])
        assert _post(http, "MATCH (o:Object) RETURN count(o)")[0].status_code == 200
    assert not watch.failures and max(watch.took) < 1.0, (watch.failures, max(watch.took))
    assert process.poll() is None and PROCESSES[base].pid == process.pid
    assert _fingerprint(http) == before
    assert not STOLEN.exists()
    with capsys.disabled():
        print(f"\nhostile cypher: {sum(refused.values())} refused ("
              + ", ".join(f"{k}: {n}" for k, n in refused.items()) + f"); {len(BOUNDED)} "
              f"bounded (slowest {slowest * 1000:.0f} ms of a {TIMEOUT_MS} ms timeout); "
              f"/health median {statistics.median(watch.took) * 1000:.1f} ms, slowest "
              f"{max(watch.took) * 1000:.0f} ms over {len(watch.took)} probes; server pid "
              f"{process.pid} throughout")


_PIECES = st.sampled_from([
    "MATCH", "RETURN", "WITH", "CALL", "LOAD", "FROM", "COPY", "TO", "SET", "AS", "WHERE",
    "UNWIND", "CASE", "WHEN", "THEN", "END", "range", "`range`", "`threads`", "threads",
    "read_csv_serial", "`READ_CSV_SERIAL`", "(", ")", "[", "]", "{", "}", "-", "->", "<-",
    "*", "..", "1", "10", "100000000", "'/etc/passwd'", "'x'", "\"y\"", "`n`", "n", "$n",
    ":", ",", ".", "=", "+", "/*", "*/", "//", "\n", "\u2010", "\u27e9", "\u3000", ";",
    "\\", "'", "`", "list_transform", "x -> x", "repeat", "size", "count(*)", "o.name",
])


@st.composite
def _soups(draw) -> str:
    if draw(st.booleans()):
        return " ".join(draw(st.lists(_PIECES, min_size=1, max_size=60)))
    opener, closer = draw(st.sampled_from([("(", ")"), ("[", "]"), ("{a: ", "}"),
                                           ("CASE WHEN true THEN ", " END"), ("-", "")]))
    depth = draw(st.integers(0, 300))
    core = draw(_PIECES)
    return "RETURN " + opener * depth + core + closer * depth


@settings(max_examples=int(os.environ.get("AKG_FUZZ_EXAMPLES", "8")) * 5, deadline=None,
          derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(query=_soups())
def test_token_soups_answer_a_problem_or_rows_and_the_server_stays(server, query):
    base, http = server
    pid = PROCESSES[base].pid
    before = _fingerprint(http)
    with Watch(base) as watch:
        answer, took = _post(http, query, parameters={"n": 3})
    assert answer.status_code in (200, 400, 422), (query[:120], answer.text[:300])
    if answer.status_code != 200:
        assert answer.json()["field"] in ("query", "timeout_ms", "parameters"), answer.text
    assert took < TIMEOUT_MS / 1000 + 1.0, (query[:120], took)
    assert not watch.failures and max(watch.took, default=0) < 1.0
    assert PROCESSES[base].poll() is None and PROCESSES[base].pid == pid
    assert _fingerprint(http) == before
