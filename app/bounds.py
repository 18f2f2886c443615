"""The sizes the service bounds by default (bodies, pages, ranked pairs): kept apart from
the web stack so that the settings, and with them the command line, read them without
loading FastAPI or pydantic's schemas."""

from __future__ import annotations

__all__ = ["MAX_BODY_BYTES", "MAX_JSON_DEPTH", "MAX_PAGE_SIZE", "MAX_RANKED_PAIRS"]

#: Request bodies above this size are refused with 413 before they are read.
MAX_BODY_BYTES = 16 * 1024 * 1024
#: JSON bodies may nest lists and objects this deep: an akg export nests 5 levels, object
#: attributes and query parameters 32; Python's parser recurses and fails near 1,000.
MAX_JSON_DEPTH = 64
#: The largest page a listing returns (``max_page_size`` may lower it).
MAX_PAGE_SIZE = 1000
#: Ordered pairs a request may make the service vote on and rank for a two-role affordance
#: (every pair of the candidates, whatever ``top_pairs`` lists: 500 objects): ~2 s of CPU
#: per million pairs goes to the votes.
MAX_RANKED_PAIRS = 250_000
