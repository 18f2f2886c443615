"""Neo4j's Cypher on Ladybug's engine: the spellings and positions that differ, and
Neo4j's column names.

Researchers write Cypher as Neo4j taught them. Ladybug (the engine behind ``POST
/cypher``) reads most of it alike, but a few functions have other names or are missing,
and it counts list and string positions from 1 where Neo4j counts from 0, so
``collect(x)[0]`` is an error there and ``substring('hello', 1, 3)`` is ``'hel'`` instead
of ``'ell'``. :func:`translate` rewrites those spellings before the query runs (only
outside string literals, comments and quoted names), with Neo4j's meaning:

- ``type(r)`` → ``label(r)``; ``labels(n)`` → ``[label(n)]`` (a list, as in Neo4j);
  ``toString``, ``toInteger``, ``toFloat``, ``toBoolean``, ``split``, ``rand`` → Ladybug's
  ``to_string``, ``to_int64``, ``to_double``, ``to_bool``, ``string_split``, ``random``;
- ``head(l)``, ``last(l)`` → the first, last element, or null for an empty list;
  ``tail(l)`` → all but the first;
- ``substring(s, start[, length])`` with Neo4j's 0-based ``start``;
- subscripts ``l[i]`` and slices ``l[a..b]`` with Neo4j's positions: 0-based, a slice's
  end exclusive, negative ones from the end.

:func:`column_names` names the answer's columns as Neo4j does: an item's text as written
(``count(*)``, not the engine's ``COUNT_STAR()``), or its alias.
"""

from __future__ import annotations

import bisect
import re

from graph.cypher.guards import GuardError, strip_literals

__all__ = ["translate", "column_names", "RENAMED", "MAX_NESTING", "MAX_TRANSLATED"]

#: How deep rewrites that repeat their argument (``head``, ``last``, a computed position)
#: may nest, and how long the query may grow: each level repeats its text, so without a
#: bound a short query could grow without one.
MAX_NESTING = 4
MAX_TRANSLATED = 100_000

#: Neo4j functions Ladybug knows by another name, with the same arguments and meaning
#: (none of these names is a Ladybug function, so no Ladybug query changes).
RENAMED = {"type": "label", "tostring": "to_string", "tointeger": "to_int64",
           "tofloat": "to_double", "toboolean": "to_bool", "split": "string_split",
           "rand": "random"}
#: Neo4j functions written in Ladybug's terms: (the call's new opening, its new close).
_REWRITTEN = {"labels": ("[label(", ")]"),
              # list_slice is 1-based with an inclusive end, and empty past the end.
              "tail": ("list_slice(", ", 2, -1)")}
#: Neo4j functions of one list that are null for an empty list, where an index out of
#: range is an error in Ladybug: the position they read.
_ENDS = {"head": 1, "last": -1}
_FUNCTION = re.compile(r"(?<![\w.$`])([A-Za-z_][A-Za-z0-9_]*)\s*\(")
#: Words after which ``[`` opens a list, not a subscript.
_BEFORE_A_LIST = frozenset({
    "RETURN", "WITH", "UNWIND", "WHERE", "AND", "OR", "XOR", "NOT", "IN", "CASE", "WHEN",
    "THEN", "ELSE", "DISTINCT", "BY", "SKIP", "LIMIT", "CONTAINS", "YIELD", "MATCH",
    "OPTIONAL", "AS", "IS", "STARTS", "ENDS"})
_INTEGER = re.compile(r"\s*(-?)\s*(\d+)\s*")


def translate(query: str) -> str:
    """``query`` with Neo4j's spellings and positions written as Ladybug reads them;
    :class:`GuardError` when the rewrite would nest or grow beyond its bounds."""
    out = _translate(query, 0)
    if len(out) > max(MAX_TRANSLATED, len(query)):
        raise GuardError(f"The query grows to {len(out):,} characters with Neo4j's "
                         f"spellings translated (at most {MAX_TRANSLATED:,}); nest "
                         "head(), last() and computed positions less deeply.")
    return out


def _translate(query: str, depth: int) -> str:
    if depth > MAX_NESTING:
        raise GuardError(f"head(), last() and computed list positions nest more than "
                         f"{MAX_NESTING} deep here; name the inner values with WITH.")
    text = strip_literals(query)
    brackets = _brackets(text)
    edits: list[tuple[int, int, str]] = []
    whole: list[tuple[int, int, str]] = []
    for match in _FUNCTION.finditer(text):
        name = match.group(1).lower()
        start, open_at = match.start(1), match.end() - 1
        if name in RENAMED:
            edits.append((start, match.end(1), RENAMED[name]))
        elif name in _REWRITTEN or name in _ENDS or name == "substring":
            close = brackets.get(open_at)
            if close is None:
                continue   # unbalanced: the engine says where
            if name == "substring":
                edits += _substring(query, text, open_at, close, depth)
            elif name in _ENDS:
                # The list twice (a CASE's branch is evaluated only where it is taken);
                # the edits inside it are made in its own translation.
                items = _translate(query[open_at + 1:close], depth + 1).strip()
                whole.append((start, close + 1, f"(CASE WHEN size({items}) = 0 THEN NULL "
                                                f"ELSE list_extract({items}, {_ENDS[name]}) END)"))
            else:
                opening, closing = _REWRITTEN[name]
                edits.append((start, open_at + 1, opening))
                edits.append((close, close + 1, closing))
    for open_at, close in _subscripts(text, brackets):
        inside = _positions(query[open_at + 1:close], text[open_at + 1:close], depth)
        if inside is not None:
            whole.append((open_at + 1, close, inside))
    return _apply(query, edits, whole)


def _apply(query: str, edits: list[tuple[int, int, str]],
           whole: list[tuple[int, int, str]]) -> str:
    """``query`` with ``edits`` (span replacements and insertions) and ``whole`` ones:
    spans rewritten whole, their own text translated again, so the edits inside one are
    dropped (an insertion at its very start or end is outside it)."""
    outer: list[tuple[int, int, str]] = []   # the wholes inside no other: disjoint
    for w in sorted(whole, key=lambda e: (e[0], -e[1])):
        if not outer or w[0] >= outer[-1][1]:
            outer.append(w)
    starts = [w[0] for w in outer]

    def inside(edit):
        k = bisect.bisect_right(starts, edit[0]) - 1
        if k < 0 or edit is outer[k] or edit[1] > outer[k][1]:
            return False
        return not (edit[0] == edit[1] and edit[0] in (outer[k][0], outer[k][1]))
    kept = [*outer, *(e for e in edits if not inside(e))]
    out, position = [], 0
    for start, end, new in sorted(kept, key=lambda e: (e[0], e[1])):
        out.append(query[position:start])
        out.append(new)
        position = end
    out.append(query[position:])
    return "".join(out)


def _brackets(text: str) -> dict[int, int]:
    """Each opening bracket's position -> the position of the one closing it."""
    out, stack = {}, []
    for i, ch in enumerate(text):
        if ch in "([{":
            stack.append(i)
        elif ch in ")]}" and stack:
            out[stack.pop()] = i
    return out


def _top_level(text: str, start: int, end: int, separator: str) -> list[int]:
    """Positions of ``separator`` in ``text[start:end]`` outside nested brackets."""
    out, depth, i = [], 0, start
    while i < end:
        ch = text[i]
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif depth == 0 and text.startswith(separator, i):
            out.append(i)
            i += len(separator)
            continue
        i += 1
    return out


def _substring(query: str, text: str, open_at: int, close: int, depth: int
               ) -> list[tuple[int, int, str]]:
    """Neo4j's ``substring(s, start[, length])`` counts ``start`` from 0, Ladybug's from
    1, and Ladybug needs the length."""
    commas = _top_level(text, open_at + 1, close, ",")
    if not commas or len(commas) > 2:
        return []   # the engine says what is wrong with the arguments
    first, second = commas[0], commas[1] if len(commas) == 2 else close
    argument = text[first + 1:second]
    begin = first + 1 + len(argument) - len(argument.lstrip())
    end = first + 1 + len(argument.rstrip())
    edits = [(begin, begin, "("), (end, end, ") + 1")]
    if len(commas) == 1:
        string = _translate(query[open_at + 1:first], depth + 1).strip()
        edits.append((close, close, f", size({string})"))
    return edits


def _subscripts(text: str, brackets: dict[int, int]) -> list[tuple[int, int]]:
    """(open, close) of every ``[...]`` that indexes or slices a value (not a list, a
    pattern's relationship or a label)."""
    out = []
    for i, ch in enumerate(text):
        if ch != "[" or i not in brackets:
            continue
        j = i - 1
        while j >= 0 and text[j].isspace():
            j -= 1
        if j < 0:
            continue
        if text[j] in ")]}'\"`":
            out.append((i, brackets[i]))
            continue
        k = j
        while k >= 0 and (text[k].isalnum() or text[k] == "_"):
            k -= 1
        word = text[k + 1:j + 1]
        if word and not word[0].isdigit() and word.upper() not in _BEFORE_A_LIST:
            out.append((i, brackets[i]))
    return out


def _positions(original: str, stripped: str, depth: int) -> str | None:
    """A subscript's inside with Neo4j's positions in Ladybug's terms, or ``None`` when
    it is not a position (a string key, say)."""
    dots = _top_level(stripped, 0, len(stripped), "..")
    if len(dots) > 1:
        return None
    if not dots:
        if not original.strip() or original.lstrip().startswith(("'", '"')):
            return None   # a key, not a position
        return _bound(original, depth, start=True)   # an index reads as a slice's begin
    begin, end = original[:dots[0]], original[dots[0] + 2:]
    return f"{_bound(begin, depth, start=True)}..{_bound(end, depth, start=False)}"


def _bound(text: str, depth: int, *, start: bool) -> str:
    """A slice's bound (or, as a begin, an index): Neo4j's begin is 0-based and its end
    exclusive; Ladybug's are 1-based and inclusive (a negative one counts from the end in
    both)."""
    if not text.strip():
        return ""
    literal = _INTEGER.fullmatch(text)
    if literal:
        value = int(literal.group(1) + literal.group(2))
        if start:
            return str(value if value < 0 else value + 1)
        return str(value - 1 if value < 0 else value)
    inner = _translate(text, depth + 1).strip()
    if start:
        return f"CASE WHEN ({inner}) < 0 THEN ({inner}) ELSE ({inner}) + 1 END"
    return f"CASE WHEN ({inner}) < 0 THEN ({inner}) - 1 ELSE ({inner}) END"


_RETURN = re.compile(r"(?<![\w.$])RETURN\b", re.IGNORECASE)
_UNION = re.compile(r"(?<![\w.$])UNION\b", re.IGNORECASE)
_TAIL = re.compile(r"(?<![\w.$])(ORDER\s+BY|SKIP|LIMIT)\b", re.IGNORECASE)
_ALIAS = re.compile(r"\s+AS\s+(`(?:[^`]|``)+`|[A-Za-z_][A-Za-z0-9_]*)\s*$", re.IGNORECASE)
_DISTINCT = re.compile(r"\s*DISTINCT\b", re.IGNORECASE)


def column_names(query: str, engine: list[str]) -> list[str]:
    """The columns of ``query``'s answer as Neo4j names them: each item of the (first
    part's) final ``RETURN`` as written, unless it has an alias (the engine's name then).
    The engine's names when the items cannot be matched to them (``RETURN *``, a plan)."""
    text = strip_literals(query)
    depth0 = _depth_zero(text)
    union = next((m.start() for m in _UNION.finditer(text) if depth0[m.start()]), len(text))
    returns = [m for m in _RETURN.finditer(text, 0, union) if depth0[m.start()]]
    if not returns:
        return engine
    start = returns[-1].end()
    distinct = _DISTINCT.match(text, start)
    if distinct:
        start = distinct.end()
    tail = next((m.start() for m in _TAIL.finditer(text, start, union) if depth0[m.start()]),
                union)
    end = len(text[:tail].rstrip().rstrip(";")) if tail == len(text) else tail
    cuts = [start - 1, *_top_level(text, start, end, ","), end]
    items = [(cuts[k] + 1, cuts[k + 1]) for k in range(len(cuts) - 1)]
    if len(items) != len(engine) or any(text[a:b].strip() == "*" for a, b in items):
        return engine
    names = []
    for (a, b), name in zip(items, engine):
        item = text[a:b]
        if _ALIAS.search(item):
            names.append(name)
        else:   # as written, without the spaces (and comments) around it
            lead = len(item) - len(item.lstrip())
            names.append(query[a + lead:a + len(item.rstrip())])
    return names


def _depth_zero(text: str) -> list[bool]:
    """For each position of ``text``, whether it lies outside every bracket."""
    out, depth = [], 0
    for ch in text:
        if ch in ")]}":
            depth -= 1
        out.append(depth == 0)
        if ch in "([{":
            depth += 1
    out.append(depth == 0)
    return out
