"""akg's own JSON: every table of the store, complete and restorable.

The document is written one row per line, table by table in foreign-key order, as the
rows are read (a server-side cursor on PostgreSQL): a large store streams out without
being held in memory. Layout::

    {"format": "akg", "version": 1, "schema": "0010",
     "tables": [
    {"table": "environment", "columns": ["id", "name", ...], "rows": [
    [1, "toy", ...],
    ...
    ]},
    ...
    ]}

Values are JSON: timestamps as ISO 8601 (UTC), binary columns (posteriors, PNG
snapshots) as base64, JSON columns as they are. ``model`` rows, one per model and
numbering a million for a large pool, are written as runs of consecutive ids
(``[pool_id, first_id, first_flat_index, count]``). Importing restores every row with its
id into an empty store and moves PostgreSQL's sequences past them, so exporting again
gives the same document.
"""

from __future__ import annotations

import base64
import json
from collections.abc import Iterable, Iterator
from datetime import datetime
from typing import IO, Any

from sqlalchemy import LargeBinary, Table, delete, func, insert, select, text
from sqlalchemy.orm import Session

from graph.errors import ImportRejected, NodeInUse
from graph.models import Base, Model
from graph.types import UTCDateTime

__all__ = ["FORMAT", "VERSION", "export_store", "import_store", "ImportRejected",
           "schema_revision"]

FORMAT = "akg"
VERSION = 1
#: Tables whose rows are not knowledge: kept out of an export (API keys are credentials
#: of one deployment: a restored store gets its own).
SKIPPED = ("alembic_version", "api_key")
#: Columns kept out of an export, by table: references into skipped tables.
OMITTED = {"run": ("api_key_id",)}
#: Tables a migration seeds with their one row: an import replaces it.
SEEDED = ("schema_revision",)
_BATCH = 5_000


def _tables() -> list[Table]:
    return [t for t in Base.metadata.sorted_tables if t.name not in SKIPPED]


def schema_revision(session: Session) -> str | None:
    """The Alembic revision the store is migrated to."""
    try:
        return session.execute(text("SELECT version_num FROM alembic_version")).scalar()
    except Exception:  # not migrated through Alembic (a test's metadata.create_all)
        session.rollback()
        return None


def _encoder(column: Any):
    kind = column.type
    if isinstance(kind, LargeBinary):
        return lambda v: None if v is None else base64.b64encode(v).decode()
    if isinstance(kind, UTCDateTime):
        return lambda v: None if v is None else v.isoformat()
    return lambda v: v


def _decoder(column: Any):
    kind = column.type
    if isinstance(kind, LargeBinary):
        return lambda v: None if v is None else base64.b64decode(v)
    if isinstance(kind, UTCDateTime):
        return lambda v: None if v is None else datetime.fromisoformat(v)
    return lambda v: v


def _dump(value: Any) -> str:
    return json.dumps(value, ensure_ascii=False, sort_keys=True, separators=(",", ":"),
                      allow_nan=False)


def export_store(session: Session) -> Iterator[str]:
    """The store as akg JSON, in chunks of text (read in the caller's transaction)."""
    yield _dump({"format": FORMAT, "version": VERSION,
                 "schema": schema_revision(session)})[:-1] + ',"tables":[\n'
    for n, table in enumerate(_tables()):
        if table.name == Model.__tablename__:
            columns = ["pool_id", "first_id", "first_flat_index", "count"]
            rows: Iterable[list[Any]] = _model_runs(session)
        else:
            kept = [c for c in table.columns if c.name not in OMITTED.get(table.name, ())]
            columns = [c.name for c in kept]
            encoders = [_encoder(c) for c in kept]
            order = list(table.primary_key.columns)
            result = session.execute(select(*kept).order_by(*order)
                                     .execution_options(stream_results=True,
                                                        yield_per=_BATCH))
            rows = ([e(v) for e, v in zip(encoders, row)] for row in result)
        yield ("," if n else "") + _dump({"table": table.name, "columns": columns})[:-1] \
            + ',"rows":[\n'
        first = True
        for row in rows:
            yield ("" if first else ",\n") + _dump(row)
            first = False
        yield "\n]}\n"
    yield "]}\n"


def _model_runs(session: Session) -> Iterator[list[int]]:
    """Model rows as runs ``[pool_id, first_id, first_flat_index, count]`` of rows whose
    id and flat index both rise by one."""
    result = session.execute(select(Model.pool_id, Model.id, Model.flat_index)
                             .order_by(Model.id)
                             .execution_options(stream_results=True, yield_per=50_000))
    run: list[int] | None = None
    for pool_id, model_id, flat in result:
        if run is not None and pool_id == run[0] and model_id == run[1] + run[3] \
                and flat == run[2] + run[3]:
            run[3] += 1
            continue
        if run is not None:
            yield run
        run = [pool_id, model_id, flat, 1]
    if run is not None:
        yield run


def _empty(session: Session) -> list[str]:
    """Tables of the store that hold rows (an import needs none)."""
    held = []
    for table in _tables():
        if table.name in SEEDED:
            continue
        if session.execute(select(func.count()).select_from(table)).scalar():
            held.append(table.name)
    return held


class _Layout(Exception):
    """The text does not follow the export's one-row-per-line layout."""


def _streamed(lines: Iterator[str]) -> tuple[dict[str, Any], Iterator[tuple[dict, Iterator]]]:
    """The header and, lazily, ``(table entry, rows)`` of a document in the layout
    :func:`export_store` writes, read line by line (``_Layout`` when it is not)."""
    def parse(text: str) -> Any:
        try:
            return json.loads(text)
        except ValueError:
            raise _Layout from None

    first = next(lines, "")
    if not first.rstrip().endswith('"tables":['):
        raise _Layout
    header = parse(first.rstrip()[:-len('"tables":[')].rstrip().rstrip(",") + "}")

    def tables() -> Iterator[tuple[dict, Iterator]]:
        for line in lines:
            line = line.strip()
            if not line:
                continue
            if line == "]}":
                return
            line = line.lstrip(",")
            if not line.endswith('"rows":['):
                raise _Layout
            entry = parse(line[:-len(',"rows":[')] + "}")
            yield entry, rows()

    def rows() -> Iterator[list[Any]]:
        for line in lines:
            line = line.strip()
            if not line:
                continue  # an empty table's rows
            if line == "]}":
                return
            yield parse(line.rstrip(","))
        raise _Layout

    return header, tables()


def _whole(text: str) -> tuple[dict[str, Any], Iterator[tuple[dict, Iterator]]]:
    try:
        document = json.loads(text)
    except ValueError as error:
        raise ImportRejected(f"Not JSON: {error}", field="body") from None
    if not isinstance(document, dict):
        raise ImportRejected("Not an akg export: its 'format' is not 'akg'.", field="format")
    entries = document.get("tables")
    if not isinstance(entries, list):
        entries = None
    header = {k: v for k, v in document.items() if k != "tables"}
    header["_tables_ok"] = entries is not None
    return header, iter([] if entries is None else [
        (e, iter(e.get("rows") if isinstance(e, dict) and isinstance(e.get("rows"), list)
                 else [None])) for e in entries])


def import_store(session: Session, source: IO[str] | IO[bytes] | str) -> dict[str, int]:
    """Restore an akg JSON export into this (empty) store; returns rows per table. The
    caller commits; on any error nothing is written (the caller rolls back).

    A document in the export's own layout (one row per line) is read as it streams, so
    a large store is restored without holding the document in memory; any other JSON
    (pretty-printed, edited) is parsed whole."""
    if isinstance(source, str):
        text_lines: Iterator[str] = iter(source.splitlines())
        rewind = lambda: source  # noqa: E731
    else:
        if hasattr(source, "seek"):
            source.seek(0)
        raw = source
        text_lines = (line.decode("utf-8") if isinstance(line, bytes) else line for line in raw)

        def rewind() -> str:
            raw.seek(0)
            data = raw.read()
            return data.decode("utf-8") if isinstance(data, bytes) else data
    try:
        header, entries = _streamed(text_lines)
        streamed = True
    except (_Layout, UnicodeDecodeError):
        header, entries = _whole(rewind())
        streamed = False
    _check_header(session, header)
    tables = {t.name: t for t in _tables()}
    counts: dict[str, int] = {}
    try:
        for i, (entry, rows) in enumerate(entries):
            counts.update(_restore_table(session, tables, i, entry, rows))
    except _Layout:
        if not streamed:
            raise
        # The layout broke part way (the caller rolls back what was written).
        raise ImportRejected("The document breaks the export's layout part way; import "
                             "the file as exported, or as plain JSON.", field="body") from None
    session.flush()
    _advance_sequences(session)
    return counts


def _check_header(session: Session, header: dict[str, Any]) -> None:
    if header.get("format") != FORMAT:
        raise ImportRejected("Not an akg export: its 'format' is not 'akg'.", field="format")
    if header.get("version") != VERSION:
        raise ImportRejected(f"Export format version {header.get('version')!r}; this akg "
                             f"reads version {VERSION}.", field="version")
    ours = schema_revision(session)
    if header.get("schema") != ours:
        raise ImportRejected(
            f"The export is of schema revision {header.get('schema')!r}, this store is at "
            f"{ours!r}: import it into an akg of the same version (then migrate).",
            field="schema")
    if header.get("_tables_ok") is False:
        raise ImportRejected("'tables' must be a list.", field="tables")
    held = _empty(session)
    if held:
        raise NodeInUse(f"The store is not empty ({', '.join(held[:5])} hold rows): import "
                        "into a fresh, migrated database.", field="store")


def _restore_table(session: Session, tables: dict[str, Table], i: int, entry: Any,
                   rows: Iterator[Any]) -> dict[str, int]:
    name = entry.get("table") if isinstance(entry, dict) else None
    table = tables.get(name)  # type: ignore[arg-type]
    if table is None:
        raise ImportRejected(f"Unknown table {name!r}.", field=f"tables.{i}.table")
    columns = entry.get("columns")
    if not isinstance(columns, list):
        raise ImportRejected("Each table needs 'columns' and 'rows' lists.", field=f"tables.{i}")
    if name == Model.__tablename__:
        runs = list(_checked_rows(rows, 4, i))
        if not all(isinstance(v, int) for run in runs for v in run):
            raise ImportRejected("Model runs are [pool_id, first_id, first_flat_index, count] "
                                 "integers.", field=f"tables.{i}.rows")
        return {name: _insert_models(session, runs)}
    known = {c.name: c for c in table.columns}
    unknown = [c for c in columns if c not in known]
    if unknown:
        raise ImportRejected(f"Unknown columns of {name}: {', '.join(unknown)}.",
                             field=f"tables.{i}.columns")
    decoders = [_decoder(known[c]) for c in columns]
    if name in SEEDED:
        session.execute(delete(table))
    count = 0
    batch: list[dict[str, Any]] = []
    for n, row in enumerate(_checked_rows(rows, len(columns), i)):
        try:
            batch.append({c: d(v) for c, d, v in zip(columns, decoders, row)})
        except (ValueError, TypeError) as error:
            raise ImportRejected(f"Row {n} of {name}: {error}",
                                 field=f"tables.{i}.rows.{n}") from None
        if len(batch) >= _BATCH:
            session.execute(insert(table), batch)
            count += len(batch)
            batch = []
    if batch:
        session.execute(insert(table), batch)
        count += len(batch)
    return {name: count}


def _checked_rows(rows: Iterator[Any], width: int, i: int) -> Iterator[list[Any]]:
    for n, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != width:
            raise ImportRejected(f"Row {n} of table {i} is not a list of {width} values.",
                                 field=f"tables.{i}.rows.{n}")
        yield row


def _insert_models(session: Session, runs: Iterable[list[int]]) -> int:
    total = 0
    for pool_id, first_id, first_flat, count in runs:
        for start in range(0, count, 50_000):
            stop = min(count, start + 50_000)
            session.execute(insert(Model), [
                {"id": first_id + i, "pool_id": pool_id, "flat_index": first_flat + i}
                for i in range(start, stop)])
        total += count
    return total


def _advance_sequences(session: Session) -> None:
    """PostgreSQL: move each id sequence past the imported ids (SQLite needs nothing)."""
    if session.get_bind().dialect.name != "postgresql":
        return
    for table in _tables():
        column = table.columns.get("id")
        if column is None or not column.primary_key:
            continue
        session.execute(text(
            f"SELECT setval(pg_get_serial_sequence('{table.name}', 'id'), "
            f"COALESCE((SELECT MAX(id) FROM {table.name}), 0) + 1, false)"))
