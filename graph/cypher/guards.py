"""Guards on Cypher text, checked before a query reaches the (read-only) engine.

The engine's read-only database refuses every write anyway; these guards answer sooner
and with a reason: a clause that writes, reads files or changes the database, or a
variable-length pattern without an upper bound (or above :data:`MAX_HOPS`), is refused.
Keywords are matched on the query's tokens with string literals, comments and
backtick-quoted names taken out, so the case and spacing of a clause do not matter and
a value or name that merely contains ``DELETE`` is no clause.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["GuardError", "check_query", "quote_reserved_types", "MAX_HOPS", "WRITE_KEYWORDS", "READ_CALLS",
           "strip_literals", "is_explain", "MAX_GENERATED", "GENERATORS"]

#: The longest variable-length pattern allowed (``-[*1..6]->``): longer ones explode on a
#: graph whose values are shared by thousands of models.
MAX_HOPS = 10

#: The most elements ``range()`` may make, and characters ``repeat``/``lpad``/``rpad``.
#: The engine builds such a value in one step that its timeout cannot interrupt
#: (``range(1, 1e9)`` is 8 GB), so the guard bounds them before they run.
MAX_GENERATED = 1_000_000
#: Functions whose result grows with an argument, and which argument that is: for
#: ``range`` its (start, stop[, step]); for the others the count or length.
GENERATORS = {"range": None, "repeat": 1, "lpad": 1, "rpad": 1}

#: Clauses that write, read or write files, load code or change the database.
WRITE_KEYWORDS = frozenset({
    "CREATE", "MERGE", "SET", "DELETE", "DETACH", "REMOVE", "COPY", "LOAD", "FOREACH",
    "ATTACH", "INSTALL", "UNINSTALL", "DROP", "ALTER", "EXPORT", "IMPORT", "USE",
    "BEGIN", "COMMIT", "ROLLBACK", "CHECKPOINT", "UPDATE", "INSERT", "TRUNCATE",
})
#: The procedures a query may CALL: catalog functions that read neither files nor data
#: outside the projection and write nothing.
READ_CALLS = frozenset({"show_tables", "table_info", "show_connection", "db_version",
                        "show_functions", "current_setting"})


@dataclass
class GuardError(Exception):
    """A query refused before it ran; ``detail`` says why, ``position`` where (0-based)."""

    detail: str
    position: int | None = None

    def __str__(self) -> str:
        return self.detail


_LITERALS = re.compile(r"""
    '(?:[^'\\]|\\.)*'        # 'single-quoted string'
  | "(?:[^"\\]|\\.)*"        # "double-quoted string"
  | `(?:[^`]|``)*`           # `quoted name`
  | //[^\n]*                 # line comment
  | /\*.*?\*/                # block comment
""", re.VERBOSE | re.DOTALL)


def strip_literals(query: str) -> str:
    """``query`` with every string literal, quoted name and comment blanked out (same
    length, so positions still point into the original)."""
    def blank(match: re.Match[str]) -> str:
        text = match.group(0)
        if text.startswith(("//", "/*")):
            return " " * len(text)
        return text[0] + "_" * (len(text) - 2) + text[-1]
    stripped = _LITERALS.sub(blank, query)
    for opener in ("'", '"', "`", "/*"):
        # An unterminated literal or comment: blank the rest (the engine rejects it).
        position = _unterminated(stripped, opener)
        if position is not None:
            stripped = stripped[:position] + " " * (len(stripped) - position)
    return stripped


def _unterminated(text: str, opener: str) -> int | None:
    if opener == "/*":
        index = text.find("/*")
        return index if index >= 0 else None
    # After the substitution every complete literal of this kind has been blanked to
    # opener + underscores + closer; a lone opener left over starts an unterminated one.
    count, index = 0, -1
    for i, ch in enumerate(text):
        if ch == opener:
            count += 1
            if count % 2 == 1:
                index = i
    return index if count % 2 == 1 else None


_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_CALL = re.compile(r"\bCALL\s+([A-Za-z_][A-Za-z0-9_.]*)", re.IGNORECASE)
_RANGE = re.compile(r"\*\s*(?:(?:ALL\s+)?(?:WSHORTEST|SHORTEST|TRAIL|ACYCLIC)\s*(?:\([^)]*\))?)?"
                    r"\s*(\d*)\s*(\.\.\s*(\d*))?", re.IGNORECASE)


def is_explain(query: str) -> str | None:
    """``"EXPLAIN"`` or ``"PROFILE"`` when the query asks for its plan, else ``None``."""
    match = re.match(r"\s*(EXPLAIN|PROFILE)\b", strip_literals(query), re.IGNORECASE)
    return match.group(1).upper() if match else None


def check_query(query: str, *, max_hops: int = MAX_HOPS) -> None:
    """Raise :class:`GuardError` unless ``query`` only reads, with bounded patterns."""
    text = strip_literals(query)
    for match in _WORD.finditer(text):
        word = match.group(0).upper()
        if word not in WRITE_KEYWORDS:
            continue
        before = text[:match.start()].rstrip()
        after = text[match.end():].lstrip()
        if before.endswith((".", ":", "$")) or after.startswith(":"):
            continue  # a property, label, parameter or map key spelled like a keyword
        raise GuardError(f"The Cypher endpoint only reads: {word} is not allowed "
                         "(the graph changes through the REST API).", match.start())
    for match in _CALL.finditer(text):
        name = match.group(1).lower()
        if name not in READ_CALLS:
            raise GuardError(f"CALL {match.group(1)} is not allowed: only the catalog "
                             f"procedures {', '.join(sorted(READ_CALLS))} may be called.",
                             match.start())
    _check_patterns(text, max_hops)
    _check_generators(text)


_GENERATOR = re.compile(r"\b(" + "|".join(GENERATORS) + r")\s*\(", re.IGNORECASE)
_INTEGER = re.compile(r"-?\s*\d+")


def _arguments(text: str, start: int) -> list[str]:
    """The top-level, comma-separated arguments of the call whose ``(`` is at ``start``."""
    out, depth, begun = [], 0, start + 1
    for i in range(start, len(text)):
        ch = text[i]
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
            if depth == 0:
                out.append(text[begun:i])
                return [a.strip() for a in out]
        elif ch == "," and depth == 1:
            out.append(text[begun:i])
            begun = i + 1
    return [a.strip() for a in out]  # unbalanced: the engine rejects the query


def _check_generators(text: str) -> None:
    """``range``, ``repeat``, ``lpad`` and ``rpad`` take integer literals that bound what
    they make by :data:`MAX_GENERATED` (a parameter or expression could be anything)."""
    for match in _GENERATOR.finditer(text):
        name = match.group(1).lower()
        arguments = _arguments(text, match.end() - 1)
        counted = arguments[:3] if GENERATORS[name] is None else arguments[1:2]
        if not counted or not all(_INTEGER.fullmatch(a) for a in counted):
            raise GuardError(f"{name}() takes integer literals here (at most "
                             f"{MAX_GENERATED:,} {'elements' if name == 'range' else 'characters'}"
                             "), not parameters or expressions.", match.start())
        values = [int(a.replace(" ", "")) for a in counted]
        if name == "range":
            start, stop, step = (values + [1])[:3] if len(values) == 2 else values
            size = 0 if step == 0 else max(0, (stop - start) // step + 1)
        else:
            size = values[0]
        if size > MAX_GENERATED:
            raise GuardError(f"{name}() would make {size:,} "
                             f"{'elements' if name == 'range' else 'characters'}; at most "
                             f"{MAX_GENERATED:,}.", match.start())


def _relationship_brackets(text: str) -> list[tuple[int, int]]:
    """(start, end) of each ``-[ ... ]-`` in ``text`` (a list such as ``[1, 2]`` or an
    index ``n[0]`` is not one)."""
    out, depth, start = [], 0, None
    for i, ch in enumerate(text):
        if ch == "[":
            if depth == 0:
                start = i
            depth += 1
        elif ch == "]" and depth:
            depth -= 1
            if depth == 0 and start is not None:
                before = text[:start].rstrip()
                after = text[i + 1:].lstrip()
                if before.endswith(("-", "<")) and after.startswith(("-", ">")):
                    out.append((start, i))
    return out


#: Relationship types of the vocabulary that are reserved words of the engine.
_RESERVED_TYPES = re.compile(r"([:|]\s*)(IN)\b")


def quote_reserved_types(query: str) -> str:
    """``query`` with the relationship type ``IN`` (a reserved word of the engine)
    quoted where it names a type in a pattern, ``-[:IN]->`` as ``-[:`IN`]->``: the
    vocabulary's name works as written. Nothing else changes."""
    text = strip_literals(query)
    edits = []
    for start, end in _relationship_brackets(text):
        for match in _RESERVED_TYPES.finditer(text, start, end):
            edits.append((match.start(2), match.end(2)))
    for a, b in reversed(edits):
        query = query[:a] + "`" + query[a:b] + "`" + query[b:]
    return query


def _check_patterns(text: str, max_hops: int) -> None:
    for start, end in _relationship_brackets(text):
        _check_bracket(text, start, end, max_hops)


def _check_bracket(text: str, start: int, end: int, max_hops: int) -> None:
    inner = text[start + 1:end]
    star = inner.find("*")
    if star < 0:
        return
    match = _RANGE.match(inner, star)
    assert match is not None
    low, dots, high = match.group(1), match.group(2), match.group(3)
    if dots is None:
        # ``*`` alone is unbounded; ``*3`` means exactly 3 hops.
        upper = int(low) if low else None
    else:
        upper = int(high) if high else None
    where = start + 1 + star
    if upper is None:
        raise GuardError("A variable-length pattern needs an upper bound, at most "
                         f"{max_hops} hops (write -[*1..{max_hops}]-).", where)
    if upper > max_hops:
        raise GuardError(f"A variable-length pattern may span at most {max_hops} hops, "
                         f"not {upper}.", where)
