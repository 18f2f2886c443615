"""The planner's choices, importable without loading unified-planning (the service's
schemas and start-up need them; unified-planning loads when a plan is made)."""

from __future__ import annotations

__all__ = ["ENGINES", "DEFAULT_ENGINE", "MAX_TIMEOUT"]

ENGINES = ("fast-downward", "pyperplan")
DEFAULT_ENGINE = "fast-downward"
#: The longest a request may let a planner search (s).
MAX_TIMEOUT = 300.0
