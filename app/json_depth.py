"""How deep a JSON text nests, found without parsing it (so without recursion): a body
nested deeper than ``MAX_JSON_DEPTH`` is refused before anything parses it
(:mod:`app.auth_gate`), as Python's ``json`` recurses once per level and fails with
``RecursionError`` (an answer of 500) near 1,000 levels."""

from __future__ import annotations

import re

import numpy as np

__all__ = ["json_depth"]

#: A JSON string, escapes included (the loop unrolled: runs of plain characters at C speed).
_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_STEP = np.zeros(256, dtype=np.int8)
_STEP[[ord("["), ord("{")]] = 1
_STEP[[ord("]"), ord("}")]] = -1


def json_depth(raw: bytes) -> int:
    """The deepest nesting of lists and objects in ``raw`` (brackets inside strings do not
    count); for text that is not JSON, an upper bound its parser will refuse anyway.

    >>> json_depth(b'{"a": [1, [2]], "b": "[[["}'), json_depth(b'3'), json_depth(b'[][]')
    (3, 0, 1)
    """
    stripped = _STRING.sub(b"", raw)
    if not stripped:
        return 0
    steps = _STEP[np.frombuffer(stripped, dtype=np.uint8)]
    return int(max(np.cumsum(steps, dtype=np.int32).max(), 0))
