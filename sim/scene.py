"""A scene: the PR2 in front of a table (``pybullet_data``), objects on it, a recorder
that samples what the perception pipeline reads, and snapshots (TinyRenderer, headless).

Layout (metres, world frame, z up): the PR2's base at the origin facing +x; the table top
at z = 0.625 with its front edge at x = 0.45; the right arm's workspace on the table is
about x 0.55–0.75, y −0.35–0.2.
"""

from __future__ import annotations

import io
import math
import struct
import zlib
from collections.abc import Sequence

import numpy as np
import pybullet as pb
import pybullet_data

from learning.perception import Sample, Stream
from sim.bodies import BodySpec, build
from sim.robot import PR2

__all__ = ["Scene", "TABLE_TOP", "RATE"]

TABLE_TOP = 0.625
#: Samples recorded per simulated second.
RATE = 60
_DT = 1 / 240
#: Iterations of Bullet's constraint solver per step (PyBullet's default is 50). A grasp
#: couples light fingertips, the finger gears and stiff contacts with an object many times
#: heavier, and at 50 iterations the solver stopped short of a solution: the tips drifted
#: out of line with the fingers, and a bowl or a mortar held by its rim turned out of the
#: grasp within a second of the lift (``slipped``), which a PR2 does not do. Measured on 96
#: cases (carries of every bundled object and of four low bars, and 40 random stacks and
#: inserts, 3 trials each): against 400 iterations, 50 changed 4 labels, 150 changed 2,
#: 250 none; 250 costs about 1.6 times the wall time of 50.
SOLVER_ITERATIONS = 250


class Scene:
    """``side`` and ``gripper``: which arm of the PR2 acts, and whether its gripper works
    (:class:`sim.robot.PR2`)."""

    def __init__(self, *, seed: int = 0, side: str = "r", gripper: bool = True) -> None:
        self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        pb.setTimeStep(_DT, physicsClientId=c)
        pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1,
                                     numSolverIterations=SOLVER_ITERATIONS, physicsClientId=c)
        self.rng = np.random.default_rng(seed)
        self.plane = pb.loadURDF("plane.urdf", physicsClientId=c)
        self.table = pb.loadURDF("table/table.urdf", [0.95, 0, 0],
                                 pb.getQuaternionFromEuler([0, 0, math.pi / 2]),
                                 useFixedBase=True, physicsClientId=c)
        self.robot = PR2(c, self.step, side=side, gripper=gripper)
        self.bodies: dict[str, int] = {}
        self.specs: dict[str, BodySpec] = {}
        self.t = 0.0
        self._steps = 0
        self.samples: list[Sample] = []
        self.recording = False

    def close(self) -> None:
        if self.client is not None:
            pb.disconnect(self.client)
            self.client = None  # type: ignore[assignment]

    def __enter__(self) -> "Scene":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- objects -------------------------------------------------------------------------

    def add(self, spec: BodySpec, xy: Sequence[float], *, noise: float = 0.0) -> int:
        """Put a body on the table at ``xy`` (plus uniform noise of ``noise`` metres)."""
        x, y = (float(v) + float(self.rng.uniform(-noise, noise)) for v in xy)
        body = build(spec, (x, y, TABLE_TOP + spec.dimensions[2] / 2 + 0.001), self.client)
        self.bodies[spec.name], self.specs[spec.name] = body, spec
        return body

    def settle(self, seconds: float = 0.5) -> None:
        for _ in range(int(seconds * 240)):
            self.step()

    def pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        position, orientation = pb.getBasePositionAndOrientation(self.bodies[name],
                                                                 physicsClientId=self.client)
        return np.array(position), np.array(orientation)

    def contacts(self) -> list[list[str]]:
        """The pairs of things touching now, by name: objects, ``table``, ``floor`` and
        ``gripper`` (any link of the robot); each pair sorted, the list sorted."""
        names = {self.table: "table", self.plane: "floor", self.robot.id: "gripper",
                 **{body: name for name, body in self.bodies.items()}}
        pairs = set()
        for body in self.bodies.values():
            for contact in pb.getContactPoints(bodyA=body, physicsClientId=self.client):
                other = names.get(contact[2])
                if other is not None and other != names[body]:
                    pairs.add(tuple(sorted((names[body], other))))
        return [list(pair) for pair in sorted(pairs)]

    def top(self, name: str) -> float:
        return float(pb.getAABB(self.bodies[name], physicsClientId=self.client)[1][2])

    def bottom(self, name: str) -> float:
        return float(pb.getAABB(self.bodies[name], physicsClientId=self.client)[0][2])

    # --- time and recording --------------------------------------------------------------

    def step(self) -> None:
        pb.stepSimulation(physicsClientId=self.client)
        self._steps += 1
        self.t = self._steps * _DT
        if self.recording and self._steps % (240 // RATE) == 0:
            self.samples.append(self._sample())

    def _sample(self) -> Sample:
        poses = {}
        for name, body in self.bodies.items():
            p, q = pb.getBasePositionAndOrientation(body, physicsClientId=self.client)
            poses[name] = (*p, *q)
        return Sample(self.t, poses, self.robot.opening(), self.robot.grip_force())

    def start_recording(self) -> None:
        self.samples, self.recording = [self._sample()], True

    def stream(self) -> Stream:
        return Stream(tuple(self.samples),
                      {name: spec.dimensions for name, spec in self.specs.items()})

    # --- pictures ------------------------------------------------------------------------

    def snapshot(self, width: int = 320, height: int = 240) -> bytes:
        """A PNG of the scene from the front left (TinyRenderer: no screen needed)."""
        view = pb.computeViewMatrix([1.7, -1.1, 1.45], [0.65, 0.0, 0.68], [0, 0, 1])
        projection = pb.computeProjectionMatrixFOV(50, width / height, 0.05, 10)
        _, _, rgb, _, _ = pb.getCameraImage(width, height, view, projection,
                                            renderer=pb.ER_TINY_RENDERER,
                                            physicsClientId=self.client)
        pixels = np.reshape(np.asarray(rgb, dtype=np.uint8), (height, width, 4))[:, :, :3]
        return _png(pixels)


def _png(pixels: np.ndarray) -> bytes:
    """Encode RGB pixels as PNG (zlib and the PNG chunk layout; no imaging library)."""
    height, width, _ = pixels.shape
    raw = b"".join(b"\x00" + pixels[row].tobytes() for row in range(height))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    out = io.BytesIO()
    out.write(b"\x89PNG\r\n\x1a\n")
    out.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
    out.write(chunk(b"IDAT", zlib.compress(raw, 6)))
    out.write(chunk(b"IEND", b""))
    return out.getvalue()

