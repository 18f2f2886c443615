"""Names of nodes: stored in Unicode NFC, unique by a case- and normalisation-insensitive key.

``toy`` and ``TOY`` name one environment, and so do ``Café`` written with a precomposed
``é`` and ``Cafe`` followed by a combining acute accent. A node keeps its name as given
(in NFC, so ``Café`` keeps its capital); its ``name_key`` is what the database holds
unique and what lookups by name compare.
"""

from __future__ import annotations

import unicodedata

__all__ = ["normal_name", "name_key"]


def normal_name(name: str) -> str:
    """``name`` in Unicode normalisation form C, the form names are stored in.

    >>> normal_name("Cafe\\u0301") == "Caf\\u00e9"
    True
    """
    return unicodedata.normalize("NFC", name)


def name_key(name: str) -> str:
    """The key two names share exactly when they differ only in case or normalisation.

    ``casefold`` of the NFC form (full case folding, so ``Straße`` and ``STRASSE`` share
    a key, which SQL ``lower()`` would not give, and SQLite's ``lower()`` is ASCII-only).
    Case folding can leave a string that is not NFC (``ǰ`` folds to ``j`` and a combining
    caron), so the result is normalised again, making the key a fixed point.

    >>> name_key("TOY") == name_key("toy") == "toy"
    True
    >>> name_key("Cafe\\u0301") == name_key("CAF\\u00c9") == "caf\\u00e9"
    True
    """
    return unicodedata.normalize("NFC", normal_name(name).casefold())
