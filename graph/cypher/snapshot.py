"""Writing a whole snapshot of the projection: a Ladybug database created from the rows
by bulk ``COPY`` of CSV files, and counting what one holds."""

from __future__ import annotations

import csv
import tempfile
from collections.abc import Iterable, Iterator
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import ladybug

from graph.cypher.extract import Rows
from graph.cypher.schema import NODE_TABLES, REL_TABLES, ddl, node_columns

__all__ = ["open_database", "write_snapshot", "count_tables", "BUFFER_POOL_BYTES",
           "naive_utc", "write_csv"]

#: Ladybug's page cache per open database. Its default, 80 % of the machine's memory, is
#: reserved at every open and costs more than a small update itself; a snapshot of a
#: million relationships takes about 20 MB, and pages beyond the cache are read again.
BUFFER_POOL_BYTES = 512 * 1024 * 1024


def open_database(path: Path | str, *, read_only: bool = False) -> Any:
    """A Ladybug database at ``path`` with akg's settings."""
    return ladybug.Database(str(path), read_only=read_only, buffer_pool_size=BUFFER_POOL_BYTES)


def naive_utc(value: datetime) -> datetime:
    if value.tzinfo is not None:
        value = value.astimezone(timezone.utc).replace(tzinfo=None)
    return value


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, datetime):
        return naive_utc(value).isoformat(sep=" ")
    if isinstance(value, list):
        return "[" + ",".join(str(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return value


def write_csv(path: Path, header: list[str], rows: Iterable[Iterable[Any]], *,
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
                write_csv(file, header, _object_rows(rows) if label == "Object" else items)
                # Free text may hold newlines inside quotes: only the serial reader
                # accepts them.
                conn.execute(f"COPY `{label}` FROM '{file}' (HEADER=true, PARALLEL=false)")
            for (kind, a, b), items in rows.rels.items():
                if not items:
                    continue
                pairs, props = REL_TABLES[kind]
                file = folder / f"{kind}_{a}_{b}.csv"
                write_csv(file, ["from", "to", *[p for p, _ in props]], items,
                           plain=not props)
                options = "HEADER=true" + (f", from='{a}', to='{b}'" if len(pairs) > 1 else "")
                conn.execute(f"COPY `{kind}` FROM '{file}' ({options})")
    finally:
        conn.close()
        database.close()
    return rows.counts()


def count_tables(conn: Any) -> dict[str, int]:
    """Nodes per label and relationships per type in an open database."""
    out = {}
    for label in NODE_TABLES:
        out[label] = conn.execute(f"MATCH (n:`{label}`) RETURN count(n)").get_next()[0]
    for kind in REL_TABLES:
        out[kind] = conn.execute(f"MATCH ()-[r:`{kind}`]->() RETURN count(r)").get_next()[0]
    return out
