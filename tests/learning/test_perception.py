"""Action perception on streams: grasp events from the gripper's force, object-motion
segments under the noise rules of paper 004 (blips dropped, tracking gaps merged), and
action types from distances and spatial relations."""

from __future__ import annotations

import numpy as np
import pytest

from learning.perception import (
    Sample,
    Stream,
    StreamError,
    Thresholds,
    motion_segments,
    read_csv,
    read_jsonl,
    segment,
    write_jsonl,
)

RATE = 50  # samples per second
TABLE = 0.625
CUBE = (0.05, 0.05, 0.05)
CUP = (0.08, 0.08, 0.10)
PLATE = (0.20, 0.20, 0.02)


def _path(keys: list[tuple[float, tuple[float, float, float]]], t: np.ndarray) -> np.ndarray:
    times = [k[0] for k in keys]
    return np.stack([np.interp(t, times, [k[1][a] for k in keys]) for a in range(3)], axis=1)


def _stream(duration, objects, force=None, opening=None, dims=None) -> Stream:
    """Samples at RATE Hz; ``objects``: name → keyframes (time, position); ``force`` and
    ``opening``: keyframes (time, value) of the gripper."""
    t = np.arange(0, duration + 1e-9, 1 / RATE)
    paths = {n: _path(k, t) for n, k in objects.items()}
    f = np.interp(t, *zip(*force)) if force else None
    g = np.interp(t, *zip(*opening)) if opening else None
    samples = tuple(Sample(float(ti), {n: tuple(p[i]) for n, p in paths.items()},
                           None if g is None else float(g[i]), None if f is None else float(f[i]))
                    for i, ti in enumerate(t))
    return Stream(samples, dims or {})


def _on(z, dims):  # centre height of a body resting on a surface at z
    return z + dims[2] / 2


def _grasped(t0, t1):
    """Grip force on from t0 to t1 (fingers at 0.05 m on the object, then opened)."""
    return ([(0, 0), (t0 - 0.05, 0), (t0, 10), (t1, 10), (t1 + 0.05, 0), (99, 0)],
            [(0, 0.09), (t0 - 0.1, 0.09), (t0, 0.05), (t1, 0.05), (t1 + 0.1, 0.09), (99, 0.09)])


def test_a_stack_is_segmented_at_the_grasp_and_names_tool_and_affected():
    a, b = (0.6, -0.2, _on(TABLE, CUBE)), (0.6, 0.1, _on(TABLE, CUBE))
    top = (0.6, 0.1, _on(b[2] + CUBE[2] / 2, CUBE))
    force, opening = _grasped(1.0, 4.0)
    stream = _stream(6.5, {"a": [(0, a), (1.0, a), (1.8, (0.6, -0.2, 0.80)),
                                 (3.2, (0.6, 0.1, 0.80)), (4.0, top), (9, top)],
                           "b": [(0, b), (9, b)]},
                     force, opening, {"a": CUBE, "b": CUBE})
    [s] = segment(stream)
    assert (s.action, s.tool, s.affected, s.source) == ("stack", "a", "b", "gripper")
    assert s.start == pytest.approx(1.0, abs=0.05)  # the force reaches 2 N at 0.96 s
    assert s.end == pytest.approx(6.06, abs=0.03)  # 2 s after the release (force < 1 N)


def test_a_ball_that_rolled_off_is_not_a_stack():
    ball = (0.06, 0.06, 0.06)
    a, b = (0.6, -0.2, _on(TABLE, ball)), (0.6, 0.1, _on(TABLE, CUBE))
    on_top = (0.6, 0.1, b[2] + CUBE[2] / 2 + ball[2] / 2)
    rolled = (0.6, 0.25, _on(TABLE, ball))
    force, opening = _grasped(1.0, 4.0)
    stream = _stream(6.5, {"a": [(0, a), (1.0, a), (1.8, (0.6, -0.2, 0.8)), (3.2, (0.6, 0.1, 0.8)),
                                 (4.0, on_top), (4.4, on_top), (5.2, rolled), (9, rolled)],
                           "b": [(0, b), (9, b)]}, force, opening, {"a": ball, "b": CUBE})
    [s] = segment(stream)
    assert s.action != "stack" and s.affected is None


def test_insert_into_a_cup_but_not_into_a_plate():
    start = (0.6, -0.2, _on(TABLE, CUBE))
    cup_at, plate_at = (0.6, 0.1, _on(TABLE, CUP)), (0.6, 0.1, _on(TABLE, PLATE))
    force, opening = _grasped(1.0, 4.0)
    inside = (0.6, 0.1, TABLE + 0.01 + CUBE[2] / 2)  # on the cup's floor, below its rim
    on_plate = (0.6, 0.1, TABLE + PLATE[2] + CUBE[2] / 2)
    for container, at, end, expected in (("cup", cup_at, inside, "insert"),
                                         ("plate", plate_at, on_plate, "stack")):
        dims = {"cube": CUBE, container: CUP if container == "cup" else PLATE}
        stream = _stream(6.5, {"cube": [(0, start), (1.0, start), (1.8, (0.6, -0.2, 0.85)),
                                        (3.2, (0.6, 0.1, 0.85)), (4.0, end), (9, end)],
                               container: [(0, at), (9, at)]}, force, opening, dims)
        [s] = segment(stream)
        assert (s.action, s.affected) == (expected, container)


def test_carry_held_at_the_end_place_and_a_slip():
    start = (0.6, -0.2, _on(TABLE, CUBE))
    carried = [(0, start), (1.0, start), (1.8, (0.6, -0.2, 0.80)), (3.0, (0.6, 0.1, 0.80)),
               (9, (0.6, 0.1, 0.80))]
    force = [(0, 0), (0.95, 0), (1.0, 10), (99, 10)]
    held = _stream(4.5, {"cube": carried}, force, [(0, 0.09), (1.0, 0.05), (99, 0.05)],
                   {"cube": CUBE})
    [s] = segment(held)
    assert (s.action, s.evidence["held_at_end"]) == ("carry", True)

    placed_at = (0.6, 0.1, _on(TABLE, CUBE))
    f, g = _grasped(1.0, 3.5)
    placed = _stream(6.0, {"cube": carried[:4] + [(3.5, placed_at), (9, placed_at)]}, f, g,
                     {"cube": CUBE})
    [s] = segment(placed)
    assert s.action == "place" and s.evidence["displacement_m"] > 0.25

    # Force lost while the fingers close on through the object: it slipped, nobody let go.
    dropped = (0.6, -0.2, _on(TABLE, CUBE))
    slip = _stream(4.0, {"cube": [(0, start), (1.0, start), (1.6, (0.6, -0.2, 0.72)),
                                  (1.8, (0.6, -0.2, 0.72)), (2.0, dropped), (9, dropped)]},
                   [(0, 0), (0.95, 0), (1.0, 10), (1.8, 10), (1.85, 0), (99, 0)],
                   [(0, 0.09), (1.0, 0.05), (1.8, 0.05), (1.9, 0.0), (99, 0.0)], {"cube": CUBE})
    [s] = segment(slip)
    assert s.action is None and s.evidence["failed"] == "slipped out of the gripper"

    # The same loss of grip with the cube already resting where it was lowered to (a rim
    # squeezed out from between the pads as a bowl touches down): set down, not slipped.
    resting = (0.6, 0.1, _on(TABLE, CUBE))
    set_down = _stream(4.5, {"cube": [(0, start), (1.0, start), (1.6, (0.6, -0.2, 0.80)),
                                      (2.6, (0.6, 0.1, 0.80)), (3.2, resting),
                                      (9, resting)]},
                       [(0, 0), (0.95, 0), (1.0, 10), (3.3, 10), (3.35, 0), (99, 0)],
                       [(0, 0.09), (1.0, 0.05), (3.3, 0.05), (3.4, 0.0), (99, 0.0)],
                       {"cube": CUBE})
    [s] = segment(set_down)
    assert s.action == "place" and "failed" not in s.evidence


def test_noise_rules_drop_blips_and_merge_tracking_gaps():
    t = np.arange(0, 6, 1 / RATE)
    x = np.zeros_like(t)
    blip = (t >= 0.5) & (t < 0.7)                   # 200 ms tap: dropped
    x[blip] = np.linspace(0, 0.03, blip.sum())
    x[t >= 0.7] = 0.03
    move = (t >= 2.0) & (t < 4.0)                   # a 2 s carry ...
    x[move] = 0.03 + np.linspace(0, 0.4, move.sum())
    x[t >= 4.0] = 0.43
    frozen = (t >= 2.9) & (t < 3.1)                 # ... with a 200 ms tracking loss
    x[frozen] = x[np.flatnonzero(frozen)[0]]
    positions = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    [(begin, end)] = motion_segments(t, positions)
    assert begin == pytest.approx(2.0, abs=0.11) and end == pytest.approx(4.0, abs=0.11)
    # A longer loss (600 ms) splits the carry in two, each long enough to stay.
    frozen = (t >= 2.7) & (t < 3.3)
    x2 = x.copy()
    x2[frozen] = x2[np.flatnonzero(frozen)[0]]
    positions[:, 0] = x2
    assert len(motion_segments(t, positions)) == 2
    # Without the merge rule the 200 ms loss would split it as well.
    positions[:, 0] = x
    assert len(motion_segments(t, positions, Thresholds(merge_gap=0.0))) == 2


def test_motion_only_streams_are_segmented_by_object_motion():
    start, end = (0.6, -0.2, _on(TABLE, CUBE)), (0.6, 0.2, _on(TABLE, CUBE))
    stream = _stream(5.0, {"cube": [(0, start), (1.0, start), (1.5, (0.6, -0.2, 0.8)),
                                    (2.5, (0.6, 0.2, 0.8)), (3.0, end), (9, end)]},
                     dims={"cube": CUBE})
    [s] = segment(stream)
    assert (s.source, s.action) == ("motion", "place")
    assert s.start == pytest.approx(1.0, abs=0.11) and s.end == pytest.approx(3.0, abs=0.11)


def test_jsonl_and_csv_round_trip_and_name_bad_fields():
    start = (0.6, -0.2, _on(TABLE, CUBE))
    force, opening = _grasped(1.0, 3.0)
    stream = _stream(4.0, {"cube": [(0, start), (1.0, start), (2.0, (0.6, 0.1, 0.8)),
                                    (3.0, (0.6, 0.1, _on(TABLE, CUBE))), (9, (0.6, 0.1, 0.65))]},
                     force, opening, {"cube": CUBE})
    again = read_jsonl(write_jsonl(stream).splitlines())
    assert again.dimensions == {"cube": CUBE}
    assert [s.action for s in segment(again)] == [s.action for s in segment(stream)]
    rows = ["t,gripper,force,cube.x,cube.y,cube.z"] + [
        f"{s.t},{s.gripper},{s.force},{','.join(map(str, s.poses['cube']))}" for s in stream.samples]
    from_csv = read_csv("\n".join(rows))
    from dataclasses import replace
    assert [s.action for s in segment(replace(from_csv, dimensions={"cube": CUBE}))] == ["place"]

    with pytest.raises(StreamError) as error:
        read_jsonl(['{"t": 0, "poses": {"cube": [0, 0]}}'])
    assert error.value.field == "line 1.poses.cube"
    with pytest.raises(StreamError) as error:
        read_jsonl(['{"t": 1, "poses": {}}', '{"t": 0.5, "poses": {}}'])
    assert error.value.field == "line 2.t"
    with pytest.raises(StreamError) as error:
        read_jsonl(['{"t": NaN, "poses": {}}'])
    assert error.value.field == "line 1.t"
    with pytest.raises(StreamError) as error:
        read_csv("t,cube.x,cube.y\n0,1,2\n")
    assert error.value.field == "line 1.cube"
    with pytest.raises(StreamError) as error:
        read_csv("t,cube.x,cube.y,cube.z\n0,1,2,oops\n")
    assert error.value.field == "line 2.cube"


STREAMS = __import__("pathlib").Path(__file__).parent / "streams"


def test_a_committed_simulator_stream_is_segmented_into_one_stack():
    """Recorded from the simulated PR2 stacking the Red Cube on the Blue Cube (30 Hz)."""
    stream = read_jsonl((STREAMS / "stack_red_cube_on_blue_cube.jsonl").read_text().splitlines())
    [s] = segment(stream)
    assert (s.action, s.tool, s.affected, s.source) == ("stack", "Red Cube", "Blue Cube",
                                                        "gripper")
    # The grasp begins when the pads close on the cube and is read 2 s after the release.
    forces = [(x.t, x.force) for x in stream.samples]
    grasp = next(t for t, f in forces if f >= Thresholds().grasp_force)
    assert s.start == pytest.approx(grasp)
    assert 0 < s.start < s.end <= stream.samples[-1].t
