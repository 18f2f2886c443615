"""Every name a module exports in ``__all__`` exists (``from m import *`` never fails)."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

PACKAGES = ("app", "graph", "learning")


def _modules():
    for package in PACKAGES:
        root = importlib.import_module(package)
        yield package
        yield from (m.name for m in pkgutil.walk_packages(root.__path__, f"{package}."))


@pytest.mark.parametrize("name", sorted(_modules()))
def test_all_names_exist(name):
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", ()) if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ names what it does not define: {missing}"
