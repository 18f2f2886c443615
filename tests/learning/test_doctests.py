"""The doctests in the learning core's docstrings run as tests: one test per module that
has examples (a module without any is not collected as a test that checks nothing)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

import learning


def _with_examples() -> list[str]:
    finder = doctest.DocTestFinder()
    names = []
    for info in pkgutil.iter_modules(learning.__path__, "learning."):
        module = importlib.import_module(info.name)
        if any(test.examples for test in finder.find(module)):
            names.append(info.name)
    return names


MODULES = _with_examples()


def test_the_documented_examples_are_found():
    assert {"learning.information", "learning.generation", "learning.belief"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    result = doctest.testmod(importlib.import_module(name))
    assert result.failed == 0 and result.attempted > 0
