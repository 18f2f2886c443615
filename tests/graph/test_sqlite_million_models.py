"""SQLite under a million-model write: a pool of 2^20 models stored in one transaction
while readers keep reading. Reports the write-ahead log's growth per transaction and the
readers' p99; readers never see "database is locked" (WAL: they read the last committed
state while the writer writes)."""

from __future__ import annotations

import statistics
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import select, text
from sqlalchemy.exc import OperationalError
from sqlalchemy.orm import sessionmaker

from app.config import PROJECT_ROOT
from app.migrate import upgrade
from app.services.bundled_data import load_bundled_data
from graph.db import make_engine
from graph.learning_store import save_belief, universe_of
from graph.models import Affordance, Model
from graph.repositories.property_schema import list_categories
from learning.belief import RoleBelief
from learning.generation import PoolCounts, superset_space
from learning.pools import AffordanceBelief

pytestmark = pytest.mark.slow

#: Salient values per category whose subsets make 2^20 = 1,048,576 models; the second
#: pool is another one of the same size (a stored pool that did not change is kept).
SALIENT = ((2, 2, 3, 3, 2, 3, 2, 3), (2, 2, 1, 4, 2, 3, 2, 4))


def _wal(path: Path) -> int:
    wal = path.with_name(path.name + "-wal")
    return wal.stat().st_size if wal.exists() else 0


def test_readers_keep_reading_while_a_million_models_are_written(tmp_path):
    path = tmp_path / "akg.db"
    engine = make_engine(f"sqlite:///{path}")
    upgrade(engine)
    sessions = sessionmaker(bind=engine)
    with sessions() as session:
        load_bundled_data(session=session, data_dir=PROJECT_ROOT / "data")
        universe = universe_of(list_categories(session))
        carry = session.scalars(select(Affordance).where(Affordance.name == "carry")).one()
        spaces = [superset_space(universe, [(1 << k) - 1 for k in salient])
                  for salient in SALIENT]
    assert [s.size for s in spaces] == [1 << 20, 1 << 20]

    stop = threading.Event()
    latencies: list[float] = []
    errors: list[str] = []

    def reader() -> None:
        own = make_engine(f"sqlite:///{path}")
        try:
            while not stop.is_set():
                started = time.perf_counter()
                try:
                    with own.connect() as connection:
                        connection.execute(text("SELECT id, version FROM belief")).all()
                        connection.execute(text("SELECT count(*) FROM pool")).scalar()
                except OperationalError as error:
                    errors.append(str(error.orig))
                latencies.append(time.perf_counter() - started)
                time.sleep(0.005)
        finally:
            own.dispose()

    threads = [threading.Thread(target=reader) for _ in range(2)]
    for thread in threads:
        thread.start()
    growth = []
    try:
        time.sleep(0.2)
        quiet = list(latencies)
        for space in spaces:  # two transactions of a million models each
            with engine.connect() as connection:  # an empty log: what follows is this one's
                connection.exec_driver_sql("PRAGMA wal_checkpoint(TRUNCATE)")
            before = _wal(path)
            with sessions() as session:
                belief = AffordanceBelief(
                    "carry", ("tool",), universe,
                    {"tool": PoolCounts(2 ** 52, space.size, space.size)},
                    single=RoleBelief(space, 0.05))
                started = time.perf_counter()
                save_belief(session, affordance_id=carry.id, belief=belief, threshold=0.2,
                            evidence=0)
                session.commit()
                seconds = time.perf_counter() - started
            growth.append((_wal(path) - before, seconds))
        time.sleep(0.2)
    finally:
        stop.set()
        for thread in threads:
            thread.join(timeout=30)

    with sessions() as session:
        assert session.scalar(select(Model.id).order_by(Model.id.desc()).limit(1)) is not None
        assert session.execute(text("SELECT count(*) FROM model")).scalar() == 1 << 20
    engine.dispose()
    assert errors == []  # never "database is locked"
    during = latencies[len(quiet):]
    assert len(during) >= 20
    p99 = float(np.percentile(np.array(during) * 1000, 99))
    quiet_p99 = float(np.percentile(np.array(quiet) * 1000, 99)) if quiet else float("nan")
    print(f"\n1,048,576-model pool stored twice on SQLite: write {growth[0][1]:.1f} s and "
          f"{growth[1][1]:.1f} s; WAL grew {growth[0][0] / 2**20:.1f} MB and "
          f"{growth[1][0] / 2**20:.1f} MB; reader p99 {p99:.1f} ms during the writes "
          f"({quiet_p99:.1f} ms before), median {statistics.median(during) * 1000:.1f} ms, "
          f"{len(during)} reads, 0 locked")
