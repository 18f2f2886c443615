"""Export and import of the knowledge graph (graph.interchange), for routes and the CLI."""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from typing import IO, Any

from sqlalchemy.orm import Session, sessionmaker

from app.services.cypher import reader_of
from graph.cypher.query import Reader
from graph.db import read_one_snapshot
from graph.interchange import graph_formats
from graph.interchange.store_json import export_store, import_store

__all__ = ["FORMATS", "MEDIA_TYPES", "FILENAMES", "export_chunks", "export_to", "restore"]

FORMATS = ("json", "graphml", "neo4j-csv", "cypher")
MEDIA_TYPES = {"json": "application/json", "graphml": "application/graphml+xml",
               "neo4j-csv": "application/zip", "cypher": "text/plain; charset=utf-8"}
FILENAMES = {"json": "akg.json", "graphml": "akg.graphml", "neo4j-csv": "akg-neo4j.zip",
             "cypher": "akg.cypher"}


def _store_chunks(sessions: sessionmaker[Session]) -> Iterator[bytes]:
    with sessions() as session:
        read_one_snapshot(session)
        for chunk in export_store(session):
            yield chunk.encode()


def _zip_chunks(reader: Reader) -> Iterator[bytes]:
    # The zip is written through a spooled file (memory, then disk past 16 MB) and
    # streamed from it.
    with tempfile.SpooledTemporaryFile(max_size=16 * 1024 * 1024) as spool:
        with reader.snapshot() as (manifest, conn):
            graph_formats.neo4j_csv_zip(conn, list(manifest.certainty_columns.values()), spool)
        spool.seek(0)
        while chunk := spool.read(1 << 20):
            yield chunk


def _text_chunks(reader: Reader, kind: str, dialect: str) -> Iterator[bytes]:
    with reader.snapshot() as (manifest, conn):
        columns = list(manifest.certainty_columns.values())
        lines = (graph_formats.graphml(conn, columns) if kind == "graphml"
                 else graph_formats.cypher_script(conn, columns, dialect=dialect))
        buffer: list[str] = []
        size = 0
        for line in lines:
            buffer.append(line if kind != "graphml" else line + "\n")
            size += len(line)
            if size > 1 << 16:
                yield "".join(buffer).encode()
                buffer, size = [], 0
        if buffer:
            yield "".join(buffer).encode()


def export_chunks(*, state: Any, kind: str, dialect: str = "neo4j") -> Iterator[bytes]:
    """The export in ``kind`` as a stream of bytes: ``json`` from the store, the others
    from the Cypher projection's current snapshot."""
    if kind == "json":
        return _store_chunks(state.sessionmaker)
    reader = reader_of(state)
    reader.projection.current()  # bring it up to date before the response starts
    if kind == "neo4j-csv":
        return _zip_chunks(reader)
    return _text_chunks(reader, kind, dialect)


def export_to(target: IO[bytes], *, state: Any, kind: str, dialect: str = "neo4j") -> int:
    """Write the export to a file; returns its size in bytes."""
    size = 0
    for chunk in export_chunks(state=state, kind=kind, dialect=dialect):
        target.write(chunk)
        size += len(chunk)
    return size


def restore(*, session: Session, source: IO[bytes] | str) -> dict[str, int]:
    """Import akg JSON into the (empty) store and commit; rows per table."""
    try:
        counts = import_store(session, source)
        session.commit()
    except BaseException:
        session.rollback()
        raise
    return counts
