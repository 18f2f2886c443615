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
import numpy as np
from sqlalchemy import or_, select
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
from graph.cypher.changes import set_certainty_columns, write_changes
from graph.cypher.codes import kept_files, load_codes, save_codes
from graph.cypher.snapshot import open_database, write_snapshot
from graph.db import read_one_snapshot
from graph.models import Action, Experiment

__all__ = ["Manifest", "Projection", "ProjectionBusy", "OVERLAP"]

MANIFEST = "manifest.json"
#: Changes stamped this long before the latest one seen are fetched again on an update: a
#: transaction may commit after a later one it overlapped (re-applying is harmless). The
#: service's writers commit within milliseconds of stamping a row; a change whose commit
#: lagged longer than this behind a later one would wait for the next rebuild.
OVERLAP = timedelta(seconds=10)
#: An update leaves its changes in the snapshot's write-ahead log up to this size, and
#: checkpoints them into the file beyond it. Each open of a snapshot replays its log: the
#: builder's next update at about 230 ms per MB, a reader at about 65 ms per MB; a
#: checkpoint costs 70-150 ms once. At 128 kB an open replays for at most ~30 ms, and
#: a claim or a small outcome (a few kB) skips the checkpoint.
WAL_LIMIT = 128 * 1024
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
    #: An update's size: objects whose certainty moved, actions, experiments, models.
    changes: dict[str, int] = field(default_factory=dict)

    @property
    def as_of(self) -> dict[str, Any]:
        """What an answer says it reflects."""
        return {"version": self.version, "store": self.digest, "built_at": self.built_at}


class Projection:
    """The projection of one store under ``root``.

    ``open_session`` opens a session on the store (a context manager); reads for a build
    run in one repeatable-read transaction, so a snapshot is consistent.
    """

    def __init__(self, root: Path, open_session: Callable[[], AbstractContextManager[Session]],
                 *, bound: ModelBound | None = None, wal_limit: int = WAL_LIMIT) -> None:
        self.root = Path(root)
        self.open_session = open_session
        self.bound = bound or ModelBound()
        self.wal_limit = wal_limit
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
                for extra in (path, path.with_name(path.name + ".wal"), *kept_files(path)):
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
                    kept = load_codes(previous)  # type: ignore[arg-type]
                elif plan is not None and all(f.exists() for f in kept_files(previous)):  # type: ignore[arg-type]
                    kept = "linked"
                if plan is None or kept is None:
                    changes = {}
                    rows, codes = read_all(session, self.bound)
                    counts = write_snapshot(target, rows)
                    object_ids = np.array([o[0] for o in rows.nodes.get("Object", [])],
                                          dtype=np.int64)
                    save_codes(target, object_ids, codes, rows.certainties)
                    kind, columns, models = "full", rows.certainty_columns, rows.models
                else:
                    assert manifest is not None
                    shutil.copyfile(self.root / manifest.file, target)
                    wal = (self.root / manifest.file).with_name(manifest.file + ".wal")
                    if wal.exists():  # changes of earlier updates not yet checkpointed
                        shutil.copyfile(wal, target.with_name(target.name + ".wal"))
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
            read_one_snapshot(session)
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
            # The changed beliefs' certainties, and those of the affordances presupposing
            # them (a carry outcome moves every place certainty).
            every = loaded_beliefs(session, None)
            moving = {n: e for n, e in every.items()
                      if n in loaded or e.belief.presupposes in loaded}
            for name, values in certainties_of(moving, codes, every).items():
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
            # A small change stays in the snapshot's write-ahead log, which readers replay
            # when they open it; a checkpoint is paid once the log grows past wal_limit.
            conn.execute("CALL force_checkpoint_on_close=false")
            write_changes(conn, rows, plan)
            with tempfile.TemporaryDirectory(prefix="akg-cypher-") as tmp:
                # Every column that moved, for the objects where any did (a value that
                # did not move is written again as it was).
                columns = {n: c for n, c in manifest.certainty_columns.items()
                           if n in changed and changed[n].any()}
                if columns:
                    moved = np.logical_or.reduce([changed[n] for n in columns])
                    set_certainty_columns(
                        conn, object_ids[moved],
                        {c: certainties[n][moved] for n, c in columns.items()}, Path(tmp))
            log = target.with_name(target.name + ".wal")
            if log.exists() and log.stat().st_size > self.wal_limit:
                conn.execute("CHECKPOINT")
        finally:
            conn.close()
            database.close()
        save_codes(target, object_ids, codes, certainties,
                    previous=self.root / manifest.file,
                    moved=any(bool(m.any()) for m in changed.values()))
        changes = {"actions": len(rows.nodes.get("Action", [])),
                   "experiments": len(rows.nodes.get("Experiment", [])),
                   "models": len(rows.nodes.get("Model", [])) or sum(
                       v[0] for k, v in models.items()),
                   "certainties": int(sum(int(m.sum()) for m in changed.values()))}
        return models, {}, changes  # counted when asked (GET /cypher), not per update
