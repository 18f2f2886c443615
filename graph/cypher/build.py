"""Building the Ladybug projection of the store, and keeping it current.

The projection is a series of immutable snapshots, one database file each
(``<root>/v000042.lbug``), and a manifest (``<root>/manifest.json``) naming the current
one with the store state it reflects. Readers open the current file read-only and never
see a half-built one: a new snapshot is written beside the old, closed, then published by
replacing the manifest (an atomic rename).

One process builds at a time (an exclusive lock on ``<root>/.lock``); the others wait for
it and read what it published, so several server processes sharing one PostgreSQL (and
one ``var/``) build each change once. A change to actions, experiments or posteriors
(what learning writes) is applied to a copy of the previous snapshot; anything else
(objects, the schema, affordances, actors, regenerated pools, a deletion) rebuilds it.
The manifest survives a restart: a process that starts on an unchanged store serves the
last snapshot without building.
"""

from __future__ import annotations

import csv
import fcntl
import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager, contextmanager
from dataclasses import asdict, dataclass, field
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any, Iterator

import ladybug
import numpy as np
from sqlalchemy import Engine, or_, select
from sqlalchemy.orm import Session

from graph.cypher.extract import (
    ModelBound,
    Rows,
    StoreState,
    certainties_of,
    loaded_beliefs,
    read_actions,
    read_all,
    read_experiments,
    read_models,
    store_state,
)
from graph.cypher.schema import NODE_TABLES, REL_TABLES, ddl, node_columns
from graph.models import Action, Experiment

__all__ = ["Manifest", "Projection", "ProjectionBusy", "write_snapshot", "count_tables",
           "open_database", "BUFFER_POOL_BYTES"]

MANIFEST = "manifest.json"
#: Changes stamped this long before the latest one seen are fetched again on an update: a
#: transaction may commit after a later one it overlapped (re-applying is harmless). The
#: service's writers commit within milliseconds of stamping a row; a change whose commit
#: lagged longer than this behind a later one would wait for the next rebuild.
OVERLAP = timedelta(seconds=10)
#: How long a process waits for another one's build before giving up.
BUILD_WAIT_SECONDS = 120.0


#: Ladybug's page cache per open database. Its default, 80 % of the machine's memory, is
#: reserved at every open and costs more than a small update itself; a snapshot of a
#: million relationships takes about 20 MB, and pages beyond the cache are read again.
BUFFER_POOL_BYTES = 512 * 1024 * 1024


def open_database(path: Path | str, *, read_only: bool = False) -> Any:
    """A Ladybug database at ``path`` with akg's settings."""
    return ladybug.Database(str(path), read_only=read_only, buffer_pool_size=BUFFER_POOL_BYTES)


class ProjectionBusy(Exception):
    """Another process has held the build lock for longer than a build may take."""


@dataclass
class Manifest:
    """The published snapshot: its file, the store state it reflects, how it was built."""

    version: int
    digest: str
    file: str
    built_at: str
    kind: str  # "full" or "update"
    elapsed_ms: float
    state: dict[str, Any]
    certainty_columns: dict[str, str] = field(default_factory=dict)
    models: dict[str, list[int]] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    #: An update's size: objects whose certainty moved, actions, experiments, models.
    changes: dict[str, int] = field(default_factory=dict)

    @property
    def as_of(self) -> dict[str, Any]:
        """What an answer says it reflects."""
        return {"version": self.version, "store": self.digest, "built_at": self.built_at}


def _naive_utc(value: datetime) -> datetime:
    if value.tzinfo is not None:
        value = value.astimezone(timezone.utc).replace(tzinfo=None)
    return value


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, datetime):
        return _naive_utc(value).isoformat(sep=" ")
    if isinstance(value, list):
        return "[" + ",".join(str(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return value


def _write_csv(path: Path, header: list[str], rows: Iterable[Iterable[Any]], *,
               plain: bool = False) -> None:
    """Write rows as CSV; ``plain`` rows (ids only) are written as they are."""
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows if plain else ([_csv_value(v) for v in row] for row in rows))


def _object_rows(rows: Rows) -> Iterator[tuple]:
    """Object tuples with their certainty columns appended (NaN as null)."""
    names = list(rows.certainty_columns)
    columns = [rows.certainties.get(n) for n in names]
    lists = [c.tolist() if c is not None else None for c in columns]
    for i, row in enumerate(rows.nodes.get("Object", [])):
        extra = [None if values is None or values[i] != values[i] else values[i]
                 for values in lists]
        yield (*row, *extra)


def write_snapshot(path: Path, rows: Rows) -> dict[str, int]:
    """Create a Ladybug database at ``path`` holding ``rows`` (bulk COPY from CSV files);
    returns the number of nodes and relationships per table."""
    database = open_database(path)
    conn = ladybug.Connection(database)
    try:
        columns = list(rows.certainty_columns.values())
        for statement in ddl(columns):
            conn.execute(statement)
        with tempfile.TemporaryDirectory(prefix="akg-cypher-") as tmp:
            folder = Path(tmp)
            for label, items in rows.nodes.items():
                if not items:
                    continue
                file = folder / f"{label}.csv"
                header = [c for c, _ in node_columns(label, columns)]
                _write_csv(file, header, _object_rows(rows) if label == "Object" else items)
                # Free text may hold newlines inside quotes: only the serial reader
                # accepts them.
                conn.execute(f"COPY `{label}` FROM '{file}' (HEADER=true, PARALLEL=false)")
            for (kind, a, b), items in rows.rels.items():
                if not items:
                    continue
                pairs, props = REL_TABLES[kind]
                file = folder / f"{kind}_{a}_{b}.csv"
                _write_csv(file, ["from", "to", *[p for p, _ in props]], items,
                           plain=not props)
                options = "HEADER=true" + (f", from='{a}', to='{b}'" if len(pairs) > 1 else "")
                conn.execute(f"COPY `{kind}` FROM '{file}' ({options})")
    finally:
        conn.close()
        database.close()
    return rows.counts()


def _dicts(items: list[tuple], columns: list[str]) -> list[dict[str, Any]]:
    return [{c: (_naive_utc(v) if isinstance(v, datetime) else v) for c, v in zip(columns, row)}
            for row in items]


#: Up to this many rows, a change runs as one prepared statement per row: Ladybug plans
#: ``UNWIND $rows ... MATCH`` as a scan and join (15-40 ms for one row of a 100k-node
#: table) but a lookup by primary key with plain parameters takes about 1 ms.
ROW_BY_ROW = 200


def _each_or_unwind(conn: Any, single: str, unwound: str, rows: list[dict[str, Any]]) -> None:
    """Run ``single`` (parameters ``$name``) once per row, or ``unwound`` (``r.name`` of
    ``UNWIND $rows AS r``) once when there are many."""
    if not rows:
        return
    if len(rows) > ROW_BY_ROW:
        conn.execute(unwound, {"rows": rows})
        return
    for row in rows:  # the engine prepares the statement once and keeps it
        conn.execute(single, row)


def _unwind_nodes(conn: Any, label: str, items: list[tuple]) -> None:
    if not items:
        return
    columns = [c for c, _ in NODE_TABLES[label]]
    props = ", ".join(f"`{c}`: r.`{c}`" for c in columns)
    single = ", ".join(f"`{c}`: ${c}" for c in columns)
    _each_or_unwind(conn, f"CREATE (:`{label}` {{{single}}})",
                    f"UNWIND $rows AS r CREATE (:`{label}` {{{props}}})",
                    _dicts(items, columns))


def _unwind_rels(conn: Any, key: tuple[str, str, str], items: list[tuple]) -> None:
    kind, a, b = key
    if not items:
        return
    props = [p for p, _ in REL_TABLES[kind][1]]
    unwound = ("{" + ", ".join(f"`{p}`: r.`{p}`" for p in props) + "}") if props else ""
    single = ("{" + ", ".join(f"`{p}`: ${p}" for p in props) + "}") if props else ""
    _each_or_unwind(
        conn,
        f"MATCH (a:`{a}` {{id: $s}}), (b:`{b}` {{id: $t}}) CREATE (a)-[:`{kind}` {single}]->(b)",
        f"UNWIND $rows AS r MATCH (a:`{a}` {{id: r.s}}), (b:`{b}` {{id: r.t}}) "
        f"CREATE (a)-[:`{kind}` {unwound}]->(b)",
        _dicts(items, ["s", "t", *props]))


def _set_certainties(conn: Any, column: str, ids: np.ndarray, values: np.ndarray,
                     folder: Path) -> None:
    """Set an object property from arrays (few rows as a parameter, many from a file)."""
    if len(ids) <= ROW_BY_ROW:
        data = [{"id": int(i), "c": (None if v != v else float(v))}
                for i, v in zip(ids.tolist(), values.tolist())]
        _each_or_unwind(conn, f"MATCH (o:Object {{id: $id}}) SET o.`{column}` = $c", "", data)
        return
    file = folder / f"{column}.csv"
    lines = [f"{i},{'' if v != v else repr(v)}" for i, v in zip(ids.tolist(), values.tolist())]
    file.write_text("id,c\n" + "\n".join(lines) + "\n", encoding="utf-8")
    conn.execute(f"LOAD WITH HEADERS (id INT64, c DOUBLE) FROM '{file}' (HEADER=true) "
                 f"MATCH (o:Object {{id: id}}) SET o.`{column}` = c")


def _save_codes(snapshot: Path, object_ids: np.ndarray | None, codes: np.ndarray | None,
                certainties: dict[str, np.ndarray] | None, *, previous: Path | None = None,
                moved: bool = True) -> None:
    """Keep the objects' codes and certainties beside a snapshot, for its updates. An
    update links (or copies) the previous snapshot's files where nothing in them changed:
    the codes never do (a change to objects rebuilds); ``None`` arrays mean unchanged."""
    def keep(name: str, write) -> None:
        target = snapshot.with_name(snapshot.stem + name)
        source = None if previous is None else previous.with_name(previous.stem + name)
        if write is None or (source is not None and name == ".codes.npz"):
            assert source is not None
            try:
                os.link(source, target)
            except OSError:
                shutil.copyfile(source, target)
            return
        with open(target, "wb") as handle:
            write(handle)
    keep(".codes.npz", None if codes is None else lambda h: np.savez(
        h, object_ids=object_ids, codes=codes.astype(np.int32)))
    keep(".certainty.npz", None if certainties is None or not moved else lambda h: np.savez(
        h, **{f"c:{name}": values for name, values in certainties.items()}))


def _load_codes(snapshot: Path) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]] | None:
    try:
        with np.load(snapshot.with_name(snapshot.stem + ".codes.npz"),
                     allow_pickle=False) as data:
            object_ids, codes = data["object_ids"], data["codes"].astype(np.int64)
        with np.load(snapshot.with_name(snapshot.stem + ".certainty.npz"),
                     allow_pickle=False) as data:
            certainties = {k[2:]: data[k] for k in data.files if k.startswith("c:")}
        return object_ids, codes, certainties
    except (FileNotFoundError, ValueError, KeyError, OSError):
        return None


class Projection:
    """The projection of one store under ``root``.

    ``open_session`` opens a session on the store (a context manager); reads for a build
    run in one repeatable-read transaction, so a snapshot is consistent.
    """

    def __init__(self, root: Path, open_session: Callable[[], AbstractContextManager[Session]],
                 *, bound: ModelBound | None = None) -> None:
        self.root = Path(root)
        self.open_session = open_session
        self.bound = bound or ModelBound()
        self._cached: tuple[float, Manifest] | None = None

    # -- the manifest ------------------------------------------------------------------

    def manifest(self) -> Manifest | None:
        """The published manifest (re-read only when its file changed), or ``None``."""
        path = self.root / MANIFEST
        try:
            stamp = path.stat().st_mtime_ns
        except FileNotFoundError:
            return None
        if self._cached is not None and self._cached[0] == stamp:
            return self._cached[1]
        try:
            manifest = Manifest(**json.loads(path.read_text(encoding="utf-8")))
        except (FileNotFoundError, ValueError, TypeError):
            return None
        if not (self.root / manifest.file).exists():
            return None
        self._cached = (stamp, manifest)
        return manifest

    def _publish(self, manifest: Manifest) -> None:
        path = self.root / MANIFEST
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(asdict(manifest), indent=1), encoding="utf-8")
        os.replace(tmp, path)
        self._cleanup(keep={manifest.file})

    def _cleanup(self, keep: set[str]) -> None:
        """Remove snapshots but the current and the previous one (readers that opened the
        previous one keep their open file on POSIX; new readers take the current one)."""
        snapshots = sorted(p for p in self.root.glob("v*.lbug"))
        for path in snapshots[:-2]:
            if path.name not in keep:
                for extra in (path, path.with_name(path.name + ".wal"), *_kept_files(path)):
                    try:
                        extra.unlink()
                    except FileNotFoundError:
                        pass

    # -- keeping it current --------------------------------------------------------------

    def current(self, state: StoreState | None = None) -> Manifest:
        """The published snapshot if it reflects ``state`` (the store's state now, read
        when not given), else a new one built or updated to the store's state."""
        if state is None:
            with self.open_session() as session:
                state = store_state(session)
        manifest = self.manifest()
        if manifest is not None and manifest.digest == state.digest:
            return manifest
        return self.refresh()

    def refresh(self, *, full: bool = False) -> Manifest:
        """Bring the projection to the store's state: update the last snapshot when only
        actions, experiments or posteriors changed, else (or when ``full``) rebuild."""
        with self._build_lock():
            with self._snapshot_session() as session:
                state = store_state(session)
                manifest = self.manifest()
                if manifest is not None and manifest.digest == state.digest and not full:
                    return manifest  # another process built it while this one waited
                started = time.perf_counter()
                version = (manifest.version if manifest else 0) + 1
                target = self.root / f"v{version:06d}.lbug"
                for leftover in (target, target.with_name(target.name + ".wal")):
                    if leftover.exists():
                        leftover.unlink()  # from a build that crashed
                plan = None if full or manifest is None else self._delta(session, manifest, state)
                previous = None if manifest is None else self.root / manifest.file
                kept = None
                if plan is not None and plan["affordances"]:
                    # Certainties move with posteriors: the objects' codes are needed.
                    kept = _load_codes(previous)  # type: ignore[arg-type]
                elif plan is not None and all(f.exists() for f in _kept_files(previous)):  # type: ignore[arg-type]
                    kept = "linked"
                if plan is None or kept is None:
                    changes = {}
                    rows, codes = read_all(session, self.bound)
                    counts = write_snapshot(target, rows)
                    object_ids = np.array([o[0] for o in rows.nodes.get("Object", [])],
                                          dtype=np.int64)
                    _save_codes(target, object_ids, codes, rows.certainties)
                    kind, columns, models = "full", rows.certainty_columns, rows.models
                else:
                    assert manifest is not None
                    shutil.copyfile(self.root / manifest.file, target)
                    models, counts, changes = self._apply(target, session, manifest, plan,
                                                          kept)
                    kind, columns = "update", manifest.certainty_columns
                    models = {**manifest.models, **models}
                new = Manifest(version=version, digest=state.digest, file=target.name,
                               built_at=datetime.now(timezone.utc).isoformat(), kind=kind,
                               elapsed_ms=round((time.perf_counter() - started) * 1000, 2),
                               state=state.document(), certainty_columns=columns,
                               models=models, counts=counts, changes=changes)
                self._publish(new)
                self._cached = None
                return self.manifest() or new

    @contextmanager
    def _build_lock(self) -> Iterator[None]:
        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.root / ".lock", "a+") as handle:
            deadline = time.monotonic() + BUILD_WAIT_SECONDS
            while True:
                try:
                    fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    if time.monotonic() > deadline:
                        raise ProjectionBusy(
                            f"another process has been building the Cypher projection in "
                            f"{self.root} for over {BUILD_WAIT_SECONDS:.0f} s") from None
                    time.sleep(0.02)
            try:
                yield
            finally:
                fcntl.flock(handle, fcntl.LOCK_UN)

    @contextmanager
    def _snapshot_session(self) -> Iterator[Session]:
        with self.open_session() as session:
            bind = session.get_bind()
            if isinstance(bind, Engine) and bind.dialect.name == "postgresql":
                session.connection(execution_options={"isolation_level": "REPEATABLE READ"})
            try:
                yield session
            finally:
                session.rollback()

    # -- updating in place ---------------------------------------------------------------

    def _delta(self, session: Session, manifest: Manifest, state: StoreState
               ) -> dict[str, Any] | None:
        """What changed since ``manifest``, or ``None`` when only a rebuild will do."""
        old = manifest.state
        new = state.document()
        if old["structure"] != new["structure"]:
            return None
        old_beliefs = {b[0]: b for b in old["beliefs"]}
        new_beliefs = {b[0]: b for b in new["beliefs"]}
        if old_beliefs.keys() != new_beliefs.keys():
            return None
        affordances = sorted(b[1] for k, b in new_beliefs.items() if old_beliefs[k] != b)
        actions = self._changed(session, Action, old["actions"], new["actions"])
        experiments = self._changed(session, Experiment, old["experiments"],
                                    new["experiments"])
        if actions is None or experiments is None:
            return None
        old_action, old_experiment = old["actions"][1] or 0, old["experiments"][1] or 0
        edited = sorted(i for i in actions if i <= old_action)
        if edited:
            # Re-creating an edited action drops its RESULTED_IN: re-link those experiments.
            experiments |= set(session.scalars(select(Experiment.id).where(
                Experiment.action_id.in_(edited))))
        return {"actions": sorted(actions), "edited_actions": edited,
                "experiments": sorted(experiments),
                "edited_experiments": sorted(i for i in experiments if i <= old_experiment),
                "affordances": affordances}

    @staticmethod
    def _changed(session: Session, model: Any, old: list, new: list) -> set[int] | None:
        """Ids of rows added or changed since ``old`` (count, max id, latest change), or
        ``None`` when some were deleted (the counts do not add up)."""
        old_count, old_max, old_latest = old
        new_count = new[0]
        if old == new:
            return set()
        conditions = [model.id > (old_max or 0)]
        if old_latest is not None:
            conditions.append(model.updated_at > datetime.fromisoformat(old_latest) - OVERLAP)
        ids = set(session.scalars(select(model.id).where(or_(*conditions))))
        added = sum(1 for i in ids if i > (old_max or 0))
        if new_count != old_count + added:
            return None
        return ids

    def _apply(self, target: Path, session: Session, manifest: Manifest,
               plan: dict[str, Any],
               kept: tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]] | str
               ) -> tuple[dict[str, list[int]], dict[str, int], dict[str, int]]:
        """Re-write the changed actions, experiments and models in ``target`` (a copy of
        the last snapshot) and the certainties that moved; keep the new codes file."""
        rows = Rows()
        read_actions(session, rows, ids=plan["actions"])
        read_experiments(session, rows, ids=plan["experiments"])
        if isinstance(kept, tuple):
            object_ids, codes, certainties = kept
            certainties = dict(certainties)
        else:  # no posterior moved: the codes and certainties files are linked as they are
            object_ids = codes = certainties = None  # type: ignore[assignment]
        changed: dict[str, np.ndarray] = {}
        models: dict[str, list[int]] = {}
        if plan["affordances"]:
            loaded = loaded_beliefs(session, plan["affordances"])
            read_models(session, rows, self.bound, affordance_ids=plan["affordances"],
                        loaded=loaded)
            models = rows.models
            for name, values in certainties_of(loaded, codes).items():
                before = certainties.get(name)
                if before is None or len(before) != len(values):
                    moved = np.ones(len(values), dtype=bool)
                else:
                    moved = ~((values == before) | (np.isnan(values) & np.isnan(before)))
                changed[name] = moved
                certainties[name] = values
        database = open_database(target)
        conn = ladybug.Connection(database)
        try:
            self._write_changes(conn, rows, plan)
            with tempfile.TemporaryDirectory(prefix="akg-cypher-") as tmp:
                for name, moved in changed.items():
                    column = manifest.certainty_columns.get(name)
                    if column is not None and moved.any():
                        _set_certainties(conn, column, object_ids[moved],
                                         certainties[name][moved], Path(tmp))
        finally:
            conn.close()
            database.close()
        _save_codes(target, object_ids, codes, certainties,
                    previous=self.root / manifest.file,
                    moved=any(bool(m.any()) for m in changed.values()))
        changes = {"actions": len(rows.nodes.get("Action", [])),
                   "experiments": len(rows.nodes.get("Experiment", [])),
                   "models": len(rows.nodes.get("Model", [])) or sum(
                       v[0] for k, v in models.items()),
                   "certainties": int(sum(int(m.sum()) for m in changed.values()))}
        return models, {}, changes  # counted when asked (GET /cypher), not per update

    @staticmethod
    def _write_changes(conn: Any, rows: Rows, plan: dict[str, Any]) -> None:
        """Touch as few tables as the change needs: new actions and experiments are
        added; an edited action is re-created; an edited experiment gets its properties
        set and its USES and RESULTED_IN re-linked; models whose projected set is the
        same get their weights set, others are re-created."""
        # Rows re-read only because they fall in the overlap window are left alone: those
        # whose change time the snapshot already holds.
        unchanged: dict[str, set[int]] = {}
        for label, key in (("Action", "edited_actions"), ("Experiment", "edited_experiments")):
            ids = plan[key]
            held = dict(conn.execute(f"MATCH (n:`{label}`) WHERE n.id IN $ids "
                                     "RETURN n.id, n.updated_at", {"ids": ids}).get_all()) \
                if ids else {}
            at = [c for c, _ in NODE_TABLES[label]].index("updated_at")
            unchanged[label] = {r[0] for r in rows.nodes.get(label, [])
                                if r[0] in held and held[r[0]] == _naive_utc(r[at])}
        for label in ("Action", "Experiment"):
            rows.nodes[label] = [r for r in rows.nodes.get(label, [])
                                 if r[0] not in unchanged[label]]
        for key in list(rows.rels):
            if key[1] in unchanged:
                rows.rels[key] = [r for r in rows.rels[key] if r[0] not in unchanged[key[1]]]
        edited_actions = set(plan["edited_actions"]) - unchanged["Action"]
        edited_experiments = set(plan["edited_experiments"]) - unchanged["Experiment"]
        if edited_actions:
            conn.execute("MATCH (n:Action) WHERE n.id IN $ids DETACH DELETE n",
                         {"ids": sorted(edited_actions)})
        _unwind_nodes(conn, "Action", rows.nodes.get("Action", []))
        experiments = rows.nodes.get("Experiment", [])
        _unwind_nodes(conn, "Experiment", [e for e in experiments
                                           if e[0] not in edited_experiments])
        edited = [e for e in experiments if e[0] in edited_experiments]
        if edited:
            columns = [c for c, _ in NODE_TABLES["Experiment"]]
            unwound = ", ".join(f"n.`{c}` = r.`{c}`" for c in columns if c != "id")
            single = ", ".join(f"n.`{c}` = ${c}" for c in columns if c != "id")
            _each_or_unwind(conn, f"MATCH (n:Experiment {{id: $id}}) SET {single}",
                            f"UNWIND $rows AS r MATCH (n:Experiment {{id: r.id}}) SET {unwound}",
                            _dicts(edited, columns))
            for kind in ("USES", "RESULTED_IN"):
                conn.execute(f"MATCH (n:Experiment)-[r:`{kind}`]->() WHERE n.id IN $ids "
                             "DELETE r", {"ids": sorted(edited_experiments)})
        models = rows.nodes.get("Model", [])
        if plan["affordances"]:
            old = {r[0] for r in conn.execute(
                "MATCH (m:Model) WHERE m.affordance_id IN $ids RETURN m.id",
                {"ids": plan["affordances"]}).get_all()}
            same = old == {m[0] for m in models}
        else:
            same = True
        if same and models:
            weights = [{"id": s, "w": w} for s, _, w, _ in
                       rows.rels.get(("MODEL_OF", "Model", "Affordance"), [])]
            _each_or_unwind(conn, "MATCH (m:Model {id: $id})-[e:MODEL_OF]->() SET e.weight = $w",
                            "UNWIND $rows AS r MATCH (m:Model {id: r.id})-[e:MODEL_OF]->() "
                            "SET e.weight = r.w", weights)
        elif plan["affordances"]:
            conn.execute("MATCH (m:Model) WHERE m.affordance_id IN $ids DETACH DELETE m",
                         {"ids": plan["affordances"]})
            _unwind_nodes(conn, "Model", models)
        for (kind, a, b), items in rows.rels.items():
            if a == "Model" and same:
                continue  # kept, weights set above
            if a == "Experiment" and kind not in ("USES", "RESULTED_IN"):
                items = [i for i in items if i[0] not in edited_experiments]
            _unwind_rels(conn, (kind, a, b), items)


def _kept_files(snapshot: Path) -> list[Path]:
    return [snapshot.with_name(snapshot.stem + name) for name in (".codes.npz",
                                                                  ".certainty.npz")]


def count_tables(conn: Any) -> dict[str, int]:
    """Nodes per label and relationships per type in an open database."""
    out = {}
    for label in NODE_TABLES:
        out[label] = conn.execute(f"MATCH (n:`{label}`) RETURN count(n)").get_next()[0]
    for kind in REL_TABLES:
        out[kind] = conn.execute(f"MATCH ()-[r:`{kind}`]->() RETURN count(r)").get_next()[0]
    return out
