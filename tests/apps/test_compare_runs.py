"""compare_runs, the before/after check of a refactor: bags compared by decoded content (CDR
padding and a command's pid do not count), stamp by stamp up to the common end; JSON by key
without the wall-clock keys; the exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from kite_gu import bag as kbag
from kite_gu.apps import compare_runs

JS = "sensor_msgs/msg/JointState"


def _joint_state(store, stamp_ns: int, value: float, frame: str = ""):
    JointState = store.types[JS]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    return JointState(
        header=Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=frame),
        name=["steering"],
        position=np.array([value]),
        velocity=np.array([], dtype=np.float64),
        effort=np.array([], dtype=np.float64),
    )


def _write(path: Path, msgs: list[tuple[str, bytes]]) -> Path:
    from mcap.writer import Writer

    path.mkdir(parents=True)
    with open(path / "b.mcap", "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="test")
        schema = w.register_schema(name=JS, encoding="ros2msg", data=b"")
        channels: dict[str, int] = {}
        for i, (topic, data) in enumerate(msgs):
            if topic not in channels:
                channels[topic] = w.register_channel(topic, "cdr", schema)
            w.add_message(channels[topic], log_time=i, data=data, publish_time=i)
        w.finish()
    return path


def _run(store, values, frame="controller_node:123", topic="/gu/steering_cmd", pad=0):
    out = []
    for k, v in enumerate(values):
        raw = bytearray(store.serialize_cdr(_joint_state(store, k * 10_000_000, v, frame), JS))
        if pad:  # a padding byte after the frame id, as rclpy leaves it: garbage
            n = 4 + 8 + 4 + len(frame) + 1
            raw[n] = pad
        out.append((topic, bytes(raw)))
    return out


def test_bags_equal_in_content_are_the_same(tmp_path, capsys):
    store = kbag.jazzy_typestore()
    a = _write(tmp_path / "a", _run(store, [0.0, 0.1, 0.2]))
    # other padding garbage, another pid, and one more step at the end (the run went on)
    b = _write(tmp_path / "b", _run(store, [0.0, 0.1, 0.2, 0.3], "controller_node:9", pad=0xAB))
    assert compare_runs.main([str(a), str(b)]) == 0
    assert "1 identical, 0 differ" in capsys.readouterr().out


def test_a_changed_message_is_found_with_its_stamp(tmp_path, capsys):
    store = kbag.jazzy_typestore()
    a = _write(tmp_path / "a", _run(store, [0.0, 0.1, 0.2]))
    b = _write(tmp_path / "b", _run(store, [0.0, 0.1, 0.25]))
    c = _write(tmp_path / "c", _run(store, [0.0, 0.1, 0.2], topic="/other"))
    assert compare_runs.main([str(a), str(b)]) == 1
    out = capsys.readouterr().out
    assert "/gu/steering_cmd: 1 of 3 stamps differ in content, the first at t = 0.020 s" in out
    assert compare_runs.main([str(a), str(c)]) == 1
    out = capsys.readouterr().out
    assert "/gu/steering_cmd: only in A" in out and "/other: only in B" in out


def test_json_by_key_without_wall_clock_keys(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "m.json").write_text(json.dumps({"x": [1.0, 2.0], "wall_time": 3.0, "n": float("nan")}))
    (b / "m.json").write_text(json.dumps({"x": [1.0, 2.0], "wall_time": 9.0, "n": float("nan")}))
    assert compare_runs.main([str(a), str(b)]) == 0
    (b / "m.json").write_text(json.dumps({"x": [1.0, 2.5], "wall_time": 9.0, "n": float("nan")}))
    (b / "only_b.csv").write_text("1\n")
    assert compare_runs.main([str(a), str(b)]) == 1
    out = capsys.readouterr().out
    assert "/x[1]: 2.0 against 2.5" in out and "only_b.csv: only in B" in out


def test_unreadable_input_exits_2(tmp_path, capsys):
    (tmp_path / "x.mcap").write_bytes(b"not a bag")
    assert compare_runs.main([str(tmp_path / "x.mcap"), str(tmp_path / "x.mcap")]) == 2
    assert compare_runs.main([str(tmp_path / "missing"), str(tmp_path)]) == 2
    assert "error" in capsys.readouterr().err
