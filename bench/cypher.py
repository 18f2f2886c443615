"""The Cypher projection on a generated graph: build time, update after one outcome, and
query latency, beside hand-written SQL on the store and grand-cypher on networkx.

The store is the bundled data with hypotheses generated, plus N generated objects with a
random value in each of the nine property categories (N = 100,000: about 100k nodes and
1M relationships, 900k of them HAS_VALUE). Figures:

- full build: the store read into the projection's rows (SQL, certainties by the
  learning core's vote) and the Ladybug snapshot written (bulk COPY), then published;
- update: one experiment outcome posted through the API, then the projection brought up
  to date (a copy of the snapshot with the changed actions, experiment, models and
  certainties re-written; small changes stay in the snapshot's log), and the first
  answer on the updated snapshot (a reader opens it, replaying that log);
- queries (warm, median of repeats): a 1-hop lookup (an object's values), a 3-hop one
  (objects sharing its shape, by environment) and an aggregate (objects the robot can
  carry, per property value); the same answers by SQL on the store and by grand-cypher
  on a networkx MultiDiGraph of the same graph, each checked equal to the Cypher answer.
  grand-cypher gets ``--gc-timeout`` seconds per question (it is pure Python).

- process hop: users' queries run in query worker processes (graph.cypher.pool); the
  1-hop and 3-hop questions answered there and, side by side, by the same code in this
  process (as before the split): the medians and their difference; then throughput with
  ``--readers`` concurrent readers (threads), in this process and through the workers.

Run: ``.venv/bin/python bench/cypher.py [--objects 100000] [--repeats 20]
[--postgres URL] [--gc-timeout 60] [--rounds 6] [--readers 16] [--quick]``
(``--quick``: 5,000 objects, 5 repeats, no loop: its updates are the first two's kind).
grand-cypher comes with ``pip install -e '.[bench]' -c constraints.txt``.
"""

from __future__ import annotations

import argparse
import signal
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

#: (Cypher, SQL on the store, grand-cypher) per question. Ladybug matches fixed-length
#: patterns with walk semantics (a relationship may repeat), hence ``p <> o``.
QUESTIONS = {
    "1-hop": (
        "MATCH (o:Object {name: $name})-[:HAS_VALUE]->(v:PropertyValue) "
        "RETURN v.category, v.name ORDER BY v.category",
        """SELECT c.name, v.name FROM object o JOIN has_value h ON h.object_id = o.id
           JOIN property_value v ON v.id = h.property_value_id
           JOIN property_category c ON c.id = v.category_id
           WHERE o.name = :name ORDER BY c.name""",
        'MATCH (o)-[:HAS_VALUE]->(v) WHERE o.name == "{name}" RETURN v.category, v.name'),
    "3-hop": (
        "MATCH (o:Object {name: $name})-[:HAS_VALUE]->(v:PropertyValue {category: 'shape'})"
        "<-[:HAS_VALUE]-(p:Object)-[:IN]->(e:Environment) WHERE p <> o "
        "RETURN e.name, count(p) ORDER BY e.name",
        """SELECT e.name, count(*) FROM object o
           JOIN has_value h ON h.object_id = o.id
           JOIN property_category c ON c.id = h.category_id AND c.name = 'shape'
           JOIN has_value h2 ON h2.property_value_id = h.property_value_id
           JOIN object p ON p.id = h2.object_id
           JOIN environment e ON e.id = p.environment_id
           WHERE o.name = :name AND p.id <> o.id GROUP BY e.name ORDER BY e.name""",
        'MATCH (o)-[:HAS_VALUE]->(v)<-[:HAS_VALUE]-(p)-[:IN]->(e) '
        'WHERE o.name == "{name}" AND v.category == "shape" RETURN e.name, COUNT(p)'),
    "3-hop WITH": (
        "MATCH (o:Object {name: $name})-[:HAS_VALUE]->(v:PropertyValue {category: 'shape'}) "
        "WITH o, v MATCH (v)<-[:HAS_VALUE]-(p:Object)-[:IN]->(e:Environment) WHERE p <> o "
        "RETURN e.name, count(p) ORDER BY e.name",
        None, None),  # the same question staged: filled in from "3-hop" below
    "3-hop HINT": (
        "MATCH (o:Object {name: $name})-[h:HAS_VALUE]->(v:PropertyValue {category: 'shape'})"
        "<-[g:HAS_VALUE]-(p:Object)-[i:IN]->(e:Environment) WHERE p <> o "
        "HINT ((((o JOIN h) JOIN v) JOIN g) JOIN p) JOIN (i JOIN e) "
        "RETURN e.name, count(p) ORDER BY e.name",
        None, None),  # one MATCH with Ladybug's join-order hint: from "3-hop" below
    "aggregate": (
        "MATCH (o:Object)-[:HAS_VALUE]->(v:PropertyValue) WHERE o.certainty_carry > 0.5 "
        "RETURN v.category, v.name, count(o) ORDER BY v.category, v.name",
        None,  # certainties are not in the store: SQL would have to vote (see below)
        'MATCH (o)-[:HAS_VALUE]->(v) WHERE o.certainty_carry > 0.5 '
        'RETURN v.category, v.name, COUNT(o)'),
}


def build_store(engine, n: int, seed: int = 0):
    """Bundled data, hypotheses, then ``n`` generated objects (bulk inserts)."""
    import numpy as np
    from fastapi.testclient import TestClient
    from sqlalchemy import insert, select
    from sqlalchemy.orm import sessionmaker

    from app.config import Settings
    from app.main import create_app
    from app.migrate import upgrade
    from app.services.bundled_data import load_bundled_data
    from graph.models import Environment, HasValue, Object, PropertyCategory, PropertyValue

    upgrade(engine)
    sessions = sessionmaker(bind=engine)
    with sessions() as session:
        load_bundled_data(session=session, data_dir=ROOT / "data")
    from app.services.keys import create_key

    with sessions() as session:
        key = create_key(session=session, name="bench-admin", scopes=["admin"]).secret
    app = create_app(Settings(database_url=str(engine.url)), engine=engine)
    client = TestClient(app, headers={"Authorization": f"Bearer {key}"})
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    rng = np.random.default_rng(seed)
    with sessions() as session:
        env = Environment(name="generated", description="bench/cypher.py")
        session.add(env)
        session.flush()
        categories = session.execute(select(PropertyCategory.id)).scalars().all()
        values = {c: session.execute(select(PropertyValue.id).where(
            PropertyValue.category_id == c)).scalars().all() for c in categories}
        first = (session.execute(select(Object.id).order_by(Object.id.desc())).scalars()
                 .first() or 0) + 1
        batch = 20_000
        for start in range(0, n, batch):
            stop = min(n, start + batch)
            session.execute(insert(Object), [
                {"id": first + i, "name": f"gen {i}", "name_key": f"gen {i}",
                 "environment_id": env.id,
                 "attributes": {}} for i in range(start, stop)])
            rows = []
            for i in range(start, stop):
                for c in categories:
                    rows.append({"object_id": first + i, "category_id": c,
                                 "property_value_id": int(rng.choice(values[c]))})
            session.execute(insert(HasValue), rows)
        session.commit()
    return app, client


def _median_ms(run, repeats: int) -> tuple[float, object]:
    times, answer = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        answer = run()
        times.append((time.perf_counter() - started) * 1000)
    return statistics.median(times), answer


def _timed(run, profile: bool):
    """(result, milliseconds) of ``run()``; with ``profile``, its profile is printed."""
    started = time.perf_counter()
    if profile:
        import cProfile
        import pstats
        profiler = cProfile.Profile()
        result = profiler.runcall(run)
        pstats.Stats(profiler).sort_stats("cumulative").print_stats(30)
    else:
        result = run()
    return result, (time.perf_counter() - started) * 1000


def _first_answer(reader, manifest) -> float:
    """Milliseconds of the first query on ``manifest``'s snapshot (it opens the file)."""
    started = time.perf_counter()
    reader.run("MATCH (o:Object) RETURN count(o)", manifest=manifest)
    return (time.perf_counter() - started) * 1000


class _Timeout(Exception):
    pass


def _with_alarm(seconds: int, run):
    def on_alarm(*_):
        raise _Timeout
    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(seconds)
    try:
        return run()
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _grand_graph(reader):
    """The projection as networkx with grand-cypher's label attributes."""
    from graph.interchange.graph_formats import to_networkx

    with reader.snapshot() as (manifest, conn):
        graph = to_networkx(conn, list(manifest.certainty_columns.values()))
    for _, data in graph.nodes(data=True):
        data["__labels__"] = {data["label"]}
    for _, _, data in graph.edges(data=True):
        data["__labels__"] = {data["type"]}
    return graph


def _grand_rows(answer: dict) -> list[tuple]:
    columns = list(answer.values())
    return sorted(zip(*columns)) if columns else []


class _closing:
    def __init__(self, pool):
        self.pool = pool

    def __enter__(self):
        return self.pool

    def __exit__(self, *exc) -> None:
        self.pool.close()


def _in_process(reader, manifest, snapshots, query: str, parameters: dict) -> list:
    """The rows of ``query`` answered in this process by the workers' own code, after the
    same guard and translation (the path before the split, without the process hop)."""
    from graph.cypher.dialect import translate
    from graph.cypher.guards import check_query, quote_reserved_types
    from graph.cypher.worker import answer

    ran = translate(quote_reserved_types(check_query(query).text))
    reply = answer(snapshots, {"path": str(reader.projection.root / manifest.file),
                               "query": ran, "parameters": parameters, "limit": 10_000,
                               "timeout_ms": 10_000,
                               "certainty": list(manifest.certainty_columns.values())},
                   reader.pool.limits)
    assert reply[0] == "ok", reply
    return reply[2]


def process_hop(reader, manifest, name: str, repeats: int, readers: int) -> None:
    """The latency the process hop adds, and throughput with concurrent readers, side by
    side with the same queries answered in this process."""
    from collections import OrderedDict
    from concurrent.futures import ThreadPoolExecutor

    snapshots: OrderedDict = OrderedDict()
    hop_repeats = max(repeats, 50)
    print(f"\nprocess hop (median of {hop_repeats}, interleaved; {reader.pool.size} "
          "query workers)")
    print(f"  {'question':<10} {'in process ms':>14} {'worker ms':>10} {'hop ms':>8}")
    for label in ("1-hop", "3-hop"):
        cypher = QUESTIONS[label][0]
        here, there = [], []
        for _ in range(hop_repeats):
            for way, times in ((0, here), (1, there)):
                started = time.perf_counter()
                if way:
                    rows = reader.run(cypher, {"name": name}, manifest=manifest).rows
                else:
                    rows = _in_process(reader, manifest, snapshots, cypher, {"name": name})
                times.append((time.perf_counter() - started) * 1000)
            assert rows
        a, b = statistics.median(here), statistics.median(there)
        print(f"  {label:<10} {a:14.2f} {b:10.2f} {b - a:8.2f}")
    cypher = QUESTIONS["1-hop"][0]
    total = readers * max(repeats, 10)
    print(f"  throughput, {readers} concurrent readers, {total} 1-hop questions:")
    for way in ("in process", "query workers"):
        def one(_):
            if way == "in process":
                return _in_process(reader, manifest, snapshots, cypher, {"name": name})
            return reader.run(cypher, {"name": name}, manifest=manifest).rows
        with ThreadPoolExecutor(readers) as threads:
            list(threads.map(one, range(readers)))   # warm
            started = time.perf_counter()
            list(threads.map(one, range(total)))
            took = time.perf_counter() - started
        print(f"    {way:<14} {total / took:8.0f} queries/s")
    for snapshot in snapshots.values():
        snapshot.close()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--objects", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--postgres", help="Use a fresh schema on this PostgreSQL URL.")
    parser.add_argument("--gc-timeout", type=int, default=60,
                        help="Seconds grand-cypher gets per question.")
    parser.add_argument("--rounds", type=int, default=6,
                        help="Claim-and-outcome rounds of the update loop.")
    parser.add_argument("--readers", type=int, default=16,
                        help="Concurrent readers of the throughput figure.")
    parser.add_argument("--quick", action="store_true",
                        help="5,000 objects, 5 repeats, no loop")
    parser.add_argument("--profile", action="store_true", help="Profile the update.")
    parser.add_argument("--show", action="store_true", help="Print the answers.")
    parser.add_argument("--keep", type=Path, help="Copy the final snapshot to this file.")
    args = parser.parse_args(argv)
    if args.quick:
        args.objects, args.repeats, args.rounds = 5_000, 5, 0

    from contextlib import ExitStack

    from sqlalchemy import text
    from sqlalchemy.orm import sessionmaker

    from graph.cypher.build import Projection
    from graph.cypher.snapshot import write_snapshot
    from graph.cypher.extract import read_all
    from graph.cypher.query import Reader
    from tests.backends import fresh_database

    with ExitStack() as stack:
        tmp = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="akg-bench-")))
        if args.postgres:
            import os
            os.environ["AKG_TEST_POSTGRES_URL"] = args.postgres
            import tests.backends as backends
            backends.POSTGRES_URL = args.postgres
        engine, where = stack.enter_context(
            fresh_database("postgresql" if args.postgres else "sqlite", tmp))
        started = time.perf_counter()
        app, client = build_store(engine, args.objects)
        sessions = sessionmaker(bind=engine)
        print(f"store: {where}, {args.objects:,} generated objects "
              f"(made in {time.perf_counter() - started:.1f} s)")

        from graph.cypher.pool import QueryPool
        pool = stack.enter_context(_closing(QueryPool(2)))
        projection = Projection(tmp / "cypher", sessions)
        reader = Reader(projection, pool)
        with sessions() as session:
            t0 = time.perf_counter()
            rows, _ = read_all(session, projection.bound)
            t1 = time.perf_counter()
        write_snapshot(tmp / "probe.lbug", rows)
        t2 = time.perf_counter()
        nodes, rels = rows.node_count, rows.rel_count
        del rows
        started = time.perf_counter()
        manifest = projection.refresh(full=True)
        build = time.perf_counter() - started
        print(f"\nprojection: {nodes:,} nodes, {rels:,} relationships")
        print(f"  full build       {build:7.2f} s   (target <= 5 s; read from the store "
              f"{t1 - t0:.2f} s, snapshot written {t2 - t1:.2f} s, in the probe)")

        # One outcome, then the projection brought up to date. An update re-reads what
        # changed in the OVERLAP window before the last change it saw; here everything was
        # made seconds ago, so wait that long first, as a store in use would be.
        from graph.cypher.build import OVERLAP
        time.sleep(OVERLAP.total_seconds())
        [proposal] = client.post("/experiments/select", json={
            "environment": "toy", "affordances": ["carry"]}).json()
        client.post(f"/experiments/{proposal['id']}/claim", json={"actor": "pr2"})
        posted = client.post(f"/experiments/{proposal['id']}/outcome",
                             json={"actor": "pr2", "success": False})
        assert posted.status_code == 200, posted.text
        updated, update = _timed(projection.current, args.profile)
        assert updated.kind == "update" and updated.version == manifest.version + 1
        print(f"  update (1 outcome){update:7.1f} ms  (target <= 100 ms; state check, copy "
              "of the snapshot, changed rows re-written, publish)")
        print(f"                               changed: {updated.changes}")
        first = _first_answer(reader, updated)
        print(f"  first answer     {first:7.1f} ms  (a query on the updated snapshot: opening "
              "it read-only, replaying its log)")
        # A change that moves no posterior: a new experiment proposed and claimed.
        time.sleep(OVERLAP.total_seconds())
        [other] = client.post("/experiments/select", json={
            "environment": "toy", "affordances": ["stack"]}).json()
        client.post(f"/experiments/{other['id']}/claim", json={"actor": "pr2"})
        claimed, claim = _timed(projection.current, args.profile)
        assert claimed.kind == "update"
        print(f"  update (1 claim) {claim:7.1f} ms  (no posterior moved: the experiment node "
              "and its relationships)")
        first = _first_answer(reader, claimed)
        print(f"  first answer     {first:7.1f} ms  (a query on it, as above)")
        started = time.perf_counter()
        projection.current()
        check = (time.perf_counter() - started) * 1000
        print(f"  unchanged check  {check:7.2f} ms  (the store's state in two queries)")
        # The learning loop as a robot drives it: claim, outcome, each followed by a query.
        # Each update opens the last snapshot (replaying what an earlier one left in its
        # log) and may checkpoint: single samples mislead, so the median of the rounds.
        # Side by side, a second projection of the same store that checkpoints every
        # update (``wal_limit=0``), each brought up to date after every change, in turn.
        from graph.cypher.build import WAL_LIMIT
        always = Projection(tmp / "cypher-checkpointed", sessions, wal_limit=0)
        always.refresh(full=True)
        ways = {f"log up to {WAL_LIMIT // 1024} kB": (projection, reader),
                "checkpoint each": (always, Reader(always, pool))}
        loop = {w: {"claim": [], "outcome": [], "first answer": []} for w in ways}

        def bring_up(kind: str, round_: int) -> None:
            for way in (list(ways) if round_ % 2 else list(ways)[::-1]):
                built, answering = ways[way]
                _, ms = _timed(built.current, False)
                loop[way][kind].append(ms)
                loop[way]["first answer"].append(_first_answer(answering, built.manifest()))

        for round_ in range(args.rounds):
            time.sleep(OVERLAP.total_seconds())
            [proposal] = client.post("/experiments/select", json={
                "environment": "toy", "affordances": ["carry"]}).json()
            client.post(f"/experiments/{proposal['id']}/claim", json={"actor": "pr2"})
            bring_up("claim", round_)
            time.sleep(OVERLAP.total_seconds())
            posted = client.post(f"/experiments/{proposal['id']}/outcome",
                                 json={"actor": "pr2", "success": round_ % 2 == 0})
            assert posted.status_code == 200, posted.text
            bring_up("outcome", round_)
        if args.rounds:
            claimed = projection.manifest()
            print(f"  loop of {args.rounds} claims and outcomes (each followed by a query), "
                  "median (max):")
            for way, figures in loop.items():
                print(f"    {way:<18}" + ", ".join(
                    f"{k} {statistics.median(v):.1f} ({max(v):.1f}) ms"
                    for k, v in figures.items()))
            for kind in ("claim", "outcome"):
                a, b = (statistics.median(loop[w][kind]) for w in ways)
                print(f"    {kind}: checkpointing each update takes {b / a:.2f}x as long")
            ways["checkpoint each"][1].close()

        name = f"gen {args.objects // 2}"
        print(f"\nqueries (warm, median of {args.repeats}; object {name!r})")
        print(f"  {'question':<10} {'cypher ms':>10} {'SQL ms':>10} {'grand-cypher':>14}"
              f" {'SQL/cypher':>11} {'gc/cypher':>10}  rows  same (SQL, gc)")
        graph = None
        try:
            import grandcypher
        except ImportError:
            grandcypher = None
        questions = dict(QUESTIONS)
        for form in ("3-hop WITH", "3-hop HINT"):
            questions[form] = (questions[form][0], *questions["3-hop"][1:])
        for label, (cypher, sql, grand) in questions.items():
            ms, answer = _median_ms(lambda: reader.run(cypher, {"name": name}, manifest=claimed),
                                    args.repeats)
            expected = sorted(tuple(r) for r in answer.rows)
            same = []
            sql_ms, sql_rows = None, []
            if sql is not None:
                with sessions() as session:
                    sql_ms, got = _median_ms(
                        lambda: session.execute(text(sql), {"name": name}).all(), args.repeats)
                sql_rows = sorted(tuple(r) for r in got)
                same.append(sql_rows == expected)
            gc = "not installed"
            gc_ms = None
            if grandcypher is not None:
                if graph is None:
                    graph = _grand_graph(reader)
                try:
                    started = time.perf_counter()
                    got = _with_alarm(args.gc_timeout, lambda: grandcypher.GrandCypher(
                        graph).run(grand.replace("{name}", name)))
                    gc_ms = (time.perf_counter() - started) * 1000
                    gc = f"{gc_ms:,.0f} ms"
                    gc_rows = _grand_rows(got)
                    same.append(gc_rows == expected)
                    if args.show:
                        print(label, "grand-cypher", gc_rows[:10])
                except _Timeout:
                    gc = f"> {args.gc_timeout} s"
                    gc_ms = args.gc_timeout * 1000.0
            ratio_sql = f"{sql_ms / ms:.1f}x" if sql_ms else "-"
            ratio_gc = (f"{'>' if gc.startswith('>') else ''}{gc_ms / ms:,.0f}x"
                        if gc_ms else "-")
            if args.show:
                print(label, "cypher", expected[:10], "sql", sql_rows[:10] if sql else None)
            print(f"  {label:<11}{ms:10.2f} {sql_ms if sql_ms is not None else float('nan'):10.2f}"
                  f" {gc:>14} {ratio_sql:>11} {ratio_gc:>10}  {len(answer.rows):>4}  "
                  f"{', '.join('yes' if x else 'NO' for x in same)}")
        print("  (3-hop WITH: the same question in two MATCH clauses, which Ladybug plans from "
              "the object outwards;\n   3-hop HINT: one MATCH, the join order given;\n   aggregate: the store holds no certainties, SQL would "
              "have to vote each object first)")
        process_hop(reader, claimed, name, args.repeats, args.readers)
        if args.keep:
            import shutil
            shutil.copyfile(projection.root / claimed.file, args.keep)
            wal = projection.root / (claimed.file + ".wal")
            if wal.exists():  # changes not yet checkpointed into the file
                shutil.copyfile(wal, args.keep.with_name(args.keep.name + ".wal"))
        reader.close()


if __name__ == "__main__":
    main()
