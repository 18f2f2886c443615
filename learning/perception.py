"""Action perception: a stream of samples (time, gripper opening and force, object poses)
to action segments (carry / place / stack / insert with their tool and affected object).

The same pipeline decides an experiment's success in the simulator and segments
demonstrations recorded elsewhere (paper 001, section III-a):

1. **Grasp event delimitation** from the gripper's force: a grasp begins when the grip
   force rises to ``grasp_force`` and ends when it falls below half of it. A grasp that
   ends while the gripper is not opening lost its object: it slipped out, nobody
   released it.
2. **Object-motion segmentation** with the noise rules of paper 004, section 3.2: each
   object's displacement is measured over ``window`` (100 ms) steps; a step above
   ``motion`` is movement; movements whose gap is under ``merge_gap`` (300 ms, a tracking
   loss freezes a pose) are merged and those shorter than ``min_segment`` (500 ms, a tap
   or capture noise) are dropped. Streams without a gripper channel (motion capture of a
   person) are segmented by object motion alone.
3. **Classification** by distance thresholds and spatial relations at the end of the
   segment (after the object settled): *insert* if the tool ends inside another object's
   footprint below its rim, *stack* if it rests on another object's top, *place* if it was
   moved and rests upright elsewhere, *carry* if it was lifted and carried and is still
   held (or was put back where it was); otherwise the action failed (``action`` None).

Only geometry is read (poses and each body's dimensions); no property label, so colour,
material or any affordance label cannot change what is perceived.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from learning.errors import LearningError

__all__ = [
    "Sample",
    "Stream",
    "Segment",
    "Thresholds",
    "StreamError",
    "grasp_intervals",
    "motion_segments",
    "segment",
    "read_jsonl",
    "read_csv",
    "write_jsonl",
    "with_dimensions",
    "ACTIONS",
]

ACTIONS = ("carry", "place", "stack", "insert")
#: The affordances acting on one object (the others take a tool and an affected object).
SINGLE_OBJECT_ACTIONS = ACTIONS[:2]


class StreamError(LearningError):
    """A stream that cannot be read (``field`` names the line and column)."""


@dataclass(frozen=True)
class Sample:
    """One instant: time (s), gripper opening (m) and grip force (N) if the stream has a
    gripper, and object poses ``(x, y, z)`` or ``(x, y, z, qx, qy, qz, qw)``."""

    t: float
    poses: Mapping[str, tuple[float, ...]]
    gripper: float | None = None
    force: float | None = None


@dataclass(frozen=True)
class Stream:
    samples: tuple[Sample, ...]
    #: Bounding-box dimensions (x, y, z in the body frame, metres) of the objects.
    dimensions: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)

    @property
    def has_gripper(self) -> bool:
        return any(s.force is not None for s in self.samples)

    def objects(self) -> list[str]:
        names: dict[str, None] = {}
        for s in self.samples:
            names.update(dict.fromkeys(s.poses))
        return list(names)


@dataclass(frozen=True)
class Thresholds:
    window: float = 0.1            # s: displacement is measured over this step
    motion: float = 0.005          # m per window: above is movement
    min_segment: float = 0.5       # s: shorter movements are noise
    merge_gap: float = 0.3         # s: shorter pauses are tracking losses
    grasp_force: float = 2.0       # N: grip force of a grasp
    release_window: float = 0.1    # s: a release is the gripper opening over this time
    lift: float = 0.05             # m: a carried object is raised at least this much
    carry_distance: float = 0.1    # m: ... and moved at least this far
    place_distance: float = 0.05   # m: a placed object ends at least this far from its start
    rest_tolerance: float = 0.02   # m: gap between a stacked tool and its support's top
    upright: float = 20.0          # degrees of tilt from the start orientation
    settle: float = 2.0            # s after a release at which the outcome is read


@dataclass(frozen=True)
class Segment:
    start: float
    end: float
    tool: str
    affected: str | None
    action: str | None             # one of ACTIONS, or None: the attempt failed
    source: str                    # "gripper" or "motion"
    evidence: Mapping[str, object] = field(default_factory=dict)


def grasp_intervals(samples: Sequence[Sample], thresholds: Thresholds = Thresholds()
                    ) -> list[tuple[float, float | None, bool]]:
    """(grasp time, release time or None if still held, slipped) from the grip force.

    A grasp ends when the force falls below half of ``grasp_force``. If the gripper was
    opening then (wider than ``release_window`` before), someone let go; otherwise the
    object slipped out of fingers that were not opening (:func:`segment` calls it a slip
    only when the object then sank: one that stays where it is was set down).
    """
    out: list[tuple[float, float | None, bool]] = []
    start: float | None = None
    recent: list[tuple[float, float | None]] = []
    for s in samples:
        if s.force is None:
            continue
        recent.append((s.t, s.gripper))
        while recent and recent[0][0] < s.t - thresholds.release_window - 1e-9:
            recent.pop(0)
        if start is None and s.force >= thresholds.grasp_force:
            start = s.t
        elif start is not None and s.force < thresholds.grasp_force / 2:
            before = recent[0][1]
            slipped = (s.gripper is not None and before is not None
                       and s.gripper <= before + 0.001)
            out.append((start, s.t, slipped))
            start = None
    if start is not None:
        out.append((start, None, False))
    return out


def motion_segments(times: np.ndarray, positions: np.ndarray,
                    thresholds: Thresholds = Thresholds()) -> list[tuple[float, float]]:
    """Movement intervals of one object by the noise rules of paper 004, section 3.2."""
    times = np.asarray(times, dtype=np.float64)
    positions = np.asarray(positions, dtype=np.float64)
    if len(times) < 2:
        return []
    grid = np.arange(times[0], times[-1] + 1e-9, thresholds.window)
    if len(grid) < 2:
        return []
    at = np.stack([np.interp(grid, times, positions[:, k]) for k in range(3)], axis=1)
    moving = np.linalg.norm(np.diff(at, axis=0), axis=1) > thresholds.motion
    runs: list[list[float]] = []
    for i in np.flatnonzero(moving):
        begin, end = float(grid[i]), float(grid[i + 1])
        gap = begin - runs[-1][1] if runs else math.inf
        if gap < 1e-9 or gap < thresholds.merge_gap - 1e-9:  # contiguous, or a short pause
            runs[-1][1] = end
        else:
            runs.append([begin, end])
    return [(b, e) for b, e in runs if e - b >= thresholds.min_segment - 1e-9]


def _track(stream: Stream, name: str) -> tuple[np.ndarray, np.ndarray]:
    rows = [(s.t, *s.poses[name]) for s in stream.samples if name in s.poses]
    if not rows:
        return np.empty(0), np.empty((0, 7))
    data = np.array([r if len(r) == 8 else (*r[:4], 0.0, 0.0, 0.0, 1.0) for r in rows],
                    dtype=np.float64)
    return data[:, 0], data[:, 1:]


def _pose_at(track: tuple[np.ndarray, np.ndarray], t: float) -> np.ndarray:
    times, poses = track
    i = int(np.searchsorted(times, t, side="right")) - 1
    return poses[max(i, 0)]


def _half_extents(dimensions: Sequence[float], quaternion: np.ndarray) -> np.ndarray:
    """World-frame half extents of a box of ``dimensions`` at orientation ``quaternion``."""
    x, y, z, w = quaternion
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return np.abs(rotation) @ (np.asarray(dimensions, dtype=np.float64) / 2)


def _tilt_degrees(q0: np.ndarray, q1: np.ndarray) -> float:
    """Angle between the body's z axis at the two orientations."""
    def z_axis(q):
        x, y, z, w = q
        return np.array([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)])
    cos = float(np.clip(z_axis(q0) @ z_axis(q1), -1.0, 1.0))
    return math.degrees(math.acos(cos))


def _relation(stream: Stream, tool: str, t: float, tracks, thresholds: Thresholds
              ) -> tuple[str | None, str | None, dict]:
    """(insert | stack | None, the other object, evidence) of ``tool`` at time ``t``."""
    pose = _pose_at(tracks[tool], t)
    tool_half = _half_extents(stream.dimensions.get(tool, (0.0, 0.0, 0.0)), pose[3:])
    bottom = pose[2] - tool_half[2]
    best: tuple[str | None, str | None, dict] = (None, None, {})
    for other, track in tracks.items():
        if other == tool or other not in stream.dimensions or len(track[0]) == 0:
            continue
        o = _pose_at(track, t)
        half = _half_extents(stream.dimensions[other], o[3:])
        offset = np.abs(pose[:2] - o[:2])
        if np.any(offset > half[:2]):
            continue
        top, floor = o[2] + half[2], o[2] - half[2]
        evidence = {"with": other, "offset_m": [round(float(v), 4) for v in offset],
                    "gap_m": round(float(bottom - top), 4)}
        if floor - thresholds.rest_tolerance <= bottom < top - thresholds.rest_tolerance:
            return "insert", other, evidence
        if abs(bottom - top) <= thresholds.rest_tolerance:
            best = ("stack", other, evidence)
    return best


def _classify(stream: Stream, tool: str, start: float, end: float, held: bool,
              tracks, thresholds: Thresholds) -> tuple[str | None, str | None, dict]:
    times, poses = tracks[tool]
    inside = (times >= start) & (times <= end)
    first = _pose_at(tracks[tool], start)
    last = _pose_at(tracks[tool], end)
    during = poses[inside] if inside.any() else np.stack([first, last])
    lift = float(during[:, 2].max() - first[2])
    travel = float(np.linalg.norm(during[:, :2] - first[:2], axis=1).max())
    moved = float(np.linalg.norm(last[:3] - first[:3]))
    tilt = _tilt_degrees(first[3:], last[3:])
    evidence: dict[str, object] = {
        "lift_m": round(lift, 4), "travel_m": round(travel, 4),
        "displacement_m": round(moved, 4), "tilt_deg": round(tilt, 1),
        "final_position": [round(float(v), 4) for v in last[:3]], "held_at_end": held}
    carried = lift >= thresholds.lift and travel >= thresholds.carry_distance
    if held:
        return ("carry" if carried else None), None, evidence
    relation, other, detail = _relation(stream, tool, end, tracks, thresholds)
    evidence.update(detail)
    if relation is not None:
        return relation, other, evidence
    if moved >= thresholds.place_distance:
        if tilt > thresholds.upright:
            return None, None, {**evidence, "failed": "not upright"}
        if abs(float(last[2] - first[2])) > 0.5:
            return None, None, {**evidence, "failed": "fell off the support"}
        return "place", None, evidence
    return ("carry" if carried else None), None, evidence


def segment(stream: Stream, thresholds: Thresholds = Thresholds()) -> list[Segment]:
    """The actions in ``stream``, in time order."""
    tracks = {name: _track(stream, name) for name in stream.objects()}
    motions = {name: motion_segments(t, p[:, :3], thresholds) for name, (t, p) in tracks.items()
               if len(t) > 1}
    if not stream.samples:
        return []
    stream_end = stream.samples[-1].t
    out: list[Segment] = []
    if stream.has_gripper:
        grasps = grasp_intervals(stream.samples, thresholds)
        for k, (start, release, slipped) in enumerate(grasps):
            until = release if release is not None else stream_end
            tool = _moved_most(tracks, start, until)
            if tool is None:
                continue
            if release is None:
                action, affected, evidence = _classify(stream, tool, start, stream_end, True,
                                                       tracks, thresholds)
                end = stream_end
            else:
                following = grasps[k + 1][0] if k + 1 < len(grasps) else stream_end
                end = min(following, release + thresholds.settle, stream_end)
                action, affected, evidence = _classify(stream, tool, start, end, False,
                                                       tracks, thresholds)
                if slipped and _fell(tracks[tool], release, end, thresholds):
                    action, affected = None, None
                    evidence = {**evidence, "failed": "slipped out of the gripper"}
            out.append(Segment(start, end, tool, affected, action, "gripper", evidence))
    else:
        for name, runs in motions.items():
            for start, end in runs:
                action, affected, evidence = _classify(stream, name, start, end, False,
                                                       tracks, thresholds)
                out.append(Segment(start, end, name, affected, action, "motion", evidence))
    out.sort(key=lambda s: (s.start, s.tool))
    return out


def _fell(track: tuple[np.ndarray, np.ndarray], release: float, end: float,
          thresholds: Thresholds) -> bool:
    """The object sank more than ``rest_tolerance`` after the grip was lost: it slipped.
    A grip lost while the object sits still on something (a rim squeezed out from
    between the pads as a bowl touches down) lets it go where it is: a release."""
    times, poses = track
    after = poses[(times >= release) & (times <= end)]
    if len(after) == 0:
        return True
    return float(_pose_at(track, release)[2] - after[:, 2].min()) > thresholds.rest_tolerance


def _moved_most(tracks, start: float, end: float) -> str | None:
    """The object that moved farthest between ``start`` and ``end`` (the one in the hand)."""
    best, distance = None, 0.0
    for name, track in tracks.items():
        times, poses = track
        if len(times) == 0:
            continue
        inside = poses[(times >= start) & (times <= end)][:, :3]
        if len(inside) == 0:
            continue
        d = float(np.linalg.norm(inside - _pose_at(track, start)[:3], axis=1).max())
        if d > distance:
            best, distance = name, d
    return best if distance > 0.01 else None


# --- reading and writing streams -------------------------------------------------------

def _number(value: object, where: str) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise StreamError(f"{value!r} is not a number", field=where) from None
    if not math.isfinite(number):
        raise StreamError("numbers must be finite", field=where)
    return number


def _pose(value: object, where: str) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) not in (3, 7):
        raise StreamError("a pose is [x, y, z] or [x, y, z, qx, qy, qz, qw]", field=where)
    return tuple(_number(v, f"{where}.{i}") for i, v in enumerate(value))


def _check_order(samples: list[Sample]) -> None:
    for i in range(1, len(samples)):
        if samples[i].t < samples[i - 1].t:
            raise StreamError("samples must be in time order", field=f"line {i + 1}.t")


def read_jsonl(lines: Iterable[str]) -> Stream:
    """A stream in JSON lines: an optional header ``{"objects": {name: {"dimensions":
    [x, y, z]}}}``, then one sample per line ``{"t": s, "gripper": m, "force": N,
    "poses": {name: [x, y, z(, qx, qy, qz, qw)]}}`` (gripper and force optional)."""
    samples: list[Sample] = []
    dimensions: dict[str, tuple[float, float, float]] = {}
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        where = f"line {number}"
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            raise StreamError(f"not JSON: {error.msg}", field=where) from None
        if not isinstance(record, dict):
            raise StreamError("each line is a JSON object", field=where)
        if "objects" in record and "t" not in record:
            if not isinstance(record["objects"], dict):
                raise StreamError("objects map names to {dimensions}", field=f"{where}.objects")
            for name, body in record["objects"].items():
                dims = body.get("dimensions") if isinstance(body, dict) else None
                if not isinstance(dims, list) or len(dims) != 3:
                    raise StreamError("dimensions are [x, y, z]",
                                      field=f"{where}.objects.{name}.dimensions")
                dimensions[name] = tuple(_number(d, f"{where}.objects.{name}.dimensions")
                                         for d in dims)  # type: ignore[assignment]
            continue
        if "t" not in record:
            raise StreamError("a sample needs t", field=f"{where}.t")
        poses = record.get("poses") or {}
        if not isinstance(poses, dict):
            raise StreamError("poses map object names to poses", field=f"{where}.poses")
        samples.append(Sample(
            t=_number(record["t"], f"{where}.t"),
            poses={name: _pose(p, f"{where}.poses.{name}") for name, p in poses.items()},
            gripper=None if record.get("gripper") is None
            else _number(record["gripper"], f"{where}.gripper"),
            force=None if record.get("force") is None
            else _number(record["force"], f"{where}.force")))
    _check_order(samples)
    return Stream(tuple(samples), dimensions)


_AXES = ("x", "y", "z", "qx", "qy", "qz", "qw")


def read_csv(text: str) -> Stream:
    """A stream in CSV: a header ``t[,gripper][,force],<object>.x,<object>.y,<object>.z
    [,<object>.qx,...,<object>.qw],...``, then one sample per row; an empty pose cell
    means the object was not tracked at that instant."""
    try:
        rows = list(csv.reader(io.StringIO(text)))
    except csv.Error as error:
        raise StreamError(f"not CSV: {error}", field="body") from None
    if not rows:
        raise StreamError("empty CSV", field="line 1")
    header, reader = [h.strip() for h in rows[0]], iter(rows[1:])
    if not header or header[0] != "t":
        raise StreamError("the first column is t", field="line 1.t")
    columns: dict[str, dict[str, int]] = {}
    for i, name in enumerate(header[1:], start=1):
        if name in ("gripper", "force"):
            continue
        obj, _, axis = name.rpartition(".")
        if not obj or axis not in _AXES:
            raise StreamError(f"column {name!r} is not <object>.<{'|'.join(_AXES)}>",
                              field=f"line 1.{name}")
        columns.setdefault(obj, {})[axis] = i
    for obj, axes in columns.items():
        if not {"x", "y", "z"} <= set(axes) or (len(axes) not in (3, 7)):
            raise StreamError("an object needs x, y, z (and all of qx..qw or none)",
                              field=f"line 1.{obj}")
    samples = []
    for number, row in enumerate(reader, start=2):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise StreamError(f"{len(row)} cells for {len(header)} columns", field=f"line {number}")
        where = f"line {number}"
        poses = {}
        for obj, axes in columns.items():
            cells = [row[axes[a]].strip() for a in _AXES if a in axes]
            if all(not c for c in cells):
                continue
            poses[obj] = tuple(_number(c, f"{where}.{obj}") for c in cells)
        value = {k: row[header.index(k)].strip() for k in ("gripper", "force") if k in header}
        samples.append(Sample(
            t=_number(row[0], f"{where}.t"), poses=poses,
            gripper=_number(value["gripper"], f"{where}.gripper") if value.get("gripper") else None,
            force=_number(value["force"], f"{where}.force") if value.get("force") else None))
    _check_order(samples)
    return Stream(tuple(samples))


def write_jsonl(stream: Stream) -> str:
    """The JSON-lines form read by :func:`read_jsonl` (header, then samples)."""
    lines = []
    if stream.dimensions:
        lines.append(json.dumps({"objects": {n: {"dimensions": list(d)}
                                             for n, d in stream.dimensions.items()}}))
    for s in stream.samples:
        record: dict[str, object] = {"t": round(s.t, 4)}
        if s.gripper is not None:
            record["gripper"] = round(s.gripper, 5)
        if s.force is not None:
            record["force"] = round(s.force, 3)
        record["poses"] = {n: [round(v, 5) for v in p] for n, p in s.poses.items()}
        lines.append(json.dumps(record, separators=(",", ":")))
    return "\n".join(lines) + "\n"


def with_dimensions(stream: Stream, dimensions: Mapping[str, Sequence[float]]) -> Stream:
    """``stream`` with bodies' dimensions added (the header's win where both give one)."""
    merged = {n: tuple(float(v) for v in d) for n, d in dimensions.items()}
    merged.update(stream.dimensions)
    return replace(stream, dimensions=merged)  # type: ignore[arg-type]
