"""Guards on Cypher, checked on the query's tokens before the (read-only) engine sees it.

The engine's read-only database refuses every write anyway, and the query runs in a
sandboxed worker process (:mod:`graph.cypher.pool`); these guards answer sooner, with a
reason, and keep the engine from what it cannot refuse: a clause that writes, reads
files or changes the database, a ``CALL`` of anything but the catalog procedures
(however it is quoted), a variable-length pattern without an upper bound or above
:data:`MAX_HOPS` (whatever dash it is drawn with), a generator bigger than
:data:`MAX_GENERATED`, brackets nested deeper than :data:`MAX_DEPTH` and an expression
of more than :data:`MAX_OPERATORS` operators (the engine's parser and binder recurse
on both, and crash the process beyond a few thousand).

Everything is decided on :func:`graph.cypher.lexer.tokenize`'s tokens, so a string,
a comment or a quoted name that contains ``DELETE`` is no clause, and a keyword used as
a name (``RETURN o.name AS set``, ``n.delete``, ``{load: 1}``) is a name. The work is
linear in the query's length (:attr:`Checked.work`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from graph.cypher.lexer import (
    COMMENT,
    NAME,
    NUMBER,
    STRING,
    SYMBOL,
    WORD,
    LexError,
    Token,
    normalise,
    tokenize,
)

__all__ = ["GuardError", "BoundExceeded", "Checked", "check_query", "quote_reserved_types",
           "matching_brackets",
           "strip_literals", "is_explain", "MAX_HOPS", "MAX_GENERATED", "MAX_DEPTH",
           "MAX_OPERATORS", "GENERATORS", "WRITE_KEYWORDS", "READ_CALLS"]

#: The longest variable-length pattern allowed (``-[*1..6]->``): longer ones explode on a
#: graph whose values are shared by thousands of models.
MAX_HOPS = 10
#: The most elements ``range()`` may make, and characters ``repeat``/``lpad``/``rpad``.
#: The engine builds such a value in one step (``range(1, 1e9)`` is 8 GB); the worker's
#: memory limit and the timeout end it anyway, the guard says why sooner.
MAX_GENERATED = 1_000_000
#: Functions whose result grows with an argument, and which argument that is: for
#: ``range`` its (start, stop[, step]); for the others the count or length.
GENERATORS = {"range": None, "repeat": 1, "lpad": 1, "rpad": 1}
#: How deep brackets (``( [ {`` and ``CASE … END``) may nest: the engine's parser
#: recurses on each level (3,000 parentheses or 1,000 nested lists kill its process).
MAX_DEPTH = 32
#: How many operators one expression may chain (``1+1+…``, ``a OR b OR …``): the engine
#: binds a chain recursively, one level per operator (10,000 kill its process).
MAX_OPERATORS = 500

#: Clauses that write, read or write files, load code or change the database.
WRITE_KEYWORDS = frozenset({
    "CREATE", "MERGE", "SET", "DELETE", "DETACH", "REMOVE", "COPY", "LOAD", "FOREACH",
    "ATTACH", "INSTALL", "UNINSTALL", "DROP", "ALTER", "EXPORT", "IMPORT", "USE",
    "BEGIN", "COMMIT", "ROLLBACK", "CHECKPOINT", "UPDATE", "INSERT", "TRUNCATE",
})
#: The procedures a query may CALL: catalog functions that read neither files nor data
#: outside the projection, show no server path or setting, and write nothing.
READ_CALLS = frozenset({"show_tables", "table_info", "show_connection", "db_version",
                        "show_functions"})

#: Tokens after which a keyword spelled as a name is that name: a property, a label or
#: type, an alias being declared.
_NAME_AFTER = frozenset({".", ":", "|"})
#: What may follow a variable in an expression (a clause's first word takes none of these
#: after it but ``(`` and words, which are not here).
_CONTINUES = frozenset({",", ")", "]", "}", ".", ";", "=", "<>", "<", ">", "<=", ">=",
                        "=~", "+", "-", "*", "/", "%", "^", "[", ":", "|"})
_CONTINUING_WORDS = frozenset({
    "AS", "IS", "IN", "AND", "OR", "XOR", "CONTAINS", "STARTS", "ENDS", "ORDER", "SKIP",
    "LIMIT", "RETURN", "WITH", "WHERE", "UNION", "UNWIND", "MATCH", "OPTIONAL", "ASC",
    "DESC", "ASCENDING", "DESCENDING", "THEN", "ELSE", "END", "WHEN", "CALL", "YIELD"})
_OPERATOR_SYMBOLS = frozenset({"+", "-", "*", "/", "%", "^", "=", "<>", "<", ">", "<=",
                               ">=", "=~"})
_OPERATOR_WORDS = frozenset({"AND", "OR", "XOR", "NOT", "IN", "IS", "CONTAINS", "STARTS",
                             "ENDS"})
#: Words that end one expression and start another: an operator count starts again.
_CLAUSE_WORDS = frozenset({"MATCH", "OPTIONAL", "WHERE", "RETURN", "WITH", "UNWIND",
                           "ORDER", "SKIP", "LIMIT", "CALL", "YIELD", "UNION", "WHEN",
                           "THEN", "ELSE", "AS", "BY"})
_OPEN, _CLOSE = frozenset("([{"), {")": "(", "]": "[", "}": "{"}
_PATHS = frozenset({"ALL", "SHORTEST", "WSHORTEST", "ASHORTEST", "TRAIL", "ACYCLIC"})
#: Neo4j's path functions: a relationship inside one without an upper bound gets
#: MAX_HOPS (graph.cypher.idioms writes it as Ladybug's shortest path).
_PATH_FUNCTIONS = frozenset({"shortestpath", "allshortestpaths"})


@dataclass
class GuardError(Exception):
    """A query refused before it ran; ``detail`` says why, ``position`` where (0-based)."""

    detail: str
    position: int | None = None

    def __str__(self) -> str:
        return self.detail


@dataclass
class BoundExceeded(GuardError):
    """A query larger than a bound (``bound`` names it): nesting, operators."""

    bound: str = ""


@dataclass
class Checked:
    """A query the guards let through: ``text`` is what the engine is to run (the
    query with its dashes, arrow heads and spaces in ASCII), ``explain`` ``"EXPLAIN"`` /
    ``"PROFILE"`` when it asks for its plan, ``work`` the steps the checks took."""

    text: str
    tokens: list[Token] = field(repr=False)
    explain: str | None
    work: int


def check_query(query: str, *, max_hops: int = MAX_HOPS) -> Checked:
    """Raise :class:`GuardError` unless ``query`` only reads, with bounded patterns,
    generators, nesting and expressions; else what the engine is to run."""
    try:
        tokens = tokenize(query)
    except LexError as error:
        raise GuardError(error.detail, error.position) from None
    text = normalise(query, tokens)
    sig = tokens.significant()
    work = tokens.work + len(sig)
    closes = matching_brackets(sig)
    work += len(sig)
    _check_statements(sig)
    _check_bounds(sig)
    work += len(sig)
    _check_clauses(sig)
    work += 2 * len(sig)
    _check_calls(sig)
    _check_functions(sig, closes)
    work += 2 * len(sig)
    work += _check_patterns(sig, closes, max_hops)
    explain = sig[0].text.upper() if sig and sig[0].is_word("EXPLAIN", "PROFILE") else None
    return Checked(text, sig, explain, work)


def matching_brackets(sig: list[Token]) -> dict[int, int]:
    """The index of each opening bracket's closing one (unbalanced ones are left out:
    the engine says where)."""
    out: dict[int, int] = {}
    stack: list[int] = []
    for k, t in enumerate(sig):
        if t.kind != SYMBOL:
            continue
        if t.text in _OPEN:
            stack.append(k)
        elif t.text in _CLOSE and stack and sig[stack[-1]].text == _CLOSE[t.text]:
            out[stack.pop()] = k
    return out


def _check_statements(sig: list[Token]) -> None:
    for k, t in enumerate(sig):
        if t.kind == SYMBOL and t.text == ";" and k + 1 < len(sig):
            raise GuardError("One statement per query: remove the ';' between statements.",
                             t.start)


def _check_bounds(sig: list[Token]) -> None:
    """Nesting (brackets and CASE … END) and operators per expression."""
    depth, counts = 0, [0]
    for k, t in enumerate(sig):
        word = t.text.upper() if t.kind == WORD else None
        opens = (t.kind == SYMBOL and t.text in _OPEN) or word == "CASE"
        closes = (t.kind == SYMBOL and t.text in _CLOSE) or word == "END"
        if opens:
            depth += 1
            counts.append(0)
            if depth > MAX_DEPTH:
                raise BoundExceeded(f"Brackets and CASE expressions nest more than "
                                    f"{MAX_DEPTH} deep here (the bound MAX_DEPTH); name "
                                    "inner values with WITH.", t.start, bound="depth")
        elif closes:
            if depth:
                depth -= 1
                counts.pop()
        elif (t.kind == SYMBOL and t.text == ",") or word in _CLAUSE_WORDS:
            counts[-1] = 0
        elif (t.kind == SYMBOL and t.text in _OPERATOR_SYMBOLS) or word in _OPERATOR_WORDS:
            counts[-1] += 1
            if counts[-1] > MAX_OPERATORS:
                raise BoundExceeded(f"One expression chains more than {MAX_OPERATORS} "
                                    "operators here (the bound MAX_OPERATORS); use a list "
                                    "and a function (sum, any, IN) instead.", t.start,
                                    bound="operators")


def _declared(sig: list[Token]) -> set[str]:
    """Names the query declares as variables: after ``AS``, or first in a node or
    relationship pattern or a list comprehension (``(x:``, ``[x IN``)."""
    out = set()
    for k, t in enumerate(sig[:-1]):
        nxt = sig[k + 1]
        if nxt.name is None:
            continue
        if t.is_word("AS") or (t.kind == SYMBOL and t.text in ("(", "[")):
            out.add(nxt.name)
    return out


def _check_clauses(sig: list[Token]) -> None:
    declared = _declared(sig)
    for k, t in enumerate(sig):
        if t.kind != WORD or t.text.upper() not in WRITE_KEYWORDS:
            continue
        before = sig[k - 1] if k else None
        after = sig[k + 1] if k + 1 < len(sig) else None
        if before is not None and (before.is_word("AS") or
                                   (before.kind == SYMBOL and before.text in _NAME_AFTER)):
            continue   # a property, label, type or alias spelled like a keyword
        if after is not None and after.kind == SYMBOL and after.text == ":" and \
                before is not None and before.kind == SYMBOL and before.text in "{,(":
            continue   # a map key or a pattern's variable
        if t.text in declared and (
                after is None or (after.kind == SYMBOL and after.text in _CONTINUES) or
                (after.kind == WORD and after.text.upper() in _CONTINUING_WORDS)):
            continue   # a variable the query declared, used in an expression
        raise GuardError(f"The Cypher endpoint only reads: {t.text.upper()} is not allowed "
                         "(the graph changes through the REST API).", t.start)


def _check_calls(sig: list[Token]) -> None:
    for k, t in enumerate(sig):
        if not t.is_word("CALL"):
            continue
        before = sig[k - 1] if k else None
        if before is not None and before.kind == SYMBOL and before.text in _NAME_AFTER:
            continue   # n.call, :CALL
        nxt = sig[k + 1] if k + 1 < len(sig) else None
        if nxt is not None and nxt.kind == SYMBOL and nxt.text in ("{", "("):
            continue   # a subquery: its clauses are checked like the rest
        parts, j = [], k + 1
        while j < len(sig) and sig[j].name is not None:
            parts.append(sig[j].name)
            if j + 1 < len(sig) and sig[j + 1].kind == SYMBOL and sig[j + 1].text == ".":
                j += 2
                continue
            break
        name = ".".join(parts)
        if name.lower() not in READ_CALLS:
            raise GuardError(f"CALL {name or '…'} is not allowed: only the catalog "
                             f"procedures {', '.join(sorted(READ_CALLS))} may be called.",
                             t.start)


def _check_functions(sig: list[Token], closes: dict[int, int]) -> None:
    """``range``, ``repeat``, ``lpad`` and ``rpad``, quoted or not, take integer literals
    that bound what they make by :data:`MAX_GENERATED`."""
    for k, t in enumerate(sig[:-1]):
        name = t.name
        if name is None or name.lower() not in GENERATORS:
            continue
        opening = sig[k + 1]
        if opening.kind != SYMBOL or opening.text != "(":
            continue
        before = sig[k - 1] if k else None
        if before is not None and before.kind == SYMBOL and before.text in _NAME_AFTER:
            continue   # n.range(...) is no call of range
        key = name.lower()
        arguments = _arguments(sig, k + 1, closes.get(k + 1, len(sig)))
        counted = arguments[:3] if GENERATORS[key] is None else arguments[1:2]
        values = [_integer(a) for a in counted]
        noun = "elements" if key == "range" else "characters"
        if not counted or any(v is None for v in values):
            raise GuardError(f"{key}() takes integer literals here (at most "
                             f"{MAX_GENERATED:,} {noun}), not parameters or expressions.",
                             t.start)
        if key == "range":
            if len(arguments) not in (2, 3):
                raise GuardError("range() takes two or three integer literals (start, stop "
                                 "and a step).", t.start)
            start, stop, step = (values + [1])[:3]
            size = 0 if step == 0 else max(0, (stop - start) // step + 1)  # type: ignore[operator]
        else:
            size = values[0]  # type: ignore[assignment]
        if size > MAX_GENERATED:  # type: ignore[operator]
            raise GuardError(f"{key}() would make {size:,} {noun}; at most "
                             f"{MAX_GENERATED:,}.", t.start)


def _arguments(sig: list[Token], opening: int, close: int) -> list[list[Token]]:
    """The top-level, comma-separated arguments of the call whose ``(`` is ``opening``."""
    out: list[list[Token]] = [[]]
    depth = 0
    for t in sig[opening + 1:close]:
        if t.kind == SYMBOL and t.text in _OPEN:
            depth += 1
        elif t.kind == SYMBOL and t.text in _CLOSE:
            depth -= 1
        elif t.kind == SYMBOL and t.text == "," and depth == 0:
            out.append([])
            continue
        out[-1].append(t)
    return out if out != [[]] else []


def _integer(tokens: list[Token]) -> int | None:
    if len(tokens) == 2 and tokens[0].kind == SYMBOL and tokens[0].text == "-":
        value = _integer(tokens[1:])
        return None if value is None else -value
    if len(tokens) == 1 and tokens[0].kind == NUMBER and tokens[0].text.isdigit():
        return int(tokens[0].text)
    return None


def _relationships(sig: list[Token], closes: dict[int, int]) -> list[tuple[int, int]]:
    """(open, close) indexes of each relationship pattern ``-[ … ]-`` (a list such as
    ``[1, 2]`` or a subscript ``n[0]`` is not one)."""
    out = []
    for k, t in enumerate(sig):
        if not (t.kind == SYMBOL and t.text == "[" and k and sig[k - 1].kind == SYMBOL
                and sig[k - 1].text == "-"):
            continue
        close = closes.get(k)
        if close is not None and close + 1 < len(sig) and sig[close + 1].kind == SYMBOL \
                and sig[close + 1].text == "-":
            out.append((k, close))
    return out


def _check_patterns(sig: list[Token], closes: dict[int, int], max_hops: int) -> int:
    work = 0
    paths = [(k + 1, closes[k + 1]) for k, t in enumerate(sig[:-1])
             if t.kind == WORD and t.text.lower() in _PATH_FUNCTIONS and k + 1 in closes]
    for opening, close in _relationships(sig, closes):
        j = opening + 1
        while j < close and not (sig[j].kind == SYMBOL and sig[j].text == "*"):
            work += 1
            j = closes.get(j, j) + 1   # over a nested bracket (a property map)
        if j < close:
            default = any(a < opening < b for a, b in paths)
            work += _check_hops(sig, closes, j, close, max_hops, default)
    return work


def _check_hops(sig: list[Token], closes: dict[int, int], star: int, close: int,
                max_hops: int, default: bool = False) -> int:
    j = star + 1
    while j < close and sig[j].kind == WORD and sig[j].text.upper() in _PATHS:
        j += 1
        if j < close and sig[j].kind == SYMBOL and sig[j].text == "(":
            j = closes.get(j, close) + 1   # WSHORTEST(weight)
    low = high = None
    dots = False
    if j < close and sig[j].kind == NUMBER:
        low, j = sig[j], j + 1
    if j < close and sig[j].kind == SYMBOL and sig[j].text == "..":
        dots, j = True, j + 1
        if j < close and sig[j].kind == NUMBER:
            high, j = sig[j], j + 1
    for bound in (low, high):
        if bound is not None and not bound.text.isdigit():
            raise GuardError("A variable-length pattern's bounds are whole numbers.",
                             bound.start)
    upper = (int(low.text) if low else None) if not dots else \
        (int(high.text) if high else None)
    where = sig[star].start
    if upper is None and default:
        upper = max_hops   # inside shortestPath(): bounded when it is rewritten
    if upper is None:
        raise GuardError("A variable-length pattern needs an upper bound, at most "
                         f"{max_hops} hops (write -[*1..{max_hops}]-).", where)
    if upper > max_hops:
        raise GuardError(f"A variable-length pattern may span at most {max_hops} hops, "
                         f"not {upper}.", where)
    return j - star


def is_explain(query: str) -> str | None:
    """``"EXPLAIN"`` or ``"PROFILE"`` when the query asks for its plan, else ``None``."""
    try:
        sig = tokenize(query).significant()
    except LexError:
        return None
    return sig[0].text.upper() if sig and sig[0].is_word("EXPLAIN", "PROFILE") else None


def strip_literals(query: str) -> str:
    """``query`` with every string literal, quoted name and comment blanked out (same
    length, so positions still point into the original); an unterminated one blanks the
    rest (the engine rejects it)."""
    try:
        tokens, rest = tokenize(query), ""
    except LexError as error:
        tokens, rest = tokenize(query[:error.position]), " " * (len(query) - error.position)
    parts = []
    for t in tokens:
        piece = query[t.start:t.end]
        if t.kind == COMMENT:
            piece = " " * len(piece)
        elif t.kind in (STRING, NAME):
            piece = piece[0] + "_" * (len(piece) - 2) + piece[-1]
        parts.append(piece)
    return "".join(parts) + rest


def quote_reserved_types(query: str) -> str:
    """``query`` with the relationship type ``IN`` (a reserved word of the engine)
    quoted where it names a type in a pattern, ``-[:IN]->`` as ``-[:`IN`]->``: the
    vocabulary's name works as written. Nothing else changes."""
    try:
        tokens = tokenize(query)
    except LexError:
        return query
    sig = tokens.significant()
    closes = matching_brackets(sig)
    edits = []
    for opening, close in _relationships(sig, closes):
        for j in range(opening + 2, close):
            t = sig[j]
            if t.kind == WORD and t.text == "IN" and sig[j - 1].kind == SYMBOL and \
                    sig[j - 1].text in (":", "|"):
                edits.append(t)
    for t in reversed(edits):
        query = query[:t.start] + "`" + query[t.start:t.end] + "`" + query[t.end:]
    return query

