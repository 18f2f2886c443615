"""Bundled objects as simulator bodies."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sim.bodies import spec_of

DATA = Path(__file__).resolve().parents[2] / "data" / "environments"


def bundled() -> dict[str, dict]:
    objects = {}
    for path in sorted(DATA.glob("*.json")):
        for o in json.loads(path.read_text())["objects"]:
            objects[o["name"]] = o
    return objects


@pytest.fixture(scope="session")
def objects() -> dict[str, dict]:
    return bundled()


@pytest.fixture(scope="session")
def spec(objects):
    def make(name: str, **changes):
        o = objects[name]
        return spec_of(name, {**o["properties"], **changes}, o["attributes"])
    return make
