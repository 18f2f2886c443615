"""The projection (the graph as the Cypher endpoint sees it) in other tools' formats.

Read from one snapshot through a read-only connection, label by label and type by type:

- a Cypher script of ``CREATE`` statements (``neo4j`` dialect, or ``ladybug`` with the
  table definitions first), streamed;
- CSV files for ``neo4j-admin database import full`` (``:ID``, ``:LABEL``,
  ``:START_ID``, ``:END_ID``, ``:TYPE``), one per label and type, in a zip with the
  command that imports them, written through a spooled file;
- GraphML through networkx (a ``MultiDiGraph``; networkx holds the graph in memory).

Node ids across labels are ``Label:id`` (the ids of the JSON answers of ``POST /cypher``).
"""

from __future__ import annotations

import csv
import io
import json
import zipfile
from collections.abc import Iterator
from datetime import datetime
from typing import IO, TYPE_CHECKING, Any

if TYPE_CHECKING:
    import networkx as nx

from graph.cypher.schema import NODE_TABLES, REL_TABLES, ddl, node_columns

__all__ = ["iter_nodes", "iter_rels", "cypher_script", "neo4j_csv_zip", "graphml",
           "to_networkx", "DIALECTS"]

DIALECTS = ("neo4j", "ladybug")
_BATCH = 10_000


def iter_nodes(conn: Any, certainty_columns: list[str]
               ) -> Iterator[tuple[str, list[tuple[str, str]], Iterator[list[Any]]]]:
    """(label, columns, rows) per node table, rows in id order."""
    for label in NODE_TABLES:
        columns = node_columns(label, certainty_columns)
        fields = ", ".join(f"n.`{c}`" for c, _ in columns)
        result = conn.execute(f"MATCH (n:`{label}`) RETURN {fields} ORDER BY n.id")
        yield label, columns, _rows(result)


def iter_rels(conn: Any) -> Iterator[tuple[str, str, str, list[tuple[str, str]],
                                           Iterator[list[Any]]]]:
    """(type, from label, to label, properties, rows of [from id, to id, *values])."""
    for kind, (pairs, props) in REL_TABLES.items():
        for a, b in pairs:
            fields = "".join(f", r.`{p}`" for p, _ in props)
            result = conn.execute(f"MATCH (a:`{a}`)-[r:`{kind}`]->(b:`{b}`) "
                                  f"RETURN a.id, b.id{fields} ORDER BY a.id, b.id")
            yield kind, a, b, props, _rows(result)


def _rows(result: Any) -> Iterator[list[Any]]:
    while result.has_next():
        yield result.get_next()
    result.close()


# -- Cypher script ------------------------------------------------------------------------

def _literal(value: Any, kind: str, dialect: str) -> str:
    if value is None:
        return "NULL"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, datetime):
        function = "timestamp" if dialect == "ladybug" else "localdatetime"
        return f"{function}('{value.isoformat()}')"
    if isinstance(value, list):
        return "[" + ", ".join(_literal(v, "STRING", dialect) for v in value) + "]"
    text = str(value).replace("\\", "\\\\").replace("'", "\\'").replace("\n", "\\n") \
        .replace("\r", "\\r")
    return f"'{text}'"


def cypher_script(conn: Any, certainty_columns: list[str], *, dialect: str = "neo4j"
                  ) -> Iterator[str]:
    """``CREATE`` statements for every node and relationship, one per line; the
    ``ladybug`` dialect begins with the table definitions Ladybug needs."""
    if dialect == "ladybug":
        for statement in ddl(certainty_columns):
            yield statement + ";\n"
    for label, columns, rows in iter_nodes(conn, certainty_columns):
        for row in rows:
            props = ", ".join(f"`{c}`: {_literal(v, t, dialect)}"
                              for (c, t), v in zip(columns, row) if v is not None)
            yield f"CREATE (:`{label}` {{{props}}});\n"
    for kind, a, b, props, rows in iter_rels(conn):
        for start, end, *values in rows:
            extra = ", ".join(f"`{p}`: {_literal(v, t, dialect)}"
                              for (p, t), v in zip(props, values) if v is not None)
            yield (f"MATCH (a:`{a}` {{id: {start}}}), (b:`{b}` {{id: {end}}}) "
                   f"CREATE (a)-[:`{kind}`{' {' + extra + '}' if extra else ''}]->(b);\n")


# -- neo4j-admin CSV --------------------------------------------------------------------

_NEO4J_TYPES = {"INT64": "long", "DOUBLE": "double", "BOOLEAN": "boolean",
                "STRING": "string", "TIMESTAMP": "localdatetime", "STRING[]": "string[]"}


def _csv(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, datetime):
        return value.isoformat()
    if isinstance(value, list):
        return ";".join(str(v) for v in value)
    return value


def neo4j_csv_zip(conn: Any, certainty_columns: list[str], target: IO[bytes]) -> None:
    """Write a zip of node and relationship CSV files and ``import.sh`` to ``target``."""
    arguments = []
    with zipfile.ZipFile(target, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for label, columns, rows in iter_nodes(conn, certainty_columns):
            name = f"nodes_{label}.csv"
            header = [":ID"] + [f"{c}:{_NEO4J_TYPES[t]}" for c, t in columns] + [":LABEL"]
            with archive.open(name, "w") as raw, io.TextIOWrapper(raw, "utf-8",
                                                                   newline="") as f:
                writer = csv.writer(f)
                writer.writerow(header)
                for row in rows:
                    writer.writerow([f"{label}:{row[0]}", *[_csv(v) for v in row], label])
            arguments.append(f"--nodes={name}")
        for kind, a, b, props, rows in iter_rels(conn):
            name = f"relationships_{kind}_{a}_{b}.csv"
            header = [":START_ID", ":END_ID"] + [f"{p}:{_NEO4J_TYPES[t]}" for p, t in props] \
                + [":TYPE"]
            with archive.open(name, "w") as raw, io.TextIOWrapper(raw, "utf-8",
                                                                   newline="") as f:
                writer = csv.writer(f)
                writer.writerow(header)
                for start, end, *values in rows:
                    writer.writerow([f"{a}:{start}", f"{b}:{end}",
                                     *[_csv(v) for v in values], kind])
            arguments.append(f"--relationships={name}")
        script = ("#!/bin/sh\n# Import into a new Neo4j database named akg (stop it first).\n"
                  "neo4j-admin database import full akg --array-delimiter=';' \\\n  "
                  + " \\\n  ".join(arguments) + "\n")
        archive.writestr("import.sh", script)


# -- GraphML via networkx ----------------------------------------------------------------

def to_networkx(conn: Any, certainty_columns: list[str]) -> "nx.MultiDiGraph":
    """The projection as a networkx multigraph: node ``Label:id`` with ``label`` and its
    properties, edges keyed by type."""
    import networkx as nx  # here: a server starts without it (0.25 s)

    graph = nx.MultiDiGraph()
    for label, columns, rows in iter_nodes(conn, certainty_columns):
        for row in rows:
            attributes = {c: _graphml_value(v) for (c, _), v in zip(columns, row)
                          if v is not None}
            graph.add_node(f"{label}:{row[0]}", label=label, **attributes)
    for kind, a, b, props, rows in iter_rels(conn):
        for start, end, *values in rows:
            attributes = {p: _graphml_value(v) for (p, _), v in zip(props, values)
                          if v is not None}
            graph.add_edge(f"{a}:{start}", f"{b}:{end}", key=kind, type=kind, **attributes)
    return graph


def _graphml_value(value: Any) -> Any:
    if isinstance(value, datetime):
        return value.isoformat()
    if isinstance(value, list):
        return json.dumps(value)
    return value


def graphml(conn: Any, certainty_columns: list[str]) -> Iterator[str]:
    """The projection as GraphML text (networkx's writer), in lines."""
    import networkx as nx

    yield from nx.generate_graphml(to_networkx(conn, certainty_columns))
