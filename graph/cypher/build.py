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
from collections.abc import Callable
from contextlib import AbstractContextManager, contextmanager
from dataclasses import asdict, dataclass, field
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any, Iterator

import ladybug
from sqlalchemy import Engine, or_, select
from sqlalchemy.orm import Session

from graph.cypher.extract import (
    ModelBound,
    Rows,
    StoreState,
    read_actions,
    read_all,
    read_certainties,
    read_experiments,
    read_models,
    store_state,
)
from graph.cypher.schema import NODE_TABLES, REL_TABLES, ddl, node_columns
from graph.models import Action, Experiment

__all__ = ["Manifest", "Projection", "ProjectionBusy", "write_snapshot"]

MANIFEST = "manifest.json"
#: Changes stamped this long before the latest one seen are fetched again on an update:
#: a transaction may commit after a later one it overlapped (re-applying is harmless).
OVERLAP = timedelta(minutes=5)
#: How long a process waits for another one's build before giving up.
BUILD_WAIT_SECONDS = 120.0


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


def _copy_nodes(conn: Any, folder: Path, label: str, items: list[dict[str, Any]],
                columns: list[tuple[str, str]]) -> None:
    if not items:
        return
    path = folder / f"{label}.csv"
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow([c for c, _ in columns])
        for item in items:
            writer.writerow([_csv_value(item.get(c)) for c, _ in columns])
    # Free text may hold newlines inside quotes, which only the serial reader accepts.
    conn.execute(f"COPY `{label}` FROM '{path}' (HEADER=true, PARALLEL=false)")


def _copy_rels(conn: Any, folder: Path, kind: str,
               items: list[tuple[str, int, str, int, dict[str, Any]]]) -> None:
    pairs, props = REL_TABLES[kind]
    for a, b in pairs:
        chosen = [i for i in items if i[0] == a and i[2] == b]
        if not chosen:
            continue
        path = folder / f"{kind}_{a}_{b}.csv"
        with open(path, "w", newline="", encoding="utf-8") as f:
            writer = csv.writer(f)
            writer.writerow(["from", "to", *[p for p, _ in props]])
            for _, start, _, end, values in chosen:
                writer.writerow([start, end, *[_csv_value(values.get(p)) for p, _ in props]])
        options = "HEADER=true" + (f", from='{a}', to='{b}'" if len(pairs) > 1 else "")
        conn.execute(f"COPY `{kind}` FROM '{path}' ({options})")


def write_snapshot(path: Path, rows: Rows) -> dict[str, int]:
    """Create a Ladybug database at ``path`` holding ``rows`` (bulk COPY from CSV);
    returns the number of nodes and relationships per table."""
    database = ladybug.Database(str(path))
    conn = ladybug.Connection(database)
    try:
        columns = list(rows.certainty_columns.values())
        for statement in ddl(columns):
            conn.execute(statement)
        with tempfile.TemporaryDirectory(prefix="akg-cypher-") as tmp:
            folder = Path(tmp)
            for label, items in rows.nodes.items():
                _copy_nodes(conn, folder, label, items, node_columns(label, columns))
            for kind, items in rows.rels.items():
                _copy_rels(conn, folder, kind, items)
    finally:
        conn.close()
        database.close()
    counts = {label: len(items) for label, items in rows.nodes.items()}
    counts.update({kind: len(items) for kind, items in rows.rels.items()})
    return counts


def _unwind_nodes(conn: Any, label: str, items: list[dict[str, Any]],
                  columns: list[tuple[str, str]]) -> None:
    if not items:
        return
    props = ", ".join(f"`{c}`: r.`{c}`" for c, _ in columns)
    data = [{c: (_naive_utc(v) if isinstance(v := item.get(c), datetime) else v)
             for c, _ in columns} for item in items]
    conn.execute(f"UNWIND $rows AS r CREATE (:`{label}` {{{props}}})", {"rows": data})


def _unwind_rels(conn: Any, kind: str,
                 items: list[tuple[str, int, str, int, dict[str, Any]]]) -> None:
    pairs, props = REL_TABLES[kind]
    for a, b in pairs:
        chosen = [{"s": s, "t": t, **values} for la, s, lb, t, values in items
                  if la == a and lb == b]
        if not chosen:
            continue
        setter = ("{" + ", ".join(f"`{p}`: r.`{p}`" for p, _ in props) + "}") if props else ""
        conn.execute(f"UNWIND $rows AS r MATCH (a:`{a}` {{id: r.s}}), (b:`{b}` {{id: r.t}}) "
                     f"CREATE (a)-[:`{kind}` {setter}]->(b)", {"rows": chosen})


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
                for extra in (path, path.with_name(path.name + ".wal")):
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
                if plan is None:
                    rows = read_all(session, self.bound)
                    counts = write_snapshot(target, rows)
                    kind, columns, models = "full", rows.certainty_columns, rows.models
                else:
                    shutil.copyfile(self.root / manifest.file, target)
                    models, counts = self._apply(target, session, manifest, plan)
                    kind, columns = "update", manifest.certainty_columns
                    models = {**manifest.models, **models}
                new = Manifest(version=version, digest=state.digest, file=target.name,
                               built_at=datetime.now(timezone.utc).isoformat(), kind=kind,
                               elapsed_ms=round((time.perf_counter() - started) * 1000, 2),
                               state=state.document(), certainty_columns=columns,
                               models=models, counts=counts)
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
        if actions:
            # Re-creating an action drops its RESULTED_IN: re-create those experiments too.
            experiments |= set(session.scalars(select(Experiment.id).where(
                Experiment.action_id.in_(sorted(actions)))))
        return {"actions": sorted(actions), "experiments": sorted(experiments),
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
               plan: dict[str, Any]) -> tuple[dict[str, list[int]], dict[str, int]]:
        rows = Rows()
        read_actions(session, rows, ids=plan["actions"])
        read_experiments(session, rows, ids=plan["experiments"])
        models: dict[str, list[int]] = {}
        certainties: dict[str, dict[int, float | None]] = {}
        if plan["affordances"]:
            read_models(session, rows, self.bound, affordance_ids=plan["affordances"])
            models = rows.models
            certainties = read_certainties(session, affordance_ids=plan["affordances"])
        columns = list(manifest.certainty_columns.values())
        database = ladybug.Database(str(target))
        conn = ladybug.Connection(database)
        try:
            for label, key, ids in (("Action", "id", plan["actions"]),
                                    ("Experiment", "id", plan["experiments"]),
                                    ("Model", "affordance_id", plan["affordances"])):
                if ids:
                    conn.execute(f"MATCH (n:`{label}`) WHERE n.{key} IN $ids DETACH DELETE n",
                                 {"ids": ids})
            for label, items in rows.nodes.items():
                _unwind_nodes(conn, label, items, node_columns(label, columns))
            for kind, items in rows.rels.items():
                _unwind_rels(conn, kind, items)
            for name, values in certainties.items():
                column = manifest.certainty_columns.get(name)
                if column is None:
                    continue
                data = [{"id": k, "c": v} for k, v in values.items()]
                conn.execute(f"UNWIND $rows AS r MATCH (o:Object {{id: r.id}}) "
                             f"SET o.`{column}` = r.c", {"rows": data})
            counts = _counts(conn)
        finally:
            conn.close()
            database.close()
        return models, counts


def _counts(conn: Any) -> dict[str, int]:
    """Nodes per label and relationships per type in an open database."""
    out = {}
    for label in NODE_TABLES:
        out[label] = conn.execute(f"MATCH (n:`{label}`) RETURN count(n)").get_next()[0]
    for kind in REL_TABLES:
        out[kind] = conn.execute(f"MATCH ()-[r:`{kind}`]->() RETURN count(r)").get_next()[0]
    return out
