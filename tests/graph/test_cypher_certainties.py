"""Certainty columns written into a projection snapshot: one pass for several columns
(the carry outcome that moves carry's, place's, stack's and insert's certainties) sets
the same values as one pass per column, NaN as null, and leaves other objects alone."""

from __future__ import annotations

import ladybug
import numpy as np
import pytest

from graph.cypher.changes import ROW_BY_ROW, set_certainties, set_certainty_columns
from graph.cypher.schema import ddl
from graph.cypher.snapshot import open_database

COLUMNS = ["certainty_carry", "certainty_place", "certainty_stack"]
N = ROW_BY_ROW * 2 + 7  # enough rows for the file path


def _snapshot(path):
    database = open_database(path)
    conn = ladybug.Connection(database)
    for statement in ddl(COLUMNS):
        conn.execute(statement)
    conn.execute("UNWIND $ids AS i CREATE (:Object {id: i, name: 'o' + CAST(i AS STRING)})",
                 {"ids": list(range(1, N + 1))})
    return database, conn


def _read(conn):
    rows = conn.execute("MATCH (o:Object) RETURN o.id, " + ", ".join(
        f"o.`{c}`" for c in COLUMNS) + " ORDER BY o.id").get_all()
    return {r[0]: tuple(r[1:]) for r in rows}


@pytest.mark.parametrize("count", [ROW_BY_ROW // 2, N - 3])
def test_one_pass_for_several_columns_sets_what_one_pass_per_column_sets(tmp_path, count):
    rng = np.random.default_rng(1)
    ids = np.sort(rng.choice(np.arange(1, N + 1), size=count, replace=False))
    values = {c: rng.random(count) for c in COLUMNS}
    values["certainty_place"][::5] = np.nan
    answers = []
    for way in ("together", "apart"):
        database, conn = _snapshot(tmp_path / f"{way}-{count}.lbug")
        try:
            if way == "together":
                set_certainty_columns(conn, ids, values, tmp_path)
            else:
                for column, column_values in values.items():
                    set_certainties(conn, column, ids, column_values, tmp_path)
            answers.append(_read(conn))
        finally:
            conn.close()
            database.close()
    together, apart = answers
    assert together == apart
    chosen = set(ids.tolist())
    for i, row in together.items():
        if i not in chosen:
            assert row == (None, None, None)
    k = int(ids[5])
    assert together[k][1] is None  # NaN is written as null
    assert together[int(ids[1])][0] == pytest.approx(values["certainty_carry"][1])
