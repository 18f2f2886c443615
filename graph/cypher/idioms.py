"""Neo4j's Cypher idioms that Ladybug writes another way, rewritten on tokens.

:mod:`graph.cypher.dialect` renames functions and moves positions; these are whole
constructs, rewritten here (before the renames) into what Ladybug's engine has:

- ``shortestPath((a)-[*..5]-(b))`` → ``(a)-[* SHORTEST 1..5]-(b)``, ``allShortestPaths``
  → ``ALL SHORTEST`` (no upper bound: :data:`~graph.cypher.guards.MAX_HOPS`);
- list comprehensions ``[x IN l WHERE p | e]`` → ``list_transform(list_filter(l, x -> p),
  x -> e)`` (either part alone: one of the two);
- map projections ``o{.name, .size, k: e, v}`` → ``{name: o.name, size: o.size, k: e, v: v}``;
- ``reduce(s = i, x IN l | e)`` → ``list_reduce(list_concat([i], l), (s, x) -> e)``;
- ``exists(n.p)`` → ``(n.p IS NOT NULL)``, ``exists((a)-->(b))`` → ``EXISTS { MATCH
  (a)-->(b) }``;
- ``elementId(n)`` → ``label(n) + ':' + to_string(n.id)``: a node's id as akg's answers
  give it (``Object:12``);
- ``datetime()`` / ``localdatetime()`` → ``current_timestamp()``, ``datetime(s)`` →
  ``timestamp(s)``, ``date()`` → ``current_date()``.

What Ladybug has no equivalent for is refused with :class:`Unsupported`, saying what to
write instead: pattern comprehensions ``[(a)-->(b) | b.name]``, ``CALL { … }`` subqueries,
``o{.*}``.
"""

from __future__ import annotations

from graph.cypher.guards import MAX_HOPS, GuardError, matching_brackets
from graph.cypher.lexer import NAME, NUMBER, SYMBOL, WORD, Token, tokenize

__all__ = ["rewrite_idioms", "Unsupported", "SHORTEST"]

#: Neo4j's path functions and the Ladybug recursive-pattern keyword each becomes.
SHORTEST = {"shortestpath": "SHORTEST", "allshortestpaths": "ALL SHORTEST"}
_NOW = {"datetime": "current_timestamp()", "localdatetime": "current_timestamp()",
        "date": "current_date()"}


class Unsupported(GuardError):
    """A Neo4j construct Ladybug has no equivalent for; ``detail`` says what to write."""


def rewrite_idioms(query: str) -> str:
    """``query`` with Neo4j's idioms written as Ladybug reads them (nothing else moves)."""
    tokens = tokenize(query)
    sig = tokens.significant()
    if not any(_interesting(t) for t in sig):
        return query
    return _rewrite(query, sig)


def _interesting(t: Token) -> bool:
    return (t.kind == SYMBOL and t.text in ("[", "{")) or (
        t.kind == WORD and t.text.lower() in (*SHORTEST, "reduce", "exists", "elementid",
                                              *_NOW, "call"))


def _rewrite(text: str, sig: list[Token]) -> str:
    """``text`` with the outermost idioms of its tokens rewritten (their parts again)."""
    closes = matching_brackets(sig)
    out, position, k = [], 0, 0
    while k < len(sig):
        made = _idiom(text, sig, closes, k)
        if made is None:
            k += 1
            continue
        start, end_index, replacement = made
        out.append(text[position:start])
        out.append(replacement)
        position = sig[end_index].end
        k = end_index + 1
    out.append(text[position:])
    return "".join(out)


def _span(text: str, sig: list[Token], first: int, last: int) -> str:
    """The text of tokens ``first`` to ``last`` (inclusive), its idioms rewritten."""
    if first > last:
        return ""
    inner = text[sig[first].start:sig[last].end]
    return rewrite_idioms(inner)


def _top(sig: list[Token], closes: dict[int, int], first: int, last: int,
         test) -> list[int]:
    """Indexes in ``first..last`` outside nested brackets whose token passes ``test``."""
    out, k = [], first
    while k <= last:
        if test(sig[k]):
            out.append(k)
        if sig[k].kind == SYMBOL and sig[k].text in "([{" and k in closes:
            k = closes[k] + 1
            continue
        k += 1
    return out


def _is(t: Token, symbol: str) -> bool:
    return t.kind == SYMBOL and t.text == symbol


def _idiom(text: str, sig: list[Token], closes: dict[int, int], k: int
           ) -> tuple[int, int, str] | None:
    """(start offset, index of the last token, replacement) of an idiom at ``k``."""
    t = sig[k]
    nxt = sig[k + 1] if k + 1 < len(sig) else None
    before = sig[k - 1] if k else None
    if before is not None and (_is(before, ".") or _is(before, ":")):
        return None   # a property or label spelled like a function
    word = t.text.lower() if t.kind == WORD else None
    if word is not None and nxt is not None and _is(nxt, "(") and k + 1 in closes:
        close = closes[k + 1]
        if word in SHORTEST:
            return t.start, close, _shortest(text, sig, closes, k + 2, close - 1,
                                             SHORTEST[word])
        if word == "reduce":
            return t.start, close, _reduce(text, sig, closes, k + 2, close - 1)
        if word == "exists":
            inside = sig[k + 2] if k + 2 < close else None
            if inside is not None and _is(inside, "("):
                return t.start, close, f"EXISTS {{ MATCH {_span(text, sig, k + 2, close - 1)} }}"
            return t.start, close, f"({_span(text, sig, k + 2, close - 1)} IS NOT NULL)"
        if word == "elementid":
            value = _span(text, sig, k + 2, close - 1)
            return t.start, close, f"(label({value}) + ':' + to_string(({value}).id))"
        if word in _NOW:
            if close == k + 2:
                return t.start, close, _NOW[word]
            if word != "date":   # date('2024-01-02') is Ladybug's too
                return t.start, close, f"timestamp({_span(text, sig, k + 2, close - 1)})"
        return None
    if t.is_word("CALL") and nxt is not None and _is(nxt, "{"):
        raise Unsupported("Ladybug has no CALL { ... } subqueries: write the inner query's "
                          "work with WITH (MATCH (a) OPTIONAL MATCH (a)-->(b) WITH a, "
                          "count(b) AS n ...), or COUNT { MATCH ... } / EXISTS { MATCH ... } "
                          "for a count or a test.", t.start)
    if _is(t, "[") and k in closes:
        return _comprehension(text, sig, closes, k, closes[k])
    if _is(t, "{") and k in closes and before is not None and before.name is not None \
            and before.kind in (WORD, NAME):
        return _projection(text, sig, closes, k - 1, k, closes[k])
    return None


def _shortest(text: str, sig: list[Token], closes: dict[int, int], first: int, last: int,
              keyword: str) -> str:
    """The pattern inside shortestPath(...) with its relationship made a shortest path."""
    pattern = text[sig[first].start:sig[last].end] if first <= last else ""
    offset = sig[first].start if first <= last else 0
    edits = []
    for j in range(first, last + 1):
        if not _is(sig[j], "*"):
            continue
        low = sig[j + 1] if j + 1 <= last and sig[j + 1].kind == NUMBER else None
        after = j + 1 + (low is not None)
        dots = after <= last and _is(sig[after], "..")
        high = sig[after + 1] if dots and after + 1 <= last and \
            sig[after + 1].kind == NUMBER else None
        end = (high or (sig[after] if dots else None) or low or sig[j]).end
        if dots:
            bounds = f"{low.text if low else 1}..{high.text if high else MAX_HOPS}"
        elif low is not None:
            bounds = f"{low.text}..{low.text}"
        else:
            bounds = f"1..{MAX_HOPS}"
        edits.append((sig[j].start - offset, end - offset, f"* {keyword} {bounds}"))
        break
    else:
        raise Unsupported(f"{keyword.title().replace(' ', '')}: write the relationship as "
                          f"variable-length (-[:TYPE*1..{MAX_HOPS}]-) inside it.",
                          sig[first].start if first <= last else None)
    for a, b, new in reversed(edits):
        pattern = pattern[:a] + new + pattern[b:]
    return rewrite_idioms(pattern)


def _reduce(text: str, sig: list[Token], closes: dict[int, int], first: int,
            last: int) -> str:
    usage = ("reduce(acc = initial, x IN list | expression) is Ladybug's "
             "list_reduce(list, (acc, x) -> expression)")
    if not (first + 1 <= last and sig[first].name and _is(sig[first + 1], "=")):
        raise Unsupported(f"Write {usage}.", sig[first].start if first <= last else None)
    commas = _top(sig, closes, first + 2, last, lambda t: _is(t, ","))
    if not commas or commas[0] + 2 > last or not sig[commas[0] + 1].name or \
            not sig[commas[0] + 2].is_word("IN"):
        raise Unsupported(f"Write {usage}.", sig[first].start)
    bar = _top(sig, closes, commas[0] + 3, last, lambda t: _is(t, "|"))
    if not bar:
        raise Unsupported(f"Write {usage}.", sig[first].start)
    acc, var = sig[first].text, sig[commas[0] + 1].text
    initial = _span(text, sig, first + 2, commas[0] - 1)
    items = _span(text, sig, commas[0] + 3, bar[0] - 1)
    body = _span(text, sig, bar[0] + 1, last)
    return f"list_reduce(list_concat([{initial}], {items}), ({acc}, {var}) -> {body})"


def _comprehension(text: str, sig: list[Token], closes: dict[int, int], opening: int,
                   close: int) -> tuple[int, int, str] | None:
    first, last = opening + 1, close - 1
    bars = _top(sig, closes, first, last, lambda t: _is(t, "|"))
    if first <= last and _is(sig[first], "(") and bars:
        raise Unsupported("Ladybug has no pattern comprehensions ([(a)-->(b) | b.name]): "
                          "write OPTIONAL MATCH (a)-->(b) WITH a, collect(b.name) AS names, "
                          "or COUNT { MATCH (a)-->(b) } for a count.", sig[opening].start)
    if not (first + 1 <= last and sig[first].name is not None and
            sig[first + 1].is_word("IN")):
        return None
    wheres = _top(sig, closes, first + 2, last, lambda t: t.is_word("WHERE"))
    if not wheres and not bars:
        return None   # [x IN l]: a list holding the test x IN l
    var = sig[first].text
    cut = min([*wheres[:1], *bars[:1]])
    items = _span(text, sig, first + 2, cut - 1)
    if wheres:
        end = bars[0] - 1 if bars else last
        items = f"list_filter({items}, {var} -> {_span(text, sig, wheres[0] + 1, end)})"
    if bars:
        items = f"list_transform({items}, {var} -> {_span(text, sig, bars[0] + 1, last)})"
    return sig[opening].start, close, items


def _projection(text: str, sig: list[Token], closes: dict[int, int], owner: int,
                opening: int, close: int) -> tuple[int, int, str] | None:
    first, last = opening + 1, close - 1
    commas = _top(sig, closes, first, last, lambda t: _is(t, ","))
    items = []
    bounds = [first - 1, *commas, last + 1]
    has_selector = False
    subject = sig[owner].text if sig[owner].kind == WORD else \
        "`" + sig[owner].text.replace("`", "``") + "`"
    for a, b in zip(bounds, bounds[1:]):
        part = sig[a + 1:b]
        if len(part) == 2 and _is(part[0], ".") and part[1].name is not None:
            has_selector = True
            items.append(f"{part[1].text}: {subject}.{part[1].text}")
        elif len(part) == 2 and _is(part[0], ".") and _is(part[1], "*"):
            raise Unsupported(f"Ladybug has no {subject}{{.*}}: name the properties "
                              f"({subject}{{.name, .size}}), or return {subject} itself.",
                              part[0].start)
        elif len(part) == 1 and part[0].name is not None:
            items.append(f"{part[0].text}: {part[0].text}")
        elif part:
            items.append(_span(text, sig, a + 1, b - 1))
    if not has_selector:
        return None   # a node pattern's properties, (n {name: 'x'}), or a map
    return sig[owner].start, close, "{" + ", ".join(items) + "}"
