"""The bundled toy demonstrations, performed by the simulated demonstrator through the
PR2's embodiment (``akg record-demonstrations``), are reproduced from their recorded
streams by the perception pipeline."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from learning.perception import read_jsonl, segment

DATA = Path(__file__).resolve().parents[2] / "data"
DEMOS = {d["id"]: d for d in json.loads((DATA / "demonstrations" / "toy.json").read_text())
         ["demonstrations"]}
STREAMS = sorted((DATA / "streams" / "toy").glob("*.jsonl"))


def test_every_demonstration_has_a_stream():
    assert {p.stem for p in STREAMS} == set(DEMOS)


@pytest.mark.parametrize("path", STREAMS, ids=[p.stem for p in STREAMS])
def test_a_recorded_stream_is_perceived_as_its_demonstration(path):
    demo = DEMOS[path.stem]
    segments = [s for s in segment(read_jsonl(path.read_text().splitlines()))
                if s.action is not None]
    assert [(s.action, s.tool, s.affected) for s in segments] == [
        (demo["affordance"], demo["tool"], demo.get("affected"))]
