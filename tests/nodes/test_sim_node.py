"""sim_node as a process: lockstep handshake, samples, deadlines, rejected commands, exit codes.

Each run starts the installed ``sim_node`` console script on its own ``ROS_DOMAIN_ID`` (derived
from the pid) with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``; this process hosts a scripted
commander (an rclpy node in its own context) that answers every ``/gu/drums`` message with
``/gu/steering_cmd`` (0.0 m) and ``/gu/main_drum_cmd`` (20.0 N m) of the same stamp. Waits
are on conditions with timeouts, never fixed sleeps.
"""

from __future__ import annotations

import math
import os
import re
import signal
import threading
import time
from collections.abc import Callable

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rosgraph_msgs.msg import Clock
from rosutil import NodeProcess, isolated_env, new_domain
from sensor_msgs.msg import JointState

from kite_gu.ros import interface as itf

DT_NS = 10_000_000  # control.rate = 100 Hz in config/system.yaml
STEERING, TORQUE = 0.0, 20.0


def wait_for(cond: Callable[[], bool], timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.005)


def sim_process(domain: int, *params: str) -> NodeProcess:
    """``sim_node`` with ``-p`` ``params`` on ``domain`` (the harness's process, by pid only)."""
    return NodeProcess("sim_node", [a for p in params for a in ("-p", p)], isolated_env(domain))


class Commander:
    """The test's side of the graph: answers ``/gu/drums``, records every topic.

    Parameters
    ----------
    domain : int
        ROS domain of this run.
    answer_until_ns : int, optional
        stop answering drums stamped later than this [ns].
    malformed_at_ns : int, optional
        before answering the drums of this stamp, send the malformed commands of
        :data:`MALFORMED`.
    """

    def __init__(
        self,
        domain: int,
        answer_until_ns: int | None = None,
        malformed_at_ns: int | None = None,
        rogue_from_ns: int | None = None,
    ):
        from rclpy.experimental import EventsExecutor

        self.rogue_from_ns = rogue_from_ns
        self.answer_until_ns = answer_until_ns
        self.malformed_at_ns = malformed_at_ns
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("test_commander", context=self.ctx)
        self.lock = threading.Lock()
        self.clock: list[int] = []
        self.angles: list[JointState] = []
        self.drums: list[JointState] = []
        self.wind: list[Vector3Stamped] = []
        self.odom: list[Odometry] = []
        self.sim_wind: list[Vector3Stamped] = []
        self.state: list[JointState] = []
        self.diag: list[dict[str, str]] = []
        n = self.node
        q = itf.STREAM_QOS
        # Subscriptions first, publishers last: sim_node starts once it sees the publishers.
        n.create_subscription(Clock, itf.CLOCK, self._on_clock, itf.CLOCK_QOS)
        n.create_subscription(JointState, itf.LINE_ANGLES, self.angles.append, q)
        n.create_subscription(Vector3Stamped, itf.WIND, self.wind.append, q)
        n.create_subscription(Odometry, itf.SIM_ODOM, self.odom.append, q)
        n.create_subscription(Vector3Stamped, itf.SIM_WIND, self.sim_wind.append, q)
        n.create_subscription(JointState, itf.SIM_STATE, self.state.append, q)
        n.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, self._on_diag, 50)
        n.create_subscription(JointState, itf.DRUMS, self._on_drums, q)
        self.pub_steer = n.create_publisher(JointState, itf.STEERING_CMD, q)
        self.pub_main = n.create_publisher(JointState, itf.MAIN_DRUM_CMD, q)
        self.executor = EventsExecutor(context=self.ctx)
        self.executor.add_node(n)
        if rogue_from_ns is not None:  # a second, unexpected steering publisher
            self.rogue = rclpy.create_node("rogue_commander", context=self.ctx)
            self.pub_rogue = self.rogue.create_publisher(JointState, itf.STEERING_CMD, q)
            self.executor.add_node(self.rogue)
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        # Not executor.spin(): in rclpy 7.1.6 the EventsExecutor then waits without a timeout
        # and does not see the context shut down (nor fire timers).
        try:
            while self.ctx.ok():
                self.executor.spin_once(timeout_sec=0.2)
        except Exception:  # noqa: BLE001 - shutdown from the main thread
            pass

    def close(self) -> None:
        self.ctx.try_shutdown()
        self.thread.join(timeout=5.0)
        self.executor.shutdown()
        self.node.destroy_node()

    # ---------------------------------------------------------------------------- callbacks
    def _on_clock(self, msg: Clock) -> None:
        self.clock.append(itf.stamp_ns(msg.clock))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == "kite_gu/sim_node":
                d = {kv.key: kv.value for kv in st.values}
                level = st.level
                d["_level"] = str(ord(level) if isinstance(level, bytes) else int(level))
                d["_message"] = st.message
                self.diag.append(d)

    def _on_drums(self, msg: JointState) -> None:
        self.drums.append(msg)
        ns = itf.stamp_ns(msg.header.stamp)
        if self.answer_until_ns is not None and ns > self.answer_until_ns:
            return
        t = itf.from_time(msg.header.stamp)
        if ns == self.malformed_at_ns:
            for topic, m in MALFORMED:
                m.header.stamp = msg.header.stamp
                (self.pub_steer if topic == "steering" else self.pub_main).publish(m)
        if self.rogue_from_ns is not None and ns >= self.rogue_from_ns:
            rogue = itf.joint_state(t, itf.STEERING_NAMES, position=[0.5])
            rogue.header.frame_id = "rogue:1"
            self.pub_rogue.publish(rogue)  # before the real one: it would win the handshake
        self.pub_steer.publish(itf.joint_state(t, itf.STEERING_NAMES, position=[STEERING]))
        m = itf.joint_state(t, itf.MAIN_DRUM_NAMES, effort=[TORQUE])
        m.header.stamp = msg.header.stamp  # exactly the stamp received
        self.pub_main.publish(m)

    def last_diag(self) -> dict[str, str]:
        return self.diag[-1] if self.diag else {}


def _malformed() -> list[tuple[str, JointState]]:
    bad = [
        ("steering", itf.joint_state(0.0, ("wrong",), position=[0.1])),
        ("steering", itf.joint_state(0.0, itf.STEERING_NAMES, position=[math.nan])),
        ("main", itf.joint_state(0.0, itf.MAIN_DRUM_NAMES, effort=[1.0, 2.0])),
        ("main", itf.joint_state(0.0, itf.MAIN_DRUM_NAMES, effort=[math.inf])),
        ("main", itf.joint_state(0.0, itf.MAIN_DRUM_NAMES, position=[5.0])),  # no effort
    ]
    return bad


MALFORMED = _malformed()


def run_lockstep(commander_kw: dict, *params: str):
    """Start commander and sim_node; return both (the caller stops them)."""
    domain = new_domain()
    cmd = Commander(domain, **commander_kw)
    sim = sim_process(domain, *params)
    return cmd, sim


@pytest.fixture(scope="module")
def answered_run():
    """A lockstep run of 2 s sim time, every step answered; malformed commands at t = 0.5 s."""
    cmd, sim = run_lockstep({"malformed_at_ns": 50 * DT_NS}, "sim.duration:=2.0", "sim.seed:=7")
    try:
        wait_for(lambda: len(cmd.clock) >= 201, 25.0, "201 /clock messages")
        wait_for(lambda: cmd.last_diag().get("ended") == "duration", 5.0, "ended=duration")
        wait_for(lambda: len(cmd.state) >= 201, 2.0, "201 /sim/state messages")
        yield cmd, sim
    finally:
        cmd.close()
        sim.kill()


@pytest.mark.integration
def test_clock_advances_in_exact_steps(answered_run):
    cmd, _ = answered_run
    assert cmd.clock == [k * DT_NS for k in range(201)]


@pytest.mark.integration
def test_every_step_has_its_samples(answered_run):
    cmd, _ = answered_run
    stamps = [k * DT_NS for k in range(1, 201)]
    assert [itf.stamp_ns(m.header.stamp) for m in cmd.angles] == stamps
    assert [itf.stamp_ns(m.header.stamp) for m in cmd.drums] == stamps
    assert [itf.stamp_ns(m.header.stamp) for m in cmd.wind] == stamps[9::10]  # 10 Hz
    truth = [k * DT_NS for k in range(201)]
    for msgs in (cmd.odom, cmd.sim_wind, cmd.state):
        assert [itf.stamp_ns(m.header.stamp) for m in msgs] == truth
    for m in cmd.angles:
        assert list(m.name) == list(itf.LINE_ANGLE_NAMES) and len(m.position) == 2
    for m in cmd.drums:
        assert list(m.name) == list(itf.DRUM_NAMES)
        assert len(m.position) == len(m.velocity) == len(m.effort) == 3
        assert math.isfinite(m.effort[0]) and m.effort[0] > 0.0
        assert math.isnan(m.effort[1]) and math.isnan(m.effort[2])
    assert all(w.header.frame_id == "gu" and w.vector.z == 0.0 for w in cmd.wind)
    o = cmd.odom[0]
    assert (o.header.frame_id, o.child_frame_id) == ("gu", "kite")
    p = o.pose.pose.position
    assert math.isclose(math.hypot(p.x, p.y, p.z), 50.0)  # sim.initial.r
    s = cmd.state[-1]
    assert list(s.name) == list(itf.SIM_STATE_NAMES)
    assert len(s.position) == len(s.velocity) == len(itf.SIM_STATE_NAMES)


@pytest.mark.integration
def test_the_viewer_topics_go_out_at_the_viewer_rate():
    """sim.viewer_rate = 20 Hz: /sim/kite_odom and /sim/wind every 5th step (from t = 0),
    /sim/state and the samples every step."""
    cmd, sim = run_lockstep({}, "sim.duration:=1.0", "sim.viewer_rate:=20.0")
    try:
        wait_for(lambda: len(cmd.state) >= 101, 25.0, "101 /sim/state messages")
        wait_for(lambda: cmd.last_diag().get("ended") == "duration", 5.0, "ended=duration")
        viewer = [k * DT_NS for k in range(0, 101, 5)]
        for msgs in (cmd.odom, cmd.sim_wind):
            assert [itf.stamp_ns(m.header.stamp) for m in msgs] == viewer
        assert [itf.stamp_ns(m.header.stamp) for m in cmd.state] == [k * DT_NS for k in range(101)]
        assert len(cmd.drums) == 100
    finally:
        cmd.close()
        sim.kill()


@pytest.mark.integration
def test_no_missed_deadlines_and_rejected_commands_counted(answered_run):
    cmd, sim = answered_run
    d = cmd.last_diag()
    assert d["steps"] == "200" and d["sim_time"] == "2"
    assert d["missed_deadlines"] == "0"
    assert d["rejected_commands"] == str(len(MALFORMED))
    assert d["rejected_steering_cmd"] == "2" and d["rejected_main_drum_cmd"] == "3"
    assert sim.proc.poll() is None  # still up after the malformed commands and the end
    # The malformed values were never applied: torque and steering stayed as commanded.
    torque = [m.position[itf.SIM_STATE_NAMES.index("motor_torque")] for m in cmd.state[1:]]
    assert all(abs(t - TORQUE) < 1e-9 for t in torque[1:]), torque[:5]
    assert sim.stop(signal.SIGTERM, timeout=5.0, strict=True) == 0, sim.output()


@pytest.mark.integration
def test_missed_deadlines_and_determinism(answered_run):
    """Same seed: the same truth for the answered steps; then no answers -> the node goes on
    after each deadline and reports it."""
    ref, _ = answered_run
    n = 100
    cmd, sim = run_lockstep(
        {"answer_until_ns": n * DT_NS},
        "sim.seed:=7",
        "sim.lockstep_deadline:=0.2",
    )
    try:
        wait_for(lambda: len(cmd.state) >= n + 3, 25.0, f"{n + 3} /sim/state messages")
        wait_for(
            lambda: int(cmd.last_diag().get("missed_deadlines", "0")) >= 2,
            5.0,
            "missed_deadlines >= 2 on /diagnostics",
        )
        d = cmd.last_diag()
        assert int(d["missed_steering_cmd"]) >= 2 and int(d["missed_main_drum_cmd"]) >= 2
        assert d["_level"] == "1"  # WARN
        stamps = [itf.stamp_ns(m.header.stamp) for m in cmd.state[: n + 3]]
        assert stamps == [k * DT_NS for k in range(n + 3)]
        for a, b in zip(ref.state[: n + 1], cmd.state[: n + 1], strict=True):
            assert list(a.position) == list(b.position)
        assert sim.stop(signal.SIGINT, timeout=5.0, strict=True) == 0, sim.output()
    finally:
        cmd.close()
        sim.kill()


@pytest.mark.integration
def test_a_second_command_publisher_is_detected_reported_and_ignored():
    """From t = 0.5 s a second node publishes steering commands (0.5 m, another source in
    header.frame_id) before the real commander's: sim_node keeps following the first source,
    counts the ignored commands and names both publishers on /diagnostics (WARN)."""
    cmd, sim = run_lockstep({"rogue_from_ns": 50 * DT_NS}, "sim.duration:=2.0")
    try:
        wait_for(lambda: cmd.last_diag().get("ended") == "duration", 30.0, "ended=duration")
        wait_for(
            lambda: "publishers on" in cmd.last_diag().get("command_publishers", ""),
            5.0,
            "the second publisher on /diagnostics",
        )
        d = cmd.last_diag()
        assert int(d["ignored_steering_cmd"]) >= 140, d  # 1.5 s at 100 Hz, none applied
        assert "rogue_commander" in d["command_publishers"], d
        assert "test_commander" in d["command_publishers"], d
        # each named with its writer's GID, as the graph gives it
        assert re.search(
            r"rogue_commander \(gid ([0-9a-f]{2}\.){3,}[0-9a-f]{2}\)", d["command_publishers"]
        )
        assert d["_level"] == "1"
        assert d["missed_deadlines"] == "0"
        i = itf.SIM_STATE_NAMES.index("steering")
        assert max(abs(m.position[i]) for m in cmd.state) < 1e-9  # steering stayed at 0
        assert sim.stop(signal.SIGTERM, timeout=5.0, strict=True) == 0, sim.output()
    finally:
        cmd.close()
        sim.kill()


@pytest.mark.integration
def test_simulation_end_reported_as_error_node_stays_up():
    """The wing passes sim.max_elevation after about 1.1 s: ERROR on /diagnostics, no more
    steps, the node stays up."""
    domain = new_domain()
    cmd = Commander(domain)
    sim = sim_process(domain, "sim.max_elevation:=0.55")
    try:
        wait_for(lambda: cmd.last_diag().get("_level") == "2", 25.0, "ERROR on /diagnostics")
        d = cmd.last_diag()
        assert "max_elevation" in d["ended"] and "max_elevation" in d["_message"]
        steps = len(cmd.clock)
        assert 50 < steps < 200 and d["steps"] == str(steps - 1)
        assert sim.proc.poll() is None
        assert sim.stop(signal.SIGTERM, timeout=5.0, strict=True) == 0, sim.output()
        assert "max_elevation" in sim.output()  # the error was logged
        assert len(cmd.clock) == steps
    finally:
        cmd.close()
        sim.kill()


@pytest.mark.integration
def test_bad_parameter_exits_2():
    domain = new_domain()
    sim = sim_process(domain, "sim.step:=-1.0")
    try:
        sim.wait(timeout=15.0)
    finally:
        sim.kill()
    assert sim.proc.returncode == 2
    assert "sim.step" in sim.output()


@pytest.mark.integration
def test_realtime_mode_steps_without_commands():
    """Real time: steps against the wall clock with the latest commands, no handshake."""
    domain = new_domain()
    cmd = Commander(domain, answer_until_ns=-1)  # never answers
    # startup_subscribers 1: the real-time sim never waits once started, so it starts only
    # when every topic it publishes has matched the commander's subscription (no race with
    # discovery: a subscription discovered late would lose the first samples)
    sim = sim_process(
        domain,
        "sim.mode:=realtime",
        "sim.realtime_factor:=5.0",
        "sim.duration:=0.5",
        "sim.startup_subscribers:=1",
    )
    try:
        wait_for(lambda: cmd.last_diag().get("ended") == "duration", 25.0, "ended=duration")
        # The sim's own count: it stepped 50 times without a command answered. What arrives of
        # /sim/state goes forward in whole steps, without gaps, to the end; its first samples
        # can still be lost (1 run in 7 here): the sim waits until its writers matched the
        # readers, not until the readers matched the writers (issue 12). /clock keeps 10
        # (CLOCK_QOS), so of its 2 ms ticks only order and end are checked.
        d = cmd.last_diag()
        assert d["steps"] == "50"
        wait_for(lambda: cmd.state and cmd.clock, 5.0, "/sim/state and /clock")
        wait_for(
            lambda: itf.stamp_ns(cmd.state[-1].header.stamp) == 50 * DT_NS, 5.0, "the last step"
        )
        stamps = [itf.stamp_ns(m.header.stamp) for m in cmd.state]
        assert stamps == list(range(stamps[0], 50 * DT_NS + 1, DT_NS)), stamps[:5]
        wait_for(lambda: cmd.clock[-1] == 50 * DT_NS, 5.0, "/clock at 0.5 s")
        assert cmd.clock == sorted(set(cmd.clock))
        assert all(c % DT_NS == 0 for c in cmd.clock)
        assert d["missed_deadlines"] == "0"
        # it stepped without a single command answered; how fast is the machine's business
        # (no wall-time threshold in a test), only that it reports a rate
        assert float(d["real_time_factor"]) > 0.0
        assert sim.stop(signal.SIGTERM, timeout=5.0, strict=True) == 0, sim.output()
    finally:
        cmd.close()
        sim.kill()


# ------------------------------------------------------------------ wire level (no processes)
def test_wire_templates_decode_like_messages():
    from rclpy.serialization import deserialize_message

    from kite_gu.ros import codecs

    w = codecs.drums_wire()
    data = w.encode(12, 340_000_000, (1.0, 2.0, 3.0), (-0.5, 0.0, 0.5), (99.0, math.nan, 1e-9))
    m = deserialize_message(data, JointState)
    assert itf.stamp_ns(m.header.stamp) == 12_340_000_000
    assert list(m.name) == list(itf.DRUM_NAMES)
    assert list(m.position) == [1.0, 2.0, 3.0] and list(m.velocity) == [-0.5, 0.0, 0.5]
    assert m.effort[0] == 99.0 and math.isnan(m.effort[1]) and m.effort[2] == 1e-9
    w = codecs.odom_wire()
    o = deserialize_message(w.encode(0, 5, (1.0, 2.0, 3.0), (4.0, 5.0, 6.0)), Odometry)
    assert (o.header.frame_id, o.child_frame_id, o.header.stamp.nanosec) == ("gu", "kite", 5)
    assert (o.pose.pose.position.z, o.twist.twist.linear.x, o.pose.pose.orientation.w) == (
        3.0,
        4.0,
        1.0,
    )


def test_parse_joint_state_matches_the_decoder():
    import random

    from rclpy.serialization import serialize_message

    from kite_gu.ros.fastmsg import parse_joint_state

    rng = random.Random(3)
    for _ in range(300):
        n = rng.randrange(0, 4)
        names = tuple(
            rng.choice(["main", "steering", "x", "", "ünï", "left_long_name"]) for _ in range(n)
        )
        arrays = [[rng.uniform(-1e3, 1e3) for _ in range(rng.randrange(0, 4))] for _ in range(3)]
        m = itf.joint_state(
            rng.uniform(0.0, 1e4), names, *arrays, frame_id="f" * rng.randrange(0, 9)
        )
        ns, got, arr = parse_joint_state(serialize_message(m))
        assert ns == itf.stamp_ns(m.header.stamp)
        assert got == names
        assert [list(a) for a in arr] == [list(m.position), list(m.velocity), list(m.effort)]
