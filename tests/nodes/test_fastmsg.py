"""kite_gu.ros.fastmsg, kite_gu.ros.codecs and the fast paths of estimator_node,
controller_node and reeling_node.

The fast paths publish patched serialized templates and read raw bytes; here everything they
produce is decoded with ``rclpy.serialization.deserialize_message`` and compared field by
field (NaN-aware, signed zeros included) with what the standard path makes of the same input,
for random values with NaNs. The nodes run in this process (no DDS traffic: their publishers
are replaced by recorders and the callbacks are called directly).
"""

from __future__ import annotations

import math
import os
import random
import struct

import pytest
import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import deserialize_message, serialize_message
from rosutil import isolation
from sensor_msgs.msg import JointState

from kite_gu.core.estimator import Estimate
from kite_gu.nodes import controller_node as cn
from kite_gu.nodes import estimator_node as en
from kite_gu.nodes import reeling_node as rn
from kite_gu.ros import codecs, connect, fastmsg
from kite_gu.ros import interface as itf
from kite_gu.ros.vocab import Phase

N_EST = len(itf.ESTIMATE_NAMES)
FRAME_IDS = [
    "",
    "a",
    "ab",
    "abc",
    "abcd",
    "abcde",
    "gu",
    "angles",
    "drums,load_cell",
    "ünï",
    "x" * 9,
]


# ------------------------------------------------------------------------------ comparisons
def same_float(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


def same_floats(a, b) -> bool:
    a, b = list(a), list(b)
    return len(a) == len(b) and all(same_float(x, y) for x, y in zip(a, b, strict=True))


def assert_same_joint_state(a: JointState, b: JointState) -> None:
    assert (a.header.stamp.sec, a.header.stamp.nanosec) == (
        b.header.stamp.sec,
        b.header.stamp.nanosec,
    )
    assert a.header.frame_id == b.header.frame_id
    assert list(a.name) == list(b.name)
    for key in ("position", "velocity", "effort"):
        assert same_floats(getattr(a, key), getattr(b, key)), (
            key,
            getattr(a, key),
            getattr(b, key),
        )


def assert_same_vector(a: Vector3Stamped, b: Vector3Stamped) -> None:
    assert (a.header.stamp.sec, a.header.stamp.nanosec) == (
        b.header.stamp.sec,
        b.header.stamp.nanosec,
    )
    assert a.header.frame_id == b.header.frame_id
    assert same_floats((a.vector.x, a.vector.y, a.vector.z), (b.vector.x, b.vector.y, b.vector.z))


def assert_same_estimate(a: Estimate, b: Estimate) -> None:
    """Field by field; ``t`` to the nanosecond (a stamp holds ``t`` rounded to 1 ns)."""
    assert abs(a.t - b.t) < 1e-9
    for f in Estimate.__slots__[1:]:
        x, y = getattr(a, f), getattr(b, f)
        if isinstance(x, float):
            assert same_float(x, y), (f, x, y)
        else:
            assert x == y, (f, x, y)


def value(rng: random.Random) -> float:
    r = rng.random()
    if r < 0.08:
        return math.nan
    if r < 0.1:
        return rng.choice([math.inf, -math.inf, 0.0, -0.0, 5e-324, 1.7e308])
    return rng.uniform(-1e4, 1e4)


def values(rng: random.Random, n: int) -> list[float]:
    return [value(rng) for _ in range(n)]


# ------------------------------------------------------------------------------ templates
def test_joint_wire_decodes_like_the_message():
    rng = random.Random(1)
    for _ in range(200):
        names = rng.choice([itf.ESTIMATE_NAMES, itf.CONTROLLER_NAMES, itf.DRUM_NAMES, ("x",)])
        n = len(names)
        frame_id = rng.choice(FRAME_IDS)
        ks = [rng.choice([0, n, rng.randrange(1, n + 1)]) for _ in range(3)]
        w = fastmsg.joint_wire(names, frame_id, *ks)
        runs = [values(rng, k) for k in ks if k]
        t = rng.uniform(0.0, 2e5)
        sec, nsec = fastmsg.split_stamp(t)
        got = deserialize_message(w.encode(sec, nsec, *runs), JointState)
        arrays, it = [], iter(runs)
        for k in ks:
            arrays.append(next(it) + [math.nan] * (n - k) if k else [])
        want = itf.joint_state(t, names, *arrays, frame_id=frame_id)
        assert_same_joint_state(got, want)


def test_joint_templates_hold_the_content_only():
    """serialize_message pads a JointState with empty arrays to its size estimate with
    uninitialized bytes (which may hold a copy of a sentinel): templates are cut to the
    content, and decode as before (sim_node's line angles and state among them)."""
    rng = random.Random(4)
    for names, arrays in ((itf.LINE_ANGLE_NAMES, 1), (itf.SIM_STATE_NAMES, 2), (itf.DRUM_NAMES, 3)):
        msg = fastmsg.joint_template(names, arrays)
        n = len(names)
        w = fastmsg.Wire(msg, [(i * n, n) for i in range(arrays)])
        assert len(w.buf) == fastmsg.joint_state_size(msg) <= len(serialize_message(msg))
        runs = [values(rng, n) for _ in range(arrays)]
        got = deserialize_message(w.encode(7, 10_000_000, *runs), JointState)
        want = itf.joint_state(7.01, names, *runs)
        assert_same_joint_state(got, want)
    for _ in range(500):  # the size of any JointState layout
        names = tuple("n" * rng.randrange(0, 9) for _ in range(rng.randrange(0, 5)))
        m = itf.joint_state(
            1.0,
            names,
            *[[1.0] * rng.randrange(0, 4) for _ in range(3)],
            frame_id="f" * rng.randrange(9),
        )
        data = serialize_message(m)
        size = fastmsg.joint_state_size(m)
        assert size <= len(data)
        assert_same_joint_state(deserialize_message(data[:size], JointState), m)


def test_split_stamp_rounds_like_to_time():
    rng = random.Random(2)
    for t in [0.0, 0.01, 0.005, 1e-9, 0.5e-9, 137.99, *(rng.uniform(0, 1e5) for _ in range(500))]:
        s = itf.to_time(t)
        assert fastmsg.split_stamp(t) == (s.sec, s.nanosec)
    for k in range(20000):  # the lockstep stamps k * 10 ms, through the float seconds
        s = itf.to_time(k * 10_000_000 * 1e-9)
        assert (
            fastmsg.split_stamp(k * 10_000_000 * 1e-9)
            == (s.sec, s.nanosec)
            == divmod(k * 10_000_000, 1_000_000_000)
        )


def test_wire_cache_builds_once_per_frame_id_and_bounds_its_size():
    made = []

    def make(frame_id):
        made.append(frame_id)
        return fastmsg.joint_wire(("a",), frame_id, position=1)

    cache = fastmsg.WireCache(make, size=2)
    assert cache.get("x") is cache.get("x")
    cache.get("y")
    cache.get("z")
    cache.get("z")
    assert made == ["x", "y", "z", "z"]  # "z" is beyond the size: built, not kept
    w = cache.get("z")
    m = deserialize_message(w.encode(1, 2, (3.0,)), JointState)
    assert m.header.frame_id == "z" and list(m.position) == [3.0]


# ------------------------------------------------------------------------------ readers
LAYOUTS = [
    (itf.LINE_ANGLE_NAMES, (2, 0, 0)),
    (itf.DRUM_NAMES, (3, 3, 3)),
    (itf.ESTIMATE_NAMES, (N_EST, N_EST, N_EST)),
    (("steering",), (1, 0, 0)),
    (("main",), (0, 0, 1)),
]


@pytest.mark.parametrize("names, counts", LAYOUTS)
def test_joint_reader_matches_the_decoder(names, counts):
    reader = fastmsg.JointReader(names, counts)
    rng = random.Random(hash(names) % 1000)
    for _ in range(300):
        arrays = [values(rng, c) for c in counts]
        frame_id = rng.choice(FRAME_IDS)
        m = itf.joint_state(rng.uniform(0.0, 2e5), names, *arrays, frame_id=frame_id)
        got = reader.read(serialize_message(m))
        assert got is not None
        sec, nsec, fid, p, v, e = got
        assert (sec, nsec, fid) == (m.header.stamp.sec, m.header.stamp.nanosec, frame_id)
        for a, b in zip((p, v, e), (m.position, m.velocity, m.effort), strict=True):
            assert same_floats(a, b)


@pytest.mark.parametrize("names, counts", LAYOUTS)
def test_joint_reader_takes_nothing_else(names, counts):
    """Other names, orders or lengths, truncated or corrupted bytes: ``None``, or (for a
    corruption the decoder reads the same way) exactly what the decoder makes of it."""
    reader = fastmsg.JointReader(names, counts)
    rng = random.Random(7)
    n = len(names)
    others = [
        (tuple(reversed(names)), counts) if n > 1 else (("other",), counts),
        (names + ("extra",), counts),
        (names[:-1], counts),
        ((names[0] + "x",) + names[1:], counts),
    ]
    for i in range(3):  # each array missing, or present where it should not be
        c = list(counts)
        c[i] = 0 if counts[i] else n
        others.append((names, tuple(c)))
    for other_names, other_counts in others:
        for frame_id in FRAME_IDS[:6]:
            m = itf.joint_state(
                1.5, other_names, *[values(rng, c) for c in other_counts], frame_id=frame_id
            )
            assert reader.read(serialize_message(m)) is None, (other_names, other_counts)
    # a wrong array length (1 value instead of n, n + 1 values)
    for i in range(3):
        for k in (1, n + 1):
            if k == counts[i]:
                continue
            arrays = [values(rng, c) for c in counts]
            arrays[i] = values(rng, k)
            m = itf.joint_state(2.0, names, *arrays)
            assert reader.read(serialize_message(m)) is None
    m = itf.joint_state(3.0, names, *[values(rng, c) for c in counts], frame_id="gu")
    # serialize_message may add bytes after the content (its size estimate): drop them
    data = serialize_message(m)[: fastmsg.joint_state_size(m)]
    assert reader.read(data) is not None
    for k in range(len(data)):  # truncated
        assert reader.read(data[:k]) is None
    assert reader.read(b"\x00\x00" + data[2:]) is None  # big-endian header
    assert reader.read(data[:16] + b"\0" + data[17:]) is None  # NUL inside frame_id
    for _ in range(2000):  # corrupted bytes: never accepted unless decoded identically
        b = bytearray(data)
        for _ in range(rng.randrange(1, 4)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        got = reader.read(bytes(b))
        if got is None:
            continue
        ref = deserialize_message(bytes(b), JointState)
        c = itf.check_joint_state(ref, names, *(x > 0 for x in counts))
        assert c.ok
        assert (got[0], got[1], got[2]) == (
            ref.header.stamp.sec,
            ref.header.stamp.nanosec,
            ref.header.frame_id,
        )
        for a, x in zip(got[3:], (ref.position, ref.velocity, ref.effort), strict=True):
            assert same_floats(a, x)


def test_joint_reader_refuses_bad_counts():
    with pytest.raises(ValueError):
        fastmsg.JointReader(("a", "b"), (1, 0, 0))


def test_read_stamp():
    m = itf.joint_state(12.5, ("a",), [1.0])
    assert fastmsg.read_stamp(serialize_message(m)) == (12, 500_000_000)
    assert fastmsg.read_stamp(b"\x00\x01\x00") is None
    assert fastmsg.read_stamp(b"") is None


# ------------------------------------------------------------------------------ nodes
class Recorder:
    """Stands in for a publisher: keeps what is published."""

    def __init__(self):
        self.sent = []

    def publish(self, msg) -> None:
        self.sent.append(msg)

    def decoded(self, msg_type):
        return [
            m if isinstance(m, msg_type) else deserialize_message(m, msg_type) for m in self.sent
        ]


@pytest.fixture(scope="module")
def ros():
    """rclpy with the default context on a domain of its own (the nodes are not spun)."""
    with isolation():
        rclpy.init()
        yield
        rclpy.shutdown()


def _make(node_class, *pubs):
    node = node_class()
    for name in pubs:
        setattr(node, name, Recorder())
    return node


def _angles(rng, t):
    return itf.joint_state(t, itf.LINE_ANGLE_NAMES, [0.1 * math.sin(t), 0.5 + 0.01 * t])


def _drums(rng, t, length=60.0, speed=1.5, force=400.0):
    if rng.random() < 0.05:
        force = math.nan
    if rng.random() < 0.03:
        speed = math.nan
    return itf.joint_state(
        t, itf.DRUM_NAMES, [length] * 3, [speed] * 3, [force, math.nan, math.nan]
    )


def test_estimator_fast_path_publishes_what_the_slow_path_does(ros):
    rng = random.Random(11)
    fast = _make(en.EstimatorNode, "pub_est", "pub_wind")
    slow = _make(en.EstimatorNode, "pub_est", "pub_wind")
    seen = []  # (t, estimate) of each update of the fast node
    update = fast.est.update

    def spy(t, meas, traction):
        e = update(t, meas, traction)
        seen.append((t, e))
        return e

    fast.est.update = spy
    for k in range(1, 600):
        t = k * 0.01
        a = _angles(rng, t)
        if rng.random() < 0.05:
            a.position = [math.nan, a.position[1]]
        d = _drums(rng, t, 50.0 + 0.01 * k)
        if k % 10 == 0:
            w = Vector3Stamped()
            w.header.stamp = itf.to_time(t)
            w.vector.x, w.vector.y = 4.0 + rng.random(), rng.uniform(-1, 1)
            fast._on_wind(w)
            slow._on_wind(w)
        order = [(a, "angles"), (d, "drums")]
        rng.shuffle(order)
        for m, kind in order:
            data = serialize_message(m)
            getattr(fast, f"_on_{kind}")(data)
            getattr(slow, f"_on_{kind}_msg")(deserialize_message(data, JointState))
    assert len(seen) == 599 and fast.counters == slow.counters
    assert "late_samples" not in fast.counters
    est = fast.pub_est.decoded(JointState)
    wind = fast.pub_wind.decoded(Vector3Stamped)
    assert len(est) == len(wind) == len(seen)
    assert all(isinstance(x, bytes) for x in fast.pub_est.sent + fast.pub_wind.sent)
    for (t, e), m, w in zip(seen, est, wind, strict=True):
        assert_same_joint_state(m, codecs.estimate_message(e))
        assert_same_vector(w, codecs.wind_message(t, e))
        assert_same_estimate(codecs.estimate_from_message(m), e)
    for a, b in zip(est, slow.pub_est.decoded(JointState), strict=True):
        assert_same_joint_state(a, b)
    assert all(m.header.frame_id == "gu" for m in est)  # a frame, not the rejected inputs
    i_rej = itf.ESTIMATE_NAMES.index("rejected")
    assert any(m.position[i_rej] > 0 for m in est)  # rejected inputs were listed, as bits
    assert any(math.isnan(m.position[0]) for m in est) or any(
        "angles" in itf.rejected_names(m.position[i_rej]) for m in est
    )
    fast.destroy_node()
    slow.destroy_node()


def test_estimator_uses_the_load_cell_whichever_topic_comes_first(ros):
    """The drums message carries the load cell: both enter the update of their stamp."""
    rng = random.Random(3)
    for angles_first in (True, False):
        node = _make(en.EstimatorNode, "pub_est", "pub_wind")
        for k in range(1, 51):
            t = 0.01 * k
            a = serialize_message(_angles(rng, t))
            d = serialize_message(
                itf.joint_state(
                    t, itf.DRUM_NAMES, [60.0] * 3, [1.0] * 3, [400.0, math.nan, math.nan]
                )
            )
            for data, cb in ((a, node._on_angles), (d, node._on_drums))[
                :: 1 if angles_first else -1
            ]:
                cb(data)
        assert node.last.load_cell_ok, angles_first
        assert "late_samples" not in node.counters
        assert node.counters["updates"] == 50
        node.destroy_node()


def test_estimator_refuses_malformed_input_as_before(ros):
    node = _make(en.EstimatorNode, "pub_est", "pub_wind")
    bad = [
        (node._on_angles, itf.joint_state(0.01, ("elevation", "azimuth"), [0.5, 0.1])),
        (node._on_angles, itf.joint_state(0.01, itf.LINE_ANGLE_NAMES, [0.5])),
        (node._on_drums, itf.joint_state(0.01, itf.DRUM_NAMES, [50.0], [1.0] * 3)),
        (node._on_drums, itf.joint_state(0.01, itf.DRUM_NAMES, [50.0] * 3, [1.0] * 3, [1.0])),
    ]
    for cb, m in bad:
        cb(serialize_message(m))
    node._on_angles(b"\x00\x01\x00\x00garbage")
    assert node.counters == {"rejected_line_angles": 3, "rejected_drums": 2}
    assert node.pub_est.sent == [] and node.pub_wind.sent == []
    assert "cannot decode" in node.diag_message
    # a drums message without the load cell (a standard publisher's other layout) is taken
    node._on_angles(serialize_message(_angles(None, 0.02)))
    node._on_drums(serialize_message(itf.joint_state(0.02, itf.DRUM_NAMES, [5.0] * 3, [1.0] * 3)))
    assert node.counters["updates"] == 1 and len(node.pub_est.sent) == 1
    node.destroy_node()


def _estimate_bytes(rng, t) -> bytes:
    p = values(rng, N_EST)
    # the supervisor takes NaN elevation and wind direction (neutral steering), not a NaN
    # azimuth, velocity angle (core.control.wrap raises) or length (the feed-forward raises)
    p[0], p[2] = rng.uniform(-1.5, 1.5), rng.uniform(40.0, 400.0)
    p[3], p[4] = rng.uniform(-3, 3), rng.uniform(-3, 3)
    p[1] = rng.uniform(0.2, 1.2) if rng.random() < 0.9 else p[1]
    p[6] = rng.uniform(-0.2, 0.2) if rng.random() < 0.9 else p[6]
    for i in range(11, N_EST):
        p[i] = 1.0 if rng.random() < 0.9 else 0.0
    v = values(rng, 3) + [math.nan] * (N_EST - 3)
    a = values(rng, 3) + [math.nan] * (N_EST - 3)
    if rng.random() < 0.2:  # a standard publisher may fill everything
        v, a = values(rng, N_EST), values(rng, N_EST)
    frame_id = rng.choice(["", "", "", "angles", "drums,load_cell", "t"])
    return serialize_message(itf.joint_state(t, itf.ESTIMATE_NAMES, p, v, a, frame_id=frame_id))


def test_controller_fast_path_publishes_what_the_slow_path_does(ros):
    rng = random.Random(5)
    fast = _make(cn.ControllerNode, "pub_cmd", "pub_state", "pub_phase")
    slow = _make(cn.ControllerNode, "pub_cmd", "pub_state", "pub_phase")
    outs = []
    for k in range(1, 800):
        t = 0.01 * k
        data = _estimate_bytes(rng, t)
        n = fast.counters.get("commands", 0)
        fast._on_estimate(data)
        slow._on_estimate_slow(data)
        # an estimate with an infinite value is refused and answered neutral, no state
        outs.append((t, fast.last if fast.counters.get("commands", 0) > n else None))
    assert fast.counters == slow.counters
    refused = fast.counters.get("rejected_estimates_infinite", 0)
    assert fast.counters["commands"] + refused == 799 and refused > 0
    assert fast.counters["rejected_estimates_unknown_values"] > 0
    cmds = fast.pub_cmd.decoded(JointState)
    states = fast.pub_state.decoded(JointState)
    assert all(isinstance(x, bytes) for x in fast.pub_cmd.sent + fast.pub_state.sent)
    for a, b in zip(cmds, slow.pub_cmd.decoded(JointState), strict=True):
        assert_same_joint_state(a, b)
    for a, b in zip(states, slow.pub_state.decoded(JointState), strict=True):
        assert_same_joint_state(a, b)
    modes = set()
    states_left = iter(states)
    for (t, out), cmd in zip(outs, cmds, strict=True):
        want = itf.joint_state(t, itf.STEERING_NAMES, [0.0 if out is None else out.delta_ref])
        want.header.frame_id = fastmsg.source_id("controller_node")  # the command's source
        if not math.isfinite(want.position[0]):
            want.position = [0.0]
        assert_same_joint_state(cmd, want)
        if out is not None:
            state = next(states_left)
            assert_same_joint_state(state, codecs.controller_state_message(out, t))
            assert state.header.frame_id == "gu"
            i_mode = itf.CONTROLLER_NAMES.index("mode_code")
            modes.add(itf.mode_name(itf.CONTROLLER_MODES, state.position[i_mode]))
    assert next(states_left, None) is None
    assert len(modes) > 1, modes
    assert [m.data for m in fast.pub_phase.sent] == [m.data for m in slow.pub_phase.sent]
    fast.destroy_node()
    slow.destroy_node()


def test_controller_answers_malformed_estimates_with_neutral_steering(ros):
    node = _make(cn.ControllerNode, "pub_cmd", "pub_state", "pub_phase")
    good = itf.joint_state(0.5, itf.ESTIMATE_NAMES, [0.1] * N_EST, [0.0] * N_EST, [0.0] * N_EST)
    short = itf.joint_state(0.51, itf.ESTIMATE_NAMES, [0.1] * 3, [0.0] * N_EST, [0.0] * N_EST)
    renamed = itf.joint_state(0.52, ("x",) * N_EST, [0.1] * N_EST, [0.0] * N_EST, [0.0] * N_EST)
    garbage = b"\x00\x01\x00\x00" + struct.pack("<iI", 0, 530_000_000) + b"\xff" * 7
    for data in (
        serialize_message(good),
        serialize_message(short),
        serialize_message(renamed),
        garbage,
        b"\x01",
    ):
        node._on_estimate(data)
    assert node.counters == {"commands": 1, "rejected_estimates": 4}
    cmds = node.pub_cmd.decoded(JointState)
    assert [itf.stamp_ns(m.header.stamp) for m in cmds] == [
        500_000_000,
        510_000_000,
        520_000_000,
        530_000_000,
    ]
    assert [m.position[0] for m in cmds[1:]] == [0.0, 0.0, 0.0]
    assert len(node.pub_state.sent) == 1
    node.destroy_node()


def test_reeling_fast_path_publishes_what_the_slow_path_does(ros):
    rng = random.Random(9)
    fast = _make(rn.ReelingNode, "pub_cmd", "pub_state")
    slow = _make(rn.ReelingNode, "pub_cmd", "pub_state")
    outs = []
    phases = ["traction", "transition", "retraction", "safe", "done"]
    for k in range(1, 900):
        t = 0.01 * k
        if k % 150 == 0:
            phase = phases[(k // 150) % len(phases)]
            fast.follow.latched(Phase(phase))
            slow.follow.latched(Phase(phase))
        speed = rng.uniform(-3.0, 3.0)
        data = serialize_message(_drums(rng, t, 60.0, speed, rng.uniform(0.0, 2000.0)))
        fast._on_drums(data)
        slow._on_drums_slow(data)
        outs.append((t, fast.last))
    assert fast.counters == slow.counters and fast.counters["commands"] == 899
    cmds = fast.pub_cmd.decoded(JointState)
    states = fast.pub_state.decoded(JointState)
    assert all(isinstance(x, bytes) for x in fast.pub_cmd.sent + fast.pub_state.sent)
    for a, b in zip(cmds, slow.pub_cmd.decoded(JointState), strict=True):
        assert_same_joint_state(a, b)
    for a, b in zip(states, slow.pub_state.decoded(JointState), strict=True):
        assert_same_joint_state(a, b)
    modes = set()
    for (t, out), cmd, state in zip(outs, cmds, states, strict=True):
        torque = out.torque if math.isfinite(out.torque) else 0.0
        want = itf.joint_state(t, itf.MAIN_DRUM_NAMES, effort=[torque])
        want.header.frame_id = fastmsg.source_id("reeling_node")  # the command's source
        assert_same_joint_state(cmd, want)
        assert_same_joint_state(state, codecs.reeling_state_message(out, t))
        assert state.header.frame_id == "gu"
        modes.add(itf.mode_name(itf.REELING_MODES, state.position[-1]))
    assert {"optimal", "hold_last", "reel_in_speed", "hold"} <= modes, modes
    fast.destroy_node()
    slow.destroy_node()


def test_reeling_answers_malformed_drums_with_the_last_command(ros):
    node = _make(rn.ReelingNode, "pub_cmd", "pub_state")
    node._on_drums(serialize_message(_drums(random.Random(1), 0.01, 60.0, 1.5, 500.0)))
    node._on_drums(serialize_message(itf.joint_state(0.02, ("main",), [60.0], [1.0], [1.0])))
    node._on_drums(serialize_message(itf.joint_state(0.03, itf.DRUM_NAMES, [60.0] * 3, [1.0] * 3)))
    node._on_drums(b"\x00\x01\x00\x00" + struct.pack("<iI", 0, 40_000_000))
    assert node.counters == {"commands": 1, "rejected_drums": 3}
    cmds = node.pub_cmd.decoded(JointState)
    assert [itf.stamp_ns(m.header.stamp) for m in cmds] == [
        10_000_000,
        20_000_000,
        30_000_000,
        40_000_000,
    ]
    assert len({m.effort[0] for m in cmds}) == 1 and math.isfinite(cmds[0].effort[0])
    assert all(list(m.name) == ["main"] and len(m.position) == 0 for m in cmds)
    node.destroy_node()


def test_when_connected_waits_for_the_partner_or_the_timeout(ros):
    """In sim time: inputs once a subscriber that publishes the partner topic is matched (a
    subscriber that does not is not enough), or after the timeout; at once without sim time."""
    import time

    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    sim_time = [Parameter("use_sim_time", value=True)]
    a = Node("when_connected_a", parameter_overrides=sim_time)
    other = Node("when_connected_recorder")
    partner = Node("when_connected_partner")
    wall = Node("when_connected_wall")
    ex = SingleThreadedExecutor()
    for n in (a, other, partner, wall):
        ex.add_node(n)
    topic = f"/test_fastmsg/when_connected_{os.getpid()}"
    answer = topic + "_answer"
    pub = a.create_publisher(JointState, topic, itf.STREAM_QOS)
    lonely = a.create_publisher(JointState, topic + "_lonely", itf.STREAM_QOS)
    started = []
    timer = connect.when_connected(a, pub, answer, lambda: started.append("pub"), period=0.01)
    connect.when_connected(
        a, lonely, answer, lambda: started.append("lonely"), timeout=0.3, period=0.01
    )
    assert timer is not None and started == []

    def spin(cond, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not cond():
            ex.spin_once(timeout_sec=0.01)
        return cond()

    assert spin(lambda: "lonely" in started, 5.0)  # the timeout
    assert started == ["lonely"]
    other.create_subscription(JointState, topic, lambda m: None, itf.STREAM_QOS)
    spin(lambda: pub.get_subscription_count() > 0, 10.0)
    assert pub.get_subscription_count() == 1
    assert not spin(lambda: "pub" in started, 0.3)  # matched, but not to the partner
    partner.create_publisher(JointState, answer, itf.STREAM_QOS)
    partner.create_subscription(JointState, topic, lambda m: None, itf.STREAM_QOS)
    assert spin(lambda: "pub" in started, 10.0)
    spin(lambda: False, 0.1)
    assert (
        started == ["lonely", "pub"] and timer.is_canceled() and pub.get_subscription_count() == 2
    )
    # connected already: at once, no timer; without sim time: at once
    assert connect.when_connected(a, pub, answer, lambda: started.append("now")) is None
    wall_pub = wall.create_publisher(JointState, topic + "_wall", itf.STREAM_QOS)
    assert connect.when_connected(wall, wall_pub, answer, lambda: started.append("w")) is None
    assert started[-2:] == ["now", "w"]
    ex.shutdown()
    for n in (a, other, partner, wall):
        n.destroy_node()
