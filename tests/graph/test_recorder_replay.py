"""recorder_node and replay_node as real processes (the installed console scripts), and the bag
helpers of :mod:`kite_gu.bag`.

A test node in this process publishes known messages; the recorder records them into a bag
that is checked with rosbags (AnyReader) and the ``mcap`` library; the replay publishes the bag
back into a test subscriber. Every process runs on this module's own ``ROS_DOMAIN_ID`` with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``; waits are conditions with timeouts, never fixed
sleeps; only the processes started here are stopped, by PID.

``KITE_BENCH=1`` also runs the recorder throughput measurement (25 k msg/s for 4 s).
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from rosutil import NodeProcess, isolated_env, new_domain
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from kite_gu import bag
from kite_gu.ros import interface as itf
from kite_gu.ros.vocab import topic_key

pytestmark = pytest.mark.integration

_DOMAIN: list[int] = []


def _domain() -> int:
    """This module's domain, taken at first use, not at import (every pytest-xdist worker
    imports every module)."""
    if not _DOMAIN:
        _DOMAIN.append(new_domain())
    return _DOMAIN[0]


N = 200  # steps published per topic
NSTALL = 900  # messages published while a recorder is stopped (above depth 10, below 1000)
DT = 0.01  # [s] sim time between steps
DT_NS = 10_000_000
DEEP = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
JOINTS, WIND, PHASE = "/t_a/joints", "/t_a/wind", "/t_a/phase"


# ------------------------------------------------------------------------------------ harness
def wait_for(cond, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            pytest.fail(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(0.01)


class Ros:
    """One rclpy context on the module's domain, spun in a thread; the processes started."""

    def __init__(self, tmp: Path):
        self.tmp = tmp
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=_domain())
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes = []
        self.procs: list[NodeProcess] = []
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.context.ok():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # noqa: BLE001 - context shut down under us
                if not self.context.ok():
                    return
                raise

    def node(self, name: str):
        n = rclpy.create_node(name, context=self.context)
        self.executor.add_node(n)
        self.nodes.append(n)
        return n

    def drop(self, n) -> None:
        self.executor.remove_node(n)
        self.nodes.remove(n)
        n.destroy_node()

    def start(self, name: str, *params: str, tag: str, transport: str = "shm") -> NodeProcess:
        """``transport="udp"`` for a process this test will SIGKILL: over shared memory its
        death could leave this process's participant deaf (docs/faults.md)."""
        args = ["-r", f"__node:={tag}"] + [a for p in params for a in ("-p", p)]
        env = isolated_env(_domain(), transport=transport)
        proc = NodeProcess(name, args, env, self.tmp / f"{tag}.log")
        self.procs.append(proc)
        return proc

    def output(self, proc: NodeProcess) -> str:
        return proc.output()

    def finish(self, proc: NodeProcess, sig=signal.SIGINT, timeout: float = 15.0) -> int:
        """Signal a process started here (by PID) and return its exit code."""
        return proc.stop(sig, timeout=timeout, strict=True)

    def close(self) -> None:
        for proc in self.procs:
            proc.kill()
        for n in list(self.nodes):
            self.drop(n)
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)
        self.thread.join(timeout=2.0)


@pytest.fixture(scope="module")
def ros(tmp_path_factory):
    r = Ros(tmp_path_factory.mktemp("ros"))
    yield r
    r.close()


class Diagnostics:
    """The latest values of the kite_gu/<name> diagnostic status, from /diagnostics."""

    def __init__(self, node):
        self.values: dict[str, dict[str, str]] = {}
        node.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, self._on, 50)

    def _on(self, msg) -> None:
        for st in msg.status:
            self.values[st.name] = {kv.key: kv.value for kv in st.values}

    def get(self, tag: str, key: str, default: int = -1) -> int:
        v = self.values.get(f"kite_gu/{tag}", {}).get(key)
        return int(v) if v is not None else default


def stamp(t: float):
    return itf.to_time(t)


def clock_msg(t: float) -> Clock:
    m = Clock()
    m.clock = stamp(t)
    return m


def wind_msg(t: float, k: int) -> Vector3Stamped:
    m = Vector3Stamped()
    m.header.stamp = stamp(t)
    m.header.frame_id = "gu"
    m.vector.x = float(k)
    return m


# ------------------------------------------------------------------------ (a) record a bag
@pytest.fixture(scope="module")
def recorded(ros):
    """Record N steps of /clock, JointState, Vector3Stamped and a latched String."""
    n = ros.node("pub_a")
    pubs = {
        itf.CLOCK: n.create_publisher(Clock, itf.CLOCK, DEEP),
        JOINTS: n.create_publisher(JointState, JOINTS, DEEP),
        WIND: n.create_publisher(Vector3Stamped, WIND, DEEP),
        PHASE: n.create_publisher(String, PHASE, itf.LATCHED_QOS),
    }
    pubs[PHASE].publish(String(data="traction"))  # latched before the recorder exists
    diag = Diagnostics(n)
    out = ros.tmp / "bag_a"
    rec = ros.start("recorder_node", f"output:={out}", "chunk_period:=0.2", tag="rec_a")
    wait_for(
        lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()) or rec.poll(),
        30.0,
        "the recorder to subscribe to every test topic",
    )
    assert rec.poll() is None, ros.output(rec)
    for k in range(N):
        t = (k + 1) * DT
        pubs[itf.CLOCK].publish(clock_msg(t))
        pubs[JOINTS].publish(itf.joint_state(t, ("a", "b"), [k, 2 * k], [0.5, -0.5]))
        pubs[WIND].publish(wind_msg(t, k))
        if k == N // 2:
            pubs[PHASE].publish(String(data="retraction"))
        time.sleep(0.002)  # a 500 Hz "simulation" (pacing only, nothing waits on it)
    expected = {itf.CLOCK: N, JOINTS: N, WIND: N, PHASE: 2}
    wait_for(
        lambda: all(diag.get("rec_a", topic_key("received", t)) >= c for t, c in expected.items()),
        20.0,
        f"the recorder's /diagnostics to report {expected}",
    )
    received = {t: diag.get("rec_a", topic_key("received", t)) for t in expected}
    rc = ros.finish(rec, signal.SIGINT)
    ros.drop(n)  # its latched publisher must not feed the replay test
    return {"path": out, "rc": rc, "log": ros.output(rec), "expected": expected, "rx": received}


def test_recorder_records_every_message_with_sim_log_times(recorded):
    out, expected = recorded["path"], recorded["expected"]
    assert recorded["rc"] == 0, recorded["log"]
    assert recorded["rx"] == expected  # nothing lost, nothing duplicated
    assert "closed" in recorded["log"] and (out / "metadata.yaml").is_file()

    counts = bag.topic_counts(out)
    assert {t: counts.get(t) for t in expected} == expected
    for t in ("/rosout", "/parameter_events", "/diagnostics"):
        assert t in counts  # the graph's own topics are recorded too

    data = bag.read_bag(out, list(expected))  # rosbags AnyReader
    steps = [(k + 1) * DT_NS for k in range(N)]
    clock = data[itf.CLOCK]
    assert [itf.stamp_ns(m.clock) for _, m in clock] == steps
    assert [t for t, _ in clock] == steps  # /clock is logged at its own value
    for topic in (JOINTS, WIND):
        msgs = data[topic]
        assert [itf.stamp_ns(m.header.stamp) for _, m in msgs] == steps  # in order
        log = [t for t, _ in msgs]
        # log time = the latest /clock received when the message was handled: a value of the
        # clock (0 before the first one), never going back; mostly the step's own. How far
        # one message leads or lags is the scheduler's: rmw_fastrtps reports every sample
        # unread by the time its listener runs in one callback, so a late listener hands
        # the executor several steps of one topic at once (more than one step in a CI run
        # with a graph flight alongside, where this allowed one)
        assert log == sorted(log)
        assert set(log) <= {0, *steps}, sorted(set(log) - {0, *steps})[:5]
        offsets = sorted((lt - s) // DT_NS for lt, s in zip(log, steps, strict=True))
        assert offsets[len(offsets) // 2] == 0, offsets  # the median: the step's own /clock
    assert [m.position.tolist() for _, m in data[JOINTS]][:2] == [[0.0, 0.0], [1.0, 2.0]]
    assert [m.vector.x for _, m in data[WIND]] == [float(k) for k in range(N)]
    phase = data[PHASE]
    assert [m.data for _, m in phase] == ["traction", "retraction"]
    # "traction" is latched: delivered on subscription, before the first /clock or soon after;
    # both log times are /clock values (near steps[N // 2] for "retraction": how near, above)
    assert {phase[0][0], phase[1][0]} <= {0, *steps}, (phase[0][0], phase[1][0])

    # the mcap library reads the same file
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(bag.find_mcap(out), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        got = Counter()
        xs = []
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=list(expected)):
            got[channel.topic] += 1
            if channel.topic == WIND:
                xs.append(decoded.vector.x)
            if channel.topic == itf.CLOCK:
                assert message.log_time == decoded.clock.sec * 10**9 + decoded.clock.nanosec
    assert dict(got) == expected
    assert xs == [float(k) for k in range(N)]

    # the latched topic's QoS is stored as offered: transient local
    from rosbags.interfaces import QosDurability

    with bag.open_bag(out) as r:
        qos = {c.topic: c.ext.offered_qos_profiles for c in r.connections}
    assert qos[PHASE] and all(q.durability == QosDurability.TRANSIENT_LOCAL for q in qos[PHASE])
    assert all(q.durability == QosDurability.VOLATILE for q in qos[JOINTS])


# ---------------------------------------------------------------- (b) SIGKILL and recover
def test_killed_recorder_bag_is_recovered_up_to_its_last_chunk(ros, tmp_path):
    n = ros.node("pub_b")
    clock = n.create_publisher(Clock, itf.CLOCK, DEEP)
    joints = n.create_publisher(JointState, "/t_b/joints", DEEP)
    diag = Diagnostics(n)
    out = tmp_path / "bag_b"
    rec = ros.start(
        "recorder_node",
        f"output:={out}",
        "chunk_period:=0.1",
        "topics:=[/clock, /t_b/joints]",
        tag="rec_b",
        transport="udp",
    )
    try:
        wait_for(
            lambda: (
                (clock.get_subscription_count() and joints.get_subscription_count())
                or rec.poll() is not None
            ),
            30.0,
            "the recorder to subscribe",
        )
        assert rec.poll() is None, ros.output(rec)
        k = 0
        end = time.monotonic() + 20.0
        while diag.get("rec_b", "flushed", 0) < 300:  # messages in chunks on disk
            assert time.monotonic() < end, "no flushed chunks reported"
            t = (k + 1) * DT
            clock.publish(clock_msg(t))
            joints.publish(itf.joint_state(t, ("a",), [k]))
            k += 1
            time.sleep(0.001)
        flushed = diag.get("rec_b", "flushed")
        for _ in range(50):  # still publishing when it dies
            t = (k + 1) * DT
            clock.publish(clock_msg(t))
            joints.publish(itf.joint_state(t, ("a",), [k]))
            k += 1
        assert ros.finish(rec, signal.SIGKILL) == -signal.SIGKILL
    finally:
        ros.drop(n)

    assert not (out / "metadata.yaml").exists()
    with pytest.raises(bag.BagError, match="recover"):
        bag.topic_counts(out)

    res = bag.recover(out)
    assert res.output == tmp_path / "bag_b_recovered"
    assert not res.complete and res.chunks >= 1
    counts = bag.topic_counts(res.output)  # AnyReader opens the rebuilt bag
    assert sum(counts.values()) == res.messages >= flushed
    data = bag.read_bag(res.output)
    stamps = [itf.stamp_ns(m.header.stamp) for _, m in data["/t_b/joints"]]
    assert stamps == [(i + 1) * DT_NS for i in range(len(stamps))]  # a prefix, in order
    assert [t for t, _ in data[itf.CLOCK]] == [itf.stamp_ns(m.clock) for _, m in data[itf.CLOCK]]

    # the command line: info on the rebuilt bag, recover refuses an existing output
    cli = [sys.executable, "-m", "kite_gu.bag"]
    info = subprocess.run([*cli, "info", str(res.output)], capture_output=True, text=True)
    assert info.returncode == 0 and "/t_b/joints" in info.stdout, info.stderr
    again = subprocess.run([*cli, "recover", str(out)], capture_output=True, text=True)
    assert again.returncode == 2 and "exists already" in again.stderr


STALLED = {
    "clock": (
        itf.CLOCK,
        Clock,
        itf.CLOCK_QOS,
        lambda k: clock_msg((k + 1) * DT),
        lambda m: itf.stamp_ns(m.clock),
    ),
    "reel_in_speed": (
        itf.REEL_IN_SPEED,
        Float64,
        itf.CHANGES_QOS,
        lambda k: Float64(data=k + 1.0),
        lambda m: m.data,
    ),
}
"""what a stalled recorder must still record in full: a stream (/clock) and a latched topic
whose every change is recorded, each published with the QoS of its graph publisher: topic,
type, QoS, the k-th message, the value compared (of a published or a recorded message)"""


@pytest.mark.parametrize("kind", list(STALLED))
def test_a_stalled_recorder_loses_nothing(ros, tmp_path, kind):
    """/clock as sim_node publishes it (``interface.CLOCK_QOS``) and a reel-in value as the
    controller publishes it (``interface.CHANGES_QOS``) keep what a reader has not taken yet: a
    recorder stopped while 900 messages go by records all 900 once it runs again (at the old
    depths, 10 and 1, it does not: fewer than 900 reach the disk within 20 s).
    With the clock writer's history at depth 10 a lagging recorder lost up to 201 in a row (two
    graphs flown at once on the two cores, tests/graph/test_namespaces.py); with the reel-in
    writers' at depth 1, 77 of 354 changes (the graph tests beside a busy loop)."""
    topic, cls, qos, message, value = STALLED[kind]
    n = ros.node(f"pub_{kind}")
    pub = n.create_publisher(cls, topic, qos)
    diag = Diagnostics(n)
    out = tmp_path / "bag_c"
    tag = f"rec_{kind}"
    rec = ros.start(
        "recorder_node", f"output:={out}", "chunk_period:=0.1", f"topics:=[{topic}]", tag=tag
    )
    try:
        wait_for(
            lambda: pub.get_subscription_count() or rec.poll() is not None,
            30.0,
            "the recorder to subscribe",
        )
        assert rec.poll() is None, ros.output(rec)
        os.kill(rec.pid, signal.SIGSTOP)
        try:
            for k in range(NSTALL):
                pub.publish(message(k))
        finally:
            os.kill(rec.pid, signal.SIGCONT)
        wait_for(lambda: diag.get(tag, "flushed", 0) >= NSTALL, 20.0, f"every {kind} on disk")
        assert ros.finish(rec) == 0, ros.output(rec)
    finally:
        ros.drop(n)
    got = [value(m) for _, m in bag.read_bag(out)[topic]]
    assert got == [value(message(k)) for k in range(NSTALL)]


# -------------------------------------------------------------------------------- (c) replay
def test_replay_publishes_the_bag_in_order_with_scaled_timing_and_remap(ros, recorded):
    out = recorded["path"]
    rate = 2.0
    n = ros.node("sub_c")
    got: dict[str, list] = {JOINTS: [], "/replayed/wind": [], WIND: [], PHASE: [], itf.CLOCK: []}

    def keep(topic):
        return lambda m: got[topic].append((time.monotonic(), m))

    n.create_subscription(JointState, JOINTS, keep(JOINTS), DEEP)
    n.create_subscription(Vector3Stamped, "/replayed/wind", keep("/replayed/wind"), DEEP)
    n.create_subscription(Vector3Stamped, WIND, keep(WIND), DEEP)
    n.create_subscription(String, PHASE, keep(PHASE), itf.LATCHED_QOS)
    n.create_subscription(Clock, itf.CLOCK, keep(itf.CLOCK), DEEP)
    try:
        rp = ros.start(
            "replay_node",
            f"bag:={out}",
            f"rate:={rate}",
            f"topics:=[{JOINTS}, {WIND}, {PHASE}]",
            f'remap:=["{WIND}:=/replayed/wind"]',
            "wait_for_subscribers:=30.0",
            tag="replay_c",
        )
        try:
            rc = rp.wait(timeout=60.0)
        except subprocess.TimeoutExpired:
            pytest.fail("replay_node did not finish: " + ros.output(rp))
        assert rc == 0, ros.output(rp)
        wait_for(
            lambda: len(got[JOINTS]) >= N and len(got["/replayed/wind"]) >= N,
            10.0,
            "the replayed messages",
        )
        wait_for(lambda: len(got[PHASE]) >= 2, 10.0, "the replayed phase")
    finally:
        ros.drop(n)

    recorded_joints = bag.read_bag(out, [JOINTS])[JOINTS]
    steps = [itf.stamp_ns(m.header.stamp) for _, m in recorded_joints]
    assert [itf.stamp_ns(m.header.stamp) for _, m in got[JOINTS]] == steps  # same, in order
    assert [m.vector.x for _, m in got["/replayed/wind"]] == [float(k) for k in range(N)]
    assert got[WIND] == []  # remapped, not duplicated
    assert [m.data for _, m in got[PHASE]] == ["traction", "retraction"]

    # timing: never faster than the recorded spacing divided by the rate (a loaded machine may
    # make it slower, which is not the replay's fault, so there is no upper bound)
    log = [t for t, _ in recorded_joints]
    arrivals = [t for t, _ in got[JOINTS]]
    bag_mean = (log[-1] - log[0]) * 1e-9 / (len(log) - 1)
    mean = (arrivals[-1] - arrivals[0]) / (len(arrivals) - 1)
    assert mean / (bag_mean / rate) > 0.6, (mean, bag_mean)

    # /clock follows the log times
    clocks = [itf.stamp_ns(m.clock) for _, m in got[itf.CLOCK]]
    assert clocks == sorted(clocks) and clocks[-1] >= log[-1]


def test_replay_refuses_a_missing_or_corrupt_bag_or_unknown_topic(ros, recorded, tmp_path):
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "metadata.yaml").write_text("rosbag2_bagfile_information: {version: 9}\n")
    (corrupt / "corrupt.mcap").write_bytes(b"not an mcap file")
    cases = [
        (f"bag:={tmp_path / 'missing'}", "does not exist"),
        (f"bag:={corrupt}", "cannot read bag"),
        (f"bag:={recorded['path']}", "not in bag"),
    ]
    procs = []
    for i, (param, _) in enumerate(cases):
        extra = ["topics:=[/no/such/topic]"] if i == 2 else []
        procs.append(ros.start("replay_node", param, *extra, tag=f"replay_bad{i}"))
    for proc, (_, message) in zip(procs, cases, strict=True):
        assert proc.wait(timeout=30.0) == 2
        assert message in ros.output(proc)


# ------------------------------------------------------------------ (d) recorder refuses
def test_recorder_refuses_an_existing_output_or_missing_parent(ros, tmp_path):
    existing = tmp_path / "exists"
    existing.mkdir()
    a = ros.start("recorder_node", f"output:={existing}", tag="rec_d1")
    b = ros.start("recorder_node", f"output:={tmp_path / 'no' / 'bag'}", tag="rec_d2")
    assert a.wait(timeout=30.0) == 2
    assert "exists already" in ros.output(a)
    assert b.wait(timeout=30.0) == 2
    assert "parent directory" in ros.output(b)
    assert list(existing.iterdir()) == []  # untouched


# ------------------------------------------------------------------------------- throughput
@pytest.mark.skipif(not os.environ.get("KITE_BENCH"), reason="set KITE_BENCH=1 to measure")
def test_recorder_throughput(ros, tmp_path):
    """Publish ``KITE_BENCH_RATE`` (default 25 000) msg/s of JointState for 4 s on 4 topics and
    check that the recorder wrote every message."""
    from rclpy.serialization import serialize_message

    target = float(os.environ.get("KITE_BENCH_RATE", "25000"))
    duration = 4.0
    n = ros.node("pub_bench")
    topics = [f"/bench/t{i}" for i in range(4)]
    pubs = [n.create_publisher(JointState, t, DEEP) for t in topics]
    diag = Diagnostics(n)
    out = tmp_path / "bench"
    rec = ros.start(
        "recorder_node",
        f"output:={out}",
        "time_source:=wall",
        f"topics:=[{', '.join(topics)}]",
        tag="rec_bench",
    )
    wait_for(lambda: all(p.get_subscription_count() for p in pubs), 30.0, "subscriptions")
    data = serialize_message(
        itf.joint_state(0.0, itf.DRUM_NAMES, [1.0, 2.0, 3.0], [0.1, 0.2, 0.3], [300.0, 0, 0])
    )
    count = 0
    t0 = time.perf_counter()
    while (now := time.perf_counter() - t0) < duration:
        due = int(now * target)
        while count < due:
            pubs[count % 4].publish(data)
            count += 1
        time.sleep(0.0005)
    elapsed = time.perf_counter() - t0
    last, still = -1, time.monotonic()
    while (got := diag.get("rec_bench", "messages")) < count:  # until done or 3 s without news
        if got != last:
            last, still = got, time.monotonic()
        elif time.monotonic() - still > 3.0:
            break
        time.sleep(0.05)
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    rc = ros.finish(rec)
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    ros.drop(n)
    cpu = cpu1.ru_utime + cpu1.ru_stime - cpu0.ru_utime - cpu0.ru_stime
    written = sum(bag.topic_counts(out).values())
    print(
        f"\npublished {count} in {elapsed:.2f} s = {count / elapsed:.0f} msg/s; recorder wrote "
        f"{written} ({count - written} lost), recorder CPU {cpu:.2f} s "
        f"= {cpu / max(written, 1) * 1e6:.1f} us/msg (including its start-up)"
    )
    assert rc == 0 and written == count


def test_lockstep_order_puts_samples_in_stamp_order_with_the_simulators_topic_order():
    """A sample logged after one with a later stamp (the recorder behind its clock) is
    released first; samples of one stamp in interface.SENSOR_ORDER; times never go back."""
    from rclpy.serialization import serialize_message

    from kite_gu.nodes.replay_node import _in_stamp_order
    from kite_gu.ros.fastmsg import header_stamp_ns

    class Conn:
        def __init__(self, topic):
            self.topic = topic

    def sample(topic, stamp_ns):
        msg = itf.joint_state(stamp_ns * 1e-9, ["a"], [0.0])
        return Conn(topic), serialize_message(msg)

    ms = 1_000_000
    logged = [  # (topic, stamp, log time): drums of 20 ms logged before the angles of 10 ms
        (itf.DRUMS, 10, 10),
        (itf.DRUMS, 20, 20),
        (itf.LINE_ANGLES, 10, 20),
        (itf.WIND, 20, 20),
        (itf.LINE_ANGLES, 20, 20),
        ("/clock", None, 30),
    ]
    items = []
    for topic, stamp, log in logged:
        conn, raw = sample(topic, (stamp or 0) * ms)
        items.append((conn, log * ms, raw))
    stamped = {itf.DRUMS, itf.LINE_ANGLES, itf.WIND}
    out = list(_in_stamp_order(iter(items), stamped))
    order = [(c.topic, t // ms) for c, t, _ in out]
    assert order == [
        (itf.LINE_ANGLES, 10),
        (itf.DRUMS, 10),
        (itf.LINE_ANGLES, 20),
        (itf.WIND, 20),
        (itf.DRUMS, 20),
        ("/clock", 30),
    ]
    assert [header_stamp_ns(r) // ms for c, _, r in out if c.topic in stamped] == [
        10,
        10,
        20,
        20,
        20,
    ]
