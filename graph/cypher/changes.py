"""Changing a copy of the last snapshot in place: the actions, experiments, models and
certainties an update re-writes, touching as few tables as the change needs."""

from __future__ import annotations

from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from graph.cypher.extract import Rows
from graph.cypher.schema import NODE_TABLES, REL_TABLES
from graph.cypher.snapshot import naive_utc

__all__ = ["write_changes", "set_certainties", "set_certainty_columns", "ROW_BY_ROW"]


def _dicts(items: list[tuple], columns: list[str]) -> list[dict[str, Any]]:
    return [{c: (naive_utc(v) if isinstance(v, datetime) else v) for c, v in zip(columns, row)}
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


def _load_columns(conn: Any, ids: np.ndarray, columns: dict[str, np.ndarray],
                  folder: Path) -> None:
    """Set object properties (``columns``: name -> one value per id) from one file: one
    ``LOAD ... MATCH`` join with the objects, whatever the number of columns."""
    names = list(columns)
    matrix = np.column_stack([columns[n] for n in names])
    # Objects whose deciding values agree share a certainty: each distinct value is
    # written out once (repr: the shortest text that reads back as the same double).
    distinct, inverse = np.unique(matrix, return_inverse=True)
    texts = np.array(["" if v != v else repr(v) for v in distinct.tolist()], dtype=object)
    cells = np.column_stack([ids.astype(str).astype(object),
                             texts[inverse.reshape(matrix.shape)]])
    lines = [",".join(row) for row in cells.tolist()]
    file = folder / "certainties.csv"
    header = ",".join(["id", *[f"c{k}" for k in range(len(names))]])
    file.write_text(header + "\n" + "\n".join(lines) + "\n", encoding="utf-8")
    kinds = ", ".join(["id INT64", *[f"c{k} DOUBLE" for k in range(len(names))]])
    sets = ", ".join(f"o.`{n}` = c{k}" for k, n in enumerate(names))
    conn.execute(f"LOAD WITH HEADERS ({kinds}) FROM '{file}' (HEADER=true) "
                 f"MATCH (o:Object {{id: id}}) SET {sets}")


def set_certainties(conn: Any, column: str, ids: np.ndarray, values: np.ndarray,
                     folder: Path) -> None:
    """Set an object property from arrays (few rows as a parameter, many from a file)."""
    if len(ids) <= ROW_BY_ROW:
        data = [{"id": int(i), "c": (None if v != v else float(v))}
                for i, v in zip(ids.tolist(), values.tolist())]
        _each_or_unwind(conn, f"MATCH (o:Object {{id: $id}}) SET o.`{column}` = $c", "", data)
        return
    _load_columns(conn, ids, {column: values}, folder)


def set_certainty_columns(conn: Any, ids: np.ndarray, columns: dict[str, np.ndarray],
                          folder: Path) -> None:
    """Set several object properties (``columns``: name -> one value per id) in one pass:
    each ``LOAD ... MATCH`` joins the file with the objects, so a carry outcome that moves
    carry's, place's, stack's and insert's certainties pays for one join, not four. Few
    rows go as :func:`set_certainties` sends them."""
    if not columns:
        return
    if len(ids) <= ROW_BY_ROW:
        for column, values in columns.items():
            set_certainties(conn, column, ids, values, folder)
        return
    _load_columns(conn, ids, columns, folder)


def write_changes(conn: Any, rows: Rows, plan: dict[str, Any]) -> None:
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
                            if r[0] in held and held[r[0]] == naive_utc(r[at])}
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
