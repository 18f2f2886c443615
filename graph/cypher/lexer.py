"""Cypher's tokens, read in one pass the way the engine reads them.

The guards (:mod:`graph.cypher.guards`) and the Neo4j translation
(:mod:`graph.cypher.dialect`) decide on tokens, never on raw text: a string literal,
a comment or a backtick-quoted name is one token, so a value or a comment that
merely contains ``DELETE`` is no clause, and a backtick-quoted name is the same name
as its plain spelling (`` `READ_CSV` `` is ``read_csv``). openCypher reads several
Unicode characters as a dash or an arrow head, and several spaces as whitespace;
:func:`normalise` writes them in ASCII outside literals, one character for one, so the
engine runs exactly the text the guards checked and positions still point into what
the caller wrote.

Every step moves forward (each character is read a bounded number of times), so the
work is linear in the query's length: :attr:`Tokens.work` counts it.

>>> [t.text for t in tokenize("MATCH (a)\u2010[*1..3]->(b) // x")
...  if t.kind not in (SPACE, COMMENT)]
['MATCH', '(', 'a', ')', '-', '[', '*', '1', '..', '3', ']', '-', '>', '(', 'b', ')']
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["Token", "Tokens", "LexError", "tokenize", "normalise", "DASHES",
           "LEFT_ARROWS", "RIGHT_ARROWS", "SPACES", "SPACE", "COMMENT", "STRING", "NAME",
           "WORD", "NUMBER", "PARAMETER", "SYMBOL"]

#: Token kinds. ``NAME`` is a backtick-quoted name (its ``text`` unquoted), ``WORD`` a
#: plain identifier or keyword, ``PARAMETER`` ``$name`` (its ``text`` the name).
SPACE, COMMENT, STRING, NAME, WORD, NUMBER, PARAMETER, SYMBOL = (
    "space", "comment", "string", "name", "word", "number", "parameter", "symbol")

#: What openCypher's grammar reads as a dash (``Dash``), and as the heads of arrows.
DASHES = frozenset("-\u00ad\u2010\u2011\u2012\u2013\u2014\u2015\u2212\ufe58\ufe63\uff0d")
LEFT_ARROWS = frozenset("<\u27e8\u3008\ufe64\uff1c")
RIGHT_ARROWS = frozenset(">\u27e9\u3009\ufe65\uff1e")
#: Whitespace of the grammar beyond ASCII's (``WHITESPACE``).
SPACES = frozenset(" \t\n\r\x0b\x0c\x1c\x1d\x1e\x1f\u00a0\u1680\u180e\u2000\u2001\u2002"
                   "\u2003\u2004\u2005\u2006\u2007\u2008\u2009\u200a\u2028\u2029\u202f"
                   "\u205f\u3000")
_ASCII = {**dict.fromkeys(DASHES, "-"), **dict.fromkeys(LEFT_ARROWS, "<"),
          **dict.fromkeys(RIGHT_ARROWS, ">"), **dict.fromkeys(SPACES, " ")}
_ASCII.update({"\t": "\t", "\n": "\n", "\r": "\r"})  # kept as written (line numbers)

#: Two-character operators (the rest are one character).
_PAIRS = frozenset({"..", "<>", "<=", ">=", "=~", "+=", "::"})
# Each pattern is matched at a position and consumes what it matches; none can backtrack
# over more than the run it matches (their alternatives are disjoint).
_SPACE_RUN = re.compile("[" + "".join(sorted(SPACES)) + "]+")
_WORD = re.compile(r"[^\W\d]\w*")
_NUMBER = re.compile(r"\d\w*(?:\.\d\w*)?(?:(?<=[eE])[+-]\d+)?")
_STRINGS = {"'": re.compile(r"'(?:[^'\\]|\\.)*'", re.DOTALL),
            '"': re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)}
_QUOTED = re.compile(r"`(?:[^`]|``)*`")
_PARAMETER_NAME = re.compile(r"\w+")


class LexError(ValueError):
    """Text that is no Cypher token stream (an unterminated string, name or comment);
    ``position`` is where it starts (0-based)."""

    def __init__(self, detail: str, position: int) -> None:
        super().__init__(detail)
        self.detail, self.position = detail, position


@dataclass(frozen=True, slots=True)
class Token:
    """One token: its kind, where it is in the query (``start``, ``end``), and its text
    (a ``NAME`` unquoted, a ``PARAMETER`` without ``$``, a ``SYMBOL`` in ASCII)."""

    kind: str
    start: int
    end: int
    text: str

    def is_word(self, *words: str) -> bool:
        """A plain (unquoted) word, one of ``words`` in any case."""
        return self.kind == WORD and self.text.upper() in words

    @property
    def name(self) -> str | None:
        """The identifier this token spells, plain or quoted, else ``None``."""
        return self.text if self.kind in (WORD, NAME) else None


class Tokens(list):
    """The tokens of a query, in order; ``work`` counts the characters read and the
    steps taken to read them (linear in the query's length)."""

    work: int = 0

    def significant(self) -> list[Token]:
        """The tokens but spaces and comments."""
        return [t for t in self if t.kind not in (SPACE, COMMENT)]


def tokenize(query: str) -> Tokens:
    """The tokens of ``query``; :class:`LexError` for an unterminated literal or comment."""
    out, i, n, work = Tokens(), 0, len(query), 0
    while i < n:
        work += 1
        ch = query[i]
        if ch in SPACES:
            end = _SPACE_RUN.match(query, i).end()  # type: ignore[union-attr]
            out.append(Token(SPACE, i, end, " "))
        elif ch == "/" and query.startswith("//", i):
            end = query.find("\n", i)
            end = n if end < 0 else end
            out.append(Token(COMMENT, i, end, ""))
        elif ch == "/" and query.startswith("/*", i):
            close = query.find("*/", i + 2)
            if close < 0:
                raise LexError("A /* comment is not closed.", i)
            end = close + 2
            out.append(Token(COMMENT, i, end, ""))
        elif ch in _STRINGS:
            match = _STRINGS[ch].match(query, i)
            if match is None:
                raise LexError(f"A string opened with {ch} is not closed.", i)
            end = match.end()
            out.append(Token(STRING, i, end, query[i + 1:end - 1]))
        elif ch == "`":
            match = _QUOTED.match(query, i)
            if match is None:
                raise LexError("A name quoted with ` is not closed.", i)
            end = match.end()
            out.append(Token(NAME, i, end, query[i + 1:end - 1].replace("``", "`")))
        elif ch == "$":
            end, text = _parameter(query, i + 1)
            out.append(Token(PARAMETER, i, end, text))
        elif "0" <= ch <= "9":
            end = _NUMBER.match(query, i).end()  # type: ignore[union-attr]
            out.append(Token(NUMBER, i, end, query[i:end]))
        elif ch == "_" or ch.isalpha():
            end = _WORD.match(query, i).end()  # type: ignore[union-attr]
            out.append(Token(WORD, i, end, query[i:end]))
        else:
            ascii_ch = _ASCII.get(ch, ch)
            pair = ascii_ch + _ASCII.get(query[i + 1], query[i + 1]) if i + 1 < n else ""
            if pair in _PAIRS and not (pair == "<>" and ch != "<"):
                end, text = i + 2, pair
            else:
                end, text = i + 1, ascii_ch
            out.append(Token(SYMBOL, i, end, text))
        work += end - i
        i = end
    out.work = work
    return out


def _parameter(query: str, at: int) -> tuple[int, str]:
    """The end and name of a parameter whose name starts at ``at`` (after ``$``)."""
    if at < len(query) and query[at] == "`":
        match = _QUOTED.match(query, at)
        if match is None:
            raise LexError("A parameter name quoted with ` is not closed.", at)
        return match.end(), query[at + 1:match.end() - 1].replace("``", "`")
    match = _PARAMETER_NAME.match(query, at)
    if match is None:
        return at, ""   # a lone $: the engine says what is wrong
    return match.end(), match.group(0)


def normalise(query: str, tokens: Tokens | None = None) -> str:
    """``query`` with every dash, arrow head and space openCypher reads as one written
    in ASCII outside string literals, quoted names and comments (one character for one,
    so positions do not move)."""
    tokens = tokenize(query) if tokens is None else tokens
    if query.isascii():
        return query
    parts = []
    for token in tokens:
        piece = query[token.start:token.end]
        if token.kind == SYMBOL:
            piece = token.text
        elif token.kind == SPACE:
            piece = "".join(_ASCII.get(c, c) for c in piece)
        parts.append(piece)
    return "".join(parts)
