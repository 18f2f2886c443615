"""The graph layer's exception tree, rooted at :class:`GraphError`.

Each error names the request field it is about (``field``, a dotted path such as
``properties.size``) so that the HTTP layer can map it once to a problem response.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "GraphError",
    "NodeNotFound",
    "DuplicateNode",
    "InvalidReference",
    "ContradictsAttributes",
    "NodeInUse",
    "StaleBelief",
    "MissingBelief",
    "InvalidQuery",
    "QueryTimeout",
    "QueryTooLarge",
    "QueryFailed",
    "QueryBusy",
    "UnsupportedQuery",
    "ImportRejected",
]


class GraphError(Exception):
    """Root of every error raised by the graph layer.

    Parameters
    ----------
    detail
        A sentence a person can act on.
    field
        The offending input field as a dotted path, or ``None``.
    extra
        Further machine-readable facts (for example the allowed values).
    """

    title = "Graph error"

    def __init__(self, detail: str, *, field: str | None = None, **extra: Any) -> None:
        super().__init__(detail)
        self.detail = detail
        self.field = field
        self.extra = extra

    def at(self, prefix: str) -> "GraphError":
        """Return this error with ``prefix`` put in front of its field (for bulk items)."""
        self.field = f"{prefix}.{self.field}" if self.field else prefix
        return self


class NodeNotFound(GraphError):
    """A node addressed by id or name does not exist."""

    title = "Not found"


class DuplicateNode(GraphError):
    """A node with the same unique name already exists."""

    title = "Duplicate name"


class InvalidReference(GraphError):
    """Input refers to a node or value that does not fit (unknown value, wrong role, ...)."""

    title = "Invalid reference"


class ContradictsAttributes(InvalidReference):
    """A given value of an embodiment-relative category (``size``, ``weight``, ...) is not
    the one the object's attributes derive, and the client did not say it overrides them."""

    title = "Value contradicts the attributes"


class NodeInUse(GraphError):
    """A change would break nodes that depend on this one (for example a delete)."""

    title = "Node in use"


class StaleBelief(NodeInUse):
    """A stored posterior predates the current storage format and must be rebuilt from
    the recorded evidence (``akg migrate`` does it)."""

    title = "Stale belief"


class MissingBelief(GraphError):
    """An affordance has no stored belief: its hypothesis pools have not been generated yet."""

    title = "No hypotheses yet"


class InvalidQuery(GraphError):
    """A Cypher query refused by the guards or by the engine (a write clause, a syntax
    error, an unknown label, ...); ``extra`` holds the engine's line and offset."""

    title = "Invalid Cypher query"


class QueryTimeout(GraphError):
    """A Cypher query ran out of its time and was interrupted."""

    title = "Cypher query timed out"


class QueryTooLarge(GraphError):
    """A Cypher query or its parameters beyond a bound (``extra["bound"]`` names it):
    nesting, operators in one expression, parameter size or depth."""

    title = "Cypher query too large"


class QueryFailed(GraphError):
    """The query worker running a Cypher query ended (a crash of the engine, or its
    memory or CPU limit); nothing changed, and the next query gets a new worker."""

    title = "Cypher query failed"


class QueryBusy(GraphError):
    """Every query worker stayed busy for the query's time; ``extra["retry_after"]``
    is the seconds to wait."""

    title = "Cypher workers busy"


class UnsupportedQuery(GraphError):
    """A Neo4j construct the engine has no equivalent for; ``detail`` says what to
    write instead."""

    title = "Cypher construct not supported"


class ImportRejected(GraphError):
    """An import that does not fit this store: not an akg export, or of another schema."""

    title = "Import rejected"
