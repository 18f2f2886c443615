"""The simulated demonstrator: a stand-in for teleoperation that performs demonstrations
through the PR2's own embodiment (as the paper's VR set-up does) and records the raw
streams, which the perception pipeline then turns back into demonstrations.

A demonstration that the simulated PR2 cannot perform (its tool slips, or it does not end
as demonstrated) is reported and not written: a stream must show what it claims.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from learning.perception import Stream, write_jsonl
from sim.bodies import BodySpec
from sim.primitives import attempt

__all__ = ["Recorded", "demonstrate"]

#: Streams are written at this rate (the simulator samples at 60 Hz).
STREAM_HZ = 30


@dataclass(frozen=True)
class Recorded:
    id: str
    affordance: str
    tool: str
    affected: str | None
    path: Path | None      # None: not performed as demonstrated
    reason: str


def demonstrate(bodies: Mapping[str, BodySpec], demonstrations: Sequence[Mapping[str, str]],
                folder: Path, *, seed: int = 0) -> list[Recorded]:
    """Perform each demonstration (``id``, ``affordance``, ``tool``, ``affected``) and write
    its stream to ``folder/<id>.jsonl``."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for k, d in enumerate(demonstrations):
        affected = d.get("affected")
        result = attempt(d["affordance"], bodies[d["tool"]],
                         bodies[affected] if affected else None, seed=seed + k)
        path = None
        if result.success:
            step = max(1, round(60 / STREAM_HZ))
            path = folder / f"{d['id']}.jsonl"
            path.write_text(write_jsonl(Stream(result.stream.samples[::step],
                                               result.stream.dimensions)))
        out.append(Recorded(d["id"], d["affordance"], d["tool"], affected, path, result.reason))
    return out
