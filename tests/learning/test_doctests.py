"""The doctests in the learning core's docstrings run as tests."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import learning

MODULES = [m.name for m in pkgutil.iter_modules(learning.__path__, "learning.")]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    result = doctest.testmod(importlib.import_module(name))
    assert result.failed == 0
