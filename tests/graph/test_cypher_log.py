"""An update leaves a small change in the snapshot's write-ahead log and checkpoints a
large one: readers that open the snapshot later (another process, a restart) see every
change either way, and the next update carries the log forward."""

from __future__ import annotations

import pytest

from pathlib import Path

from graph.cypher.build import Projection
from graph.cypher.pool import QueryPool
from graph.cypher.query import Reader

pytestmark = pytest.mark.dialect


def _log(root: Path, manifest) -> Path:
    return root / (manifest.file + ".wal")


#: A worker opens a snapshot afresh for every other projection it is asked about.
_POOL = QueryPool(1)


def _claim(client) -> int:
    [proposal] = client.post("/experiments/select", json={
        "environment": "toy", "affordances": ["carry"]}).json()
    claimed = client.post(f"/experiments/{proposal['id']}/claim", json={"actor": "pr2"})
    assert claimed.status_code == 200, claimed.text
    return proposal["id"]


def _status(root: Path, sessions, experiment: int) -> list:
    """What a reader that opens the published snapshot afresh sees of ``experiment``."""
    reader = Reader(Projection(root, sessions), _POOL)
    try:
        return reader.run("MATCH (x:Experiment {id: $id}) RETURN x.status",
                          {"id": experiment}).rows
    finally:
        reader.close()


def test_small_changes_stay_in_the_log_and_large_ones_are_checkpointed(client, sessions,
                                                                       tmp_path):
    assert client.post("/hypotheses/generate", json={}).status_code == 200
    root = tmp_path / "projection"
    logged = Projection(root, sessions)
    base = logged.refresh(full=True)
    assert base.kind == "full" and not _log(root, base).exists()

    first = _claim(client)
    one = logged.current()
    assert one.kind == "update" and _log(root, one).exists()  # a claim: a few kB
    assert _status(root, sessions, first) == [["claimed"]]

    second = _claim(client)
    two = logged.current()
    assert two.kind == "update" and two.version == one.version + 1
    # The second update started from the first one's file and log: both claims are seen.
    assert _status(root, sessions, first) == [["claimed"]]
    assert _status(root, sessions, second) == [["claimed"]]

    # Past the limit (here: any log), the change is checkpointed into the file.
    strict = Projection(root, sessions, wal_limit=0)
    outcome = client.post(f"/experiments/{first}/outcome",
                          json={"actor": "pr2", "success": True})
    assert outcome.status_code == 200, outcome.text
    three = strict.current()
    assert three.kind == "update" and not _log(root, three).exists()
    assert _status(root, sessions, first) == [["done"]]
    assert _status(root, sessions, second) == [["claimed"]]
    # Snapshots older than the previous one go, with their logs.
    assert not (root / base.file).exists() and not _log(root, one).exists()
