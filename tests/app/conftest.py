"""Fixtures for tests that run real server and worker processes on a committed database."""

from __future__ import annotations

import pytest


@pytest.fixture
def database(request, templates, tmp_path):
    """A database of its own (SQLite; PostgreSQL too for a test marked ``dialect``),
    migrated, with the bundled data committed: a copy of the session's template."""
    with templates.copy(request.param, tmp_path) as engine:
        yield engine
