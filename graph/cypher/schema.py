"""The projection's node and relationship tables, named as ARCHITECTURE.md names them."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["NODE_TABLES", "REL_TABLES", "ddl", "node_columns"]

_TS = "TIMESTAMP"

#: Node tables: label -> (property, Ladybug type); ``id`` is the store's id.
NODE_TABLES: dict[str, list[tuple[str, str]]] = {
    "PropertyCategory": [("id", "INT64"), ("name", "STRING"), ("ordinal", "BOOLEAN"),
                         ("position", "INT64"), ("description", "STRING")],
    "PropertyValue": [("id", "INT64"), ("name", "STRING"), ("category", "STRING"),
                      ("rank", "INT64")],
    "Environment": [("id", "INT64"), ("name", "STRING"), ("description", "STRING"),
                    ("revision", "INT64"), ("created_at", _TS), ("updated_at", _TS)],
    "Object": [("id", "INT64"), ("name", "STRING"), ("environment", "STRING"),
               ("attributes", "STRING"), ("created_at", _TS), ("updated_at", _TS)],
    "Affordance": [("id", "INT64"), ("name", "STRING"), ("roles", "STRING[]"),
                   ("description", "STRING")],
    "Actor": [("id", "INT64"), ("name", "STRING"), ("kind", "STRING"),
              ("embodiment", "STRING")],
    "Action": [("id", "INT64"), ("external_id", "STRING"), ("affordance", "STRING"),
               ("source", "STRING"), ("success", "BOOLEAN"), ("started_at", _TS),
               ("ended_at", _TS), ("recorded_at", _TS), ("updated_at", _TS),
               ("effects", "STRING"), ("observed", "STRING")],
    "Model": [("id", "INT64"), ("affordance", "STRING"), ("affordance_id", "INT64"),
              ("role", "STRING"), ("flat_index", "INT64"), ("logic", "STRING")],
    "Experiment": [("id", "INT64"), ("status", "STRING"), ("strategy", "STRING"),
                   ("mode", "STRING"), ("gain", "DOUBLE"), ("p_success", "DOUBLE"),
                   ("informs", "STRING[]"), ("belief_version", "INT64"), ("ideal", "STRING"),
                   ("claimed_by", "STRING"), ("lease_expires_at", _TS), ("run_id", "INT64"),
                   ("created_at", _TS), ("updated_at", _TS)],
    "Network": [("id", "INT64"), ("name", "STRING"), ("effect", "STRING"),
                ("records", "INT64"), ("score", "DOUBLE"), ("created_at", _TS)],
    "Variable": [("id", "INT64"), ("name", "STRING"), ("network", "STRING"),
                 ("kind", "STRING"), ("states", "STRING")],
}

#: Relationship tables: type -> ((from label, to label), ...), [(property, type), ...].
REL_TABLES: dict[str, tuple[tuple[tuple[str, str], ...], list[tuple[str, str]]]] = {
    "HAS_VALUE": ((("Object", "PropertyValue"),), []),
    "OF_CATEGORY": ((("PropertyValue", "PropertyCategory"),), []),
    "IN": ((("Object", "Environment"), ("Action", "Environment"),
            ("Experiment", "Environment")), []),
    "INSTANCE_OF": ((("Action", "Affordance"),), []),
    "TOOL": ((("Action", "Object"),), []),
    "AFFECTED": ((("Action", "Object"),), []),
    "PERFORMED_BY": ((("Action", "Actor"),), []),
    "REQUIRES": ((("Model", "PropertyValue"),), []),
    "MODEL_OF": ((("Model", "Affordance"),), [("weight", "DOUBLE"), ("role", "STRING")]),
    "TESTS": ((("Experiment", "Affordance"),), []),
    "PRESUPPOSES": ((("Affordance", "Affordance"),), []),
    "USES": ((("Experiment", "Object"),), [("role", "STRING")]),
    "RESULTED_IN": ((("Experiment", "Action"),), []),
    "HAS_VARIABLE": ((("Network", "Variable"),), []),
    "PARENT_OF": ((("Variable", "Variable"),), []),
}


def node_columns(label: str, certainty_columns: Sequence[str] = ()) -> list[tuple[str, str]]:
    """A node table's columns; objects add one DOUBLE per affordance's certainty."""
    columns = list(NODE_TABLES[label])
    if label == "Object":
        columns += [(c, "DOUBLE") for c in certainty_columns]
    return columns


def ddl(certainty_columns: Sequence[str] = ()) -> list[str]:
    """The statements that create the projection's tables."""
    out = []
    for label in NODE_TABLES:
        columns = ", ".join(f"`{n}` {t}" for n, t in node_columns(label, certainty_columns))
        out.append(f"CREATE NODE TABLE `{label}`({columns}, PRIMARY KEY(id))")
    for kind, (pairs, props) in REL_TABLES.items():
        ends = ", ".join(f"FROM `{a}` TO `{b}`" for a, b in pairs)
        extra = "".join(f", `{n}` {t}" for n, t in props)
        out.append(f"CREATE REL TABLE `{kind}`({ends}{extra})")
    return out
