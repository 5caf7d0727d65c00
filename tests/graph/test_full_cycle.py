"""The whole graph through scripts/full_cycle.sh: the elevation controller two cycles (the
relaunch included), the velocity-angle one one cycle, on a shorter line range (50 -> 110 m:
about 100 s a cycle instead of 170 s, the graph's time is most of the suite's), every node its
own process over DDS, recorded to a bag; the bag against the interface doc. The default
scenario's three cycles are flown in-process (tests/core/test_control.py) and through the graph by
the main job and the reproduction."""

from __future__ import annotations

import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from kite_gu.ros import interface as itf

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "full_cycle.sh"

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def _run(out: Path, *args: str, timeout: float = 600.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(SCRIPT), "--out", str(out), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


#: the line range of these runs (the default reels out to 150 m)
SHORT = ("--set", "control.supervisor.max_length=110")
CYCLES = {"elevation": 2, "velocity-angle": 1}
VIZ = {"elevation"}
"""the runs flown with the live view (--viz): one is enough, each process costs the suite time"""


@pytest.fixture(scope="module", params=list(CYCLES))
def flown(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param.replace("-", "_"))
    cycles = str(CYCLES[request.param])
    viz = ("--viz",) if request.param in VIZ else ()
    proc = _run(out, "--retraction", request.param, "--cycles", cycles, *viz, *SHORT)
    return request.param, out, proc


def test_the_cycles_complete_through_the_graph(flown):
    name, out, proc = flown
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["complete_cycles"] == CYCLES[name]
    assert m["within_safety_bounds"]
    assert m["missed_deadlines"] == 0
    # nothing lost: every step's messages, every latched reel-in change (the summary says it)
    assert m["bag_completeness"]["complete"], m["bag_completeness"]
    assert "0 lost, 0 repeated;" in proc.stdout and "(complete)" in proc.stdout
    for c in m["cycles"]:
        assert c["complete"]
        assert c["net_energy"] > 0.0, c
        assert c["retraction_tracking_error"] < 0.25, c
    assert "cycle" in proc.stdout  # the per-cycle table


def test_bag_holds_every_documented_topic(flown):
    from kite_gu import bag as kbag

    name, out, proc = flown
    bag = out / "bag"
    assert (bag / "metadata.yaml").exists()
    types = {
        itf.CLOCK: "rosgraph_msgs/msg/Clock",
        itf.LINE_ANGLES: "sensor_msgs/msg/JointState",
        itf.DRUMS: "sensor_msgs/msg/JointState",
        itf.WIND: "geometry_msgs/msg/Vector3Stamped",
        itf.STEERING_CMD: "sensor_msgs/msg/JointState",
        itf.MAIN_DRUM_CMD: "sensor_msgs/msg/JointState",
        itf.PHASE: "std_msgs/msg/String",
        itf.CONTROLLER_STATE: "sensor_msgs/msg/JointState",
        itf.ESTIMATE: "sensor_msgs/msg/JointState",
        itf.ESTIMATED_WIND: "geometry_msgs/msg/Vector3Stamped",
        itf.REELING_STATE: "sensor_msgs/msg/JointState",
        itf.SIM_ODOM: "nav_msgs/msg/Odometry",
        itf.SIM_WIND: "geometry_msgs/msg/Vector3Stamped",
        itf.SIM_STATE: "sensor_msgs/msg/JointState",
        itf.DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
        "/rosout": "rcl_interfaces/msg/Log",
    }
    if name in VIZ:
        types[itf.VIZ_MARKERS] = "visualization_msgs/msg/MarkerArray"
    names = {
        itf.LINE_ANGLES: itf.LINE_ANGLE_NAMES,
        itf.DRUMS: itf.DRUM_NAMES,
        itf.STEERING_CMD: itf.STEERING_NAMES,
        itf.MAIN_DRUM_CMD: itf.MAIN_DRUM_NAMES,
        itf.ESTIMATE: itf.ESTIMATE_NAMES,
        itf.CONTROLLER_STATE: itf.CONTROLLER_NAMES,
        itf.SIM_STATE: itf.SIM_STATE_NAMES,
    }
    with kbag.open_bag(bag) as reader:
        have = {c.topic: c.msgtype for c in reader.connections}
        for topic, msgtype in types.items():
            assert have.get(topic) == msgtype, (topic, have.get(topic))
        counts: dict[str, int] = {}
        phases = []
        checked: set[str] = set()
        for conn, _, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == itf.PHASE:
                phases.append(kbag.decode(reader, conn.msgtype, raw).data)
            if conn.topic in names and conn.topic not in checked:
                msg = kbag.decode(reader, conn.msgtype, raw)
                assert tuple(msg.name) == names[conn.topic], conn.topic
                checked.add(conn.topic)
    assert checked == set(names)
    # lockstep: one sample of each stream and one command of each kind per control period
    n = counts[itf.SIM_STATE]
    assert n > CYCLES[name] * 80 * 100  # a cycle is more than 80 s at 100 Hz
    for topic in (itf.LINE_ANGLES, itf.DRUMS, itf.STEERING_CMD, itf.MAIN_DRUM_CMD, itf.ESTIMATE):
        assert abs(counts[topic] - n) <= 2, (topic, counts[topic], n)
    assert math.isclose(counts[itf.WIND], n / 10, rel_tol=0.01, abs_tol=2)
    assert phases == ["traction", "transition", "retraction"] * CYCLES[name] + ["done"], phases
    if name in VIZ:  # the live view: viz_node at 10 arrays per second of the estimates' stamps
        assert math.isclose(counts[itf.VIZ_MARKERS], counts[itf.ESTIMATE] / 10, abs_tol=2)
    else:
        assert itf.VIZ_MARKERS not in counts


def test_the_markers_open_in_the_mcap_library(flown):
    """The bag's /viz/markers read by the mcap library's own ROS 2 decoder (what other tools
    use): every array in frame gu, with the view's markers, the tether ending at the wing."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    name, out, _ = flown
    if name not in VIZ:
        pytest.skip("flown without --viz")
    (path,) = (out / "bag").glob("*.mcap")
    n = 0
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, _, _, arr in reader.iter_decoded_messages(topics=[itf.VIZ_MARKERS]):
            n += 1
            by_ns = {m.ns: m for m in arr.markers}
            assert {m.header.frame_id for m in arr.markers} == {"gu"}
            assert {"tether", "wing", "wind", "window_border", "phase"} <= set(by_ns)
            wing, end = by_ns["wing"].pose.position, by_ns["tether"].points[-1]
            assert (end.x, end.y, end.z) == pytest.approx((wing.x, wing.y, wing.z))
            assert wing.z > 0.0  # the wing flies above the ground unit
    assert n > 100


def test_bad_options_are_refused(tmp_path):
    proc = _run(tmp_path / "x", "--cycles", "zero", timeout=120)
    assert proc.returncode == 2
    assert "--cycles" in proc.stderr
    proc = _run(tmp_path / "y", "--retraction", "sideways", timeout=120)
    assert proc.returncode == 2 and "--retraction" in proc.stderr
    proc = _run(tmp_path / "z", "--set", "control.supervisor.min_length=500", timeout=120)
    assert proc.returncode == 2 and "min_length" in proc.stderr
    proc = _run(tmp_path / "w", "--compression", "lz5", timeout=120)
    assert proc.returncode == 2 and "--compression" in proc.stderr
    proc = _run(tmp_path / "v", "--foxglove", "--foxglove-port", "70000", timeout=120)
    assert proc.returncode == 2 and "--foxglove-port" in proc.stderr


def test_realtime_foxglove_serves_the_flying_graph(tmp_path):
    """--realtime --foxglove: a Foxglove protocol client connects to the bridge while the
    graph flies in real time and decodes a /gu/line_angles sample of the sim and a
    /viz/markers array of viz_node (frame gu, the tether ending above the ground)."""
    import asyncio

    from rclpy.serialization import deserialize_message
    from rosutil import bridge_port, foxglove_collect
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    out = tmp_path / "fox"
    args = ["--realtime", "--foxglove", "--foxglove-port", "0", "--no-record"]
    args += ["--cycles", "1", "--max-sim-time", "8"]
    proc = subprocess.Popen(
        ["bash", str(SCRIPT), "--out", str(out), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    log = out / "logs" / "foxglove_bridge.log"
    try:
        port = bridge_port(lambda: log.read_text() if log.exists() else "", timeout=120.0)
        # one connection for all of it, while the 8 s run flies; the ground unit's own topics
        # once the bridge has discovered them (it polls the graph; sim_node starts with the
        # other nodes, so its samples can come first)
        control = {itf.ESTIMATE, itf.CONTROLLER_STATE}
        _, channels, first = asyncio.run(
            foxglove_collect(port, [itf.LINE_ANGLES, itf.VIZ_MARKERS], control, 60.0)
        )
        ch, data = first[itf.LINE_ANGLES]
        assert ch["schemaName"] == "sensor_msgs/msg/JointState" and ch["encoding"] == "cdr"
        angles = deserialize_message(data, JointState)
        assert tuple(angles.name) == itf.LINE_ANGLE_NAMES
        assert 0.0 < angles.position[1] < math.pi / 2  # the elevation of a flying wing
        ch, data = first[itf.VIZ_MARKERS]
        assert ch["schemaName"] == "visualization_msgs/msg/MarkerArray"
        arr = deserialize_message(data, MarkerArray)
        tether = next(m for m in arr.markers if m.ns == "tether")
        assert tether.header.frame_id == "gu" and tether.points[-1].z > 0.0
        assert {c["topic"] for c in channels.values()} >= control
    finally:
        text, _ = proc.communicate(timeout=300)
    assert "sim-time limit 8.0 s reached" in text, text[-3000:]


def test_a_settings_schedule_flies_through_the_graph_on_the_estimated_wind(tmp_path):
    """--schedule FILE: the controller picks its settings at the traction start on the
    estimated wind (here the anemometer reads 1 m/s high: about 6 m/s for the simulated 5),
    the reeling gets the reel-out factor from /controller/state; the run directory keeps the
    schedule flown."""
    from kite_gu.analysis import rawbag
    from kite_gu.core.schedule import load_schedule

    body = (
        "schedule:\n  wind_speed: [4.0, 8.0]\n  reel_out_factor: [1.2, 2.0]\n"
        "  theta_ref: [1.05, 1.25]\n  max_length: [90.0, 110.0]\n"
    )
    (tmp_path / "s.yaml").write_text(body)
    out = tmp_path / "run"
    proc = _run(
        out,
        "--schedule",
        str(tmp_path / "s.yaml"),
        "--cycles",
        "1",
        "--set",
        "sensors.anemometer.speed_bias=1.0",
        timeout=400,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    sched = load_schedule(tmp_path / "s.yaml")
    assert load_schedule(out / "schedule.yaml") == sched
    from kite_gu import bag as kbag

    raw = rawbag.scan_mcap(kbag.find_mcap(out / "bag"), {itf.CONTROLLER_STATE})
    st = rawbag.read_joints(raw.messages[itf.CONTROLLER_STATE], itf.CONTROLLER_NAMES)
    col = {n: i for i, n in enumerate(itf.CONTROLLER_NAMES)}
    factor = st.position[:, col["reel_out_factor"]]
    set_at = np.flatnonzero(np.isfinite(factor))
    assert set_at.size and set_at[0] < 20  # at the first estimates with a wind (0.2 s)
    assert np.all(np.isfinite(factor[set_at[0] :]))
    assert np.unique(factor[set_at[0] :]).size == 1  # one cycle: picked once, held
    w = 4.0 + (factor[set_at[0]] - 1.2) / 0.8 * 4.0  # the wind the factor was picked at
    assert 5.7 < w < 6.3, w  # the biased estimate, not the simulated 5 m/s
    want = sched.at(w)
    # the controller's log says what it picked, on which estimate, once per traction start
    log = (out / "logs" / "controller_node.log").read_text()
    picks = re.findall(r"schedule at t = ([\d.]+) s, estimated W0 ([\d.]+) m/s: (.*)", log)
    assert len(picks) == 1, log[-2000:]
    assert abs(float(picks[0][1]) - w) < 0.01
    assert f"reel_out_factor {factor[set_at[0]]:.4g}" in picks[0][2]
    theta_ref = st.position[set_at[0] :, col["theta_ref"]]
    assert np.allclose(theta_ref, want["control.theta_ref"])
    # the line turned at the scheduled max_length (the supervisor's own estimate of r)
    phase = st.position[:, col["phase_code"]]
    first = np.flatnonzero(phase == 1)[0]  # the first step of the transition
    assert abs(_sim_r(out, st.stamp_ns[first]) - want["control.supervisor.max_length"]) < 2.0


def test_no_record_flies_the_control_graph_alone(tmp_path):
    """--no-record: no recorder, no bag, the monitor's account only (here: 8 s of sim time,
    the limit ends the run, so the exit code says the cycles were not flown)."""
    out = tmp_path / "run"
    proc = _run(out, "--no-record", "--cycles", "1", "--max-sim-time", "8", timeout=180)
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert "sim-time limit 8.0 s reached" in proc.stderr
    assert "x real time, not recorded (--no-record)" in proc.stderr
    # and sim_node's own factor from its first step (NaN when its status came before it)
    assert re.search(r"sim_node's own figure from its first step: (nan|[0-9.]+)x", proc.stderr)
    assert not (out / "bag").exists() and not (out / "metrics.json").exists()
    assert sorted(p.stem for p in (out / "logs").glob("*.log")) == [
        "controller_node",
        "estimator_node",
        "monitor",  # the monitor's process (its stderr; its events go to the launcher)
        "reeling_node",
        "sim_node",
    ]


def _replay_matches(bag: Path, out: Path, hint: str = "") -> None:
    """scripts/replay.sh of ``bag``, unpaced (as fast as the lockstep with the replayed
    controller goes): every recorded estimate and steering command reproduced."""
    rep = subprocess.run(
        ["bash", str(ROOT / "scripts" / "replay.sh"), str(bag), "--rate", "0", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert rep.returncode == 0, rep.stdout[-3000:] + rep.stderr[-3000:] + hint
    assert "outputs match" in rep.stdout
    assert " 0 missing in the replay, 0 differ" in rep.stdout


def test_replay_reproduces_the_recorded_decisions(flown, tmp_path):
    """The /gu/* sensor topics of the run, replayed into a live estimator and controller,
    give the recorded estimates and steering commands, stamp by stamp."""
    name, out, proc = flown
    if name != "elevation":
        pytest.skip("one replay is enough")
    _replay_matches(out / "bag", tmp_path / "replay")


def test_same_seed_gives_the_same_truth_in_the_bag(tmp_path):
    """Lockstep determinism: two runs with turbulence and sensor noise from the same seed
    record bit-identical truth (/sim/state, /sim/kite_odom) and commands; another seed does
    not."""
    from kite_gu import bag as kbag

    args = ("--cycles", "1", "--turbulence", "0.1", "--set", "sim.duration=12")
    args += ("--max-sim-time", "12", "--compression", "zstd")
    runs = {}
    for name, seed in (("a", "7"), ("b", "7"), ("c", "8")):
        proc = _run(tmp_path / name, *args, "--seed", seed, timeout=300)
        m = json.loads((tmp_path / name / "metrics.json").read_text())
        assert m["missed_deadlines"] == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
        runs[name] = {
            t: kbag.joint_state_arrays(tmp_path / name / "bag", t)
            for t in (itf.SIM_STATE, itf.STEERING_CMD, itf.MAIN_DRUM_CMD)
        }

    def first_per_stamp(x):
        # the answer to each step; after sim.duration the controller's watchdog adds neutral
        # commands stamped with the last step, as many as the wall time until the stop allows
        _, i = np.unique(x["stamp"], return_index=True)
        return {k: x[k][np.sort(i)] for k in ("stamp", "position", "velocity", "effort")}

    for topic in runs["a"]:
        a, b = first_per_stamp(runs["a"][topic]), first_per_stamp(runs["b"][topic])
        assert a["stamp"].size >= 1100, topic  # 12 s at 100 Hz
        assert np.array_equal(a["stamp"], b["stamp"]), topic
        for key in ("position", "velocity", "effort"):
            assert np.array_equal(a[key], b[key], equal_nan=True), (topic, key)
    a, c = runs["a"][itf.SIM_STATE], runs["c"][itf.SIM_STATE]
    n = min(a["stamp"].size, c["stamp"].size)
    assert not np.array_equal(a["position"][:n], c["position"][:n], equal_nan=True)


def test_replay_of_the_committed_reference_bag(tmp_path):
    """Regression on bags/reference (one short cycle recorded by
    scripts/make_reference_bag.sh): today's estimator and controller, fed the recorded
    /gu/* sensor topics, reproduce the recorded estimates and steering commands."""
    ref = ROOT / "bags" / "reference"
    assert (ref / "bag" / "metadata.yaml").exists(), "bags/reference is missing"
    hint = (
        "\nIf the estimator or controller changed on purpose, re-record the reference with"
        " scripts/make_reference_bag.sh and commit it."
    )
    _replay_matches(ref / "bag", tmp_path / "replay", hint)


def _sim_r(out: Path, stamp_ns: int) -> float:
    """The simulated line length [m] at ``stamp_ns`` (``/sim/state`` position ``r``)."""
    from kite_gu import bag as kbag
    from kite_gu.analysis import rawbag

    raw = rawbag.scan_mcap(kbag.find_mcap(out / "bag"), {itf.SIM_STATE})
    j = rawbag.read_joints(raw.messages[itf.SIM_STATE], itf.SIM_STATE_NAMES)
    k = int(np.searchsorted(j.stamp_ns, stamp_ns))
    return float(j.position[k, itf.SIM_STATE_NAMES.index("distance")])
