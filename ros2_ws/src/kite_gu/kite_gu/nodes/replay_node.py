"""replay_node: publish the messages of a rosbag2 bag with their recorded timing.

The serialized bytes of each message are published as they were recorded
(``publisher.publish(bytes)``), with the message types of the bag's connections, in log-time
order, spaced by their log times divided by ``rate``. Each topic is offered reliable, with the
durability recorded in the bag (so the latched ``/controller/phase`` stays latched: its
recorded depth, else 1) and KEEP_LAST ``max(1000, recorded depth)`` for volatile topics.

Parameters (read at start only)
-------------------------------
bag : str
    bag directory (or ``.mcap`` file); missing, incomplete or corrupt: exit code 2 (a bag whose
    recorder was killed is rebuilt with ``python -m kite_gu.bag recover BAG``)
rate : float
    time scale (default 1.0; 2.0 plays twice as fast; 0 = as fast as possible)
topics : list of str
    topics to replay (default: empty = all); a topic not in the bag: exit code 2
exclude : list of str
    topics not to replay
remap : list of str
    ``"from:=to"`` (quote it on the command line: ``-p 'remap:=["/a:=/b"]'``)
publish_clock : bool
    publish ``/clock`` from the bag's log times (default true): before the first message of
    each new log time, ``/clock`` is set to it. The bag's own ``/clock`` messages are then not
    replayed (their log times still tick the clock); with false they are replayed like any
    topic
wait_for_subscribers : float
    wait up to this long [s] (default 5.0) for at least one subscriber on each replayed topic
    (and ``/clock``) before starting; then start anyway, naming the topics without one
loop : bool
    start over at the end (default false)
keep_alive : bool
    stay up after the end until SIGINT/SIGTERM (default false: exit 0 once every reliable
    subscriber has acknowledged the last messages, at most 5 s)
lockstep : str
    an answer topic recorded in the bag (default empty: off), e.g. ``/gu/steering_cmd``: a
    stamped message (stamp ``t``) is published only once the live graph has answered, on
    that topic, every stamp before ``t`` that the bag holds an answer for, as the simulator's
    lockstep waits for the command of each step. The stamped messages are then published in
    stamp order and ``/clock`` follows their stamps, so the replayed graph sees its inputs in
    the order of the recorded run (the controller's phase reaches the estimator before the
    next sample), whatever the machine's load
lockstep_timeout : float
    wait at most this long [s] (default 2.0) for one answer; then go on (counted in the
    diagnostics, ``lockstep_timeouts``)

The node runs on the wall clock (no ``use_sim_time``). ``/diagnostics`` (1 Hz) carries the
published count of each topic (key ``published_<output topic>``, e.g. ``published_gu_drums``),
``generated_clock`` (the ``/clock`` messages it made), ``state`` and ``bag_time`` [s].

    ros2 run kite_gu replay_node --ros-args -p bag:=bags/run1 -p rate:=2.0
"""

from __future__ import annotations

import heapq
import sys
import threading
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from kite_gu import bag as kbag
from kite_gu.ros import interface as itf
from kite_gu.ros import spin
from kite_gu.ros.fastmsg import header_stamp_ns
from kite_gu.ros.node_base import KiteNode, declare, read_only_guard
from kite_gu.ros.vocab import topic_key

NAME = "replay_node"
ACK_TIMEOUT = 5.0  # [s] at the end, for reliable subscribers to acknowledge


@dataclass
class _Out:
    source: str  # topic in the bag
    topic: str  # published topic (after remap)
    msgtype: str
    pub: Any = None
    count: int = 0


def _publisher_qos(conns) -> QoSProfile:
    """Reliable, the recorded durability (transient local if any recorded publisher was)."""
    from rosbags.interfaces import QosDurability

    profiles = [q for c in conns for q in getattr(c.ext, "offered_qos_profiles", [])]
    latched = any(q.durability == QosDurability.TRANSIENT_LOCAL for q in profiles)
    depths = [q.depth for q in profiles if q.depth > 0]
    if latched:
        depth = max(depths) if depths else 1
    else:
        depth = max([1000] + depths)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class ReplayNode(KiteNode):
    """Publishes a bag's messages with their recorded (scaled) timing."""

    def __init__(self):
        super().__init__(NAME, sections=())
        bag = declare(self, "bag", "", "bag directory or .mcap file [path]")
        self.rate = declare(self, "rate", 1.0, "time scale; 0 = as fast as possible")
        topics = declare(self, "topics", [], "topics to replay; empty: all")
        exclude = declare(self, "exclude", [], "topics not to replay")
        remap = declare(self, "remap", [], 'remappings "from:=to"')
        self.publish_clock = declare(self, "publish_clock", True, "publish /clock (log times)")
        self.wait = declare(self, "wait_for_subscribers", 5.0, "wait for subscribers [s]")
        self.loop = declare(self, "loop", False, "start over at the end")
        self.keep_alive = declare(self, "keep_alive", False, "stay up after the end")
        self.lockstep = declare(self, "lockstep", "", "answer topic to wait for; empty: off")
        self.lockstep_timeout = declare(self, "lockstep_timeout", 2.0, "one answer's wait [s]")
        names = {"bag", "rate", "topics", "exclude", "remap", "publish_clock"}
        names |= {"wait_for_subscribers", "loop", "keep_alive", "lockstep", "lockstep_timeout"}
        self.add_on_set_parameters_callback(read_only_guard(names))
        if self.get_parameter("use_sim_time").value:
            raise SystemExit(self._fatal(f"{NAME} runs on the wall clock: do not set use_sim_time"))
        for key in ("publish_clock", "loop", "keep_alive"):
            if not isinstance(getattr(self, key), bool):
                raise SystemExit(self._fatal(f"parameter {key}: need true or false"))
        if not self.rate >= 0:
            raise SystemExit(
                self._fatal(f"rate must be >= 0 (0: as fast as possible), got {self.rate}")
            )
        if not self.wait >= 0:
            raise SystemExit(self._fatal(f"wait_for_subscribers must be >= 0 s, got {self.wait}"))
        if not self.lockstep_timeout > 0:
            raise SystemExit(
                self._fatal(f"lockstep_timeout must be > 0 s, got {self.lockstep_timeout}")
            )
        if not bag:
            raise SystemExit(self._fatal("parameter bag (the bag to replay) is required"))
        self.bag = Path(bag).expanduser()

        mapping: dict[str, str] = {}
        for rule in remap:
            src, sep, dst = rule.partition(":=")
            if not sep or not src.strip() or not dst.strip():
                raise SystemExit(self._fatal(f"remap {rule!r}: expected 'from:=to'"))
            mapping[_abs(src.strip())] = _abs(dst.strip())

        try:
            with kbag.open_bag(self.bag) as reader:
                conns = list(reader.connections)
                self.start_ns = reader.start_time if reader.message_count else 0
                self.end_ns = reader.end_time if reader.message_count else 0
                self.total = reader.message_count
        except kbag.BagError as exc:
            raise SystemExit(self._fatal(str(exc))) from None

        by_topic: dict[str, list] = defaultdict(list)
        for c in conns:
            by_topic[c.topic].append(c)
        wanted = [_abs(t) for t in topics] or sorted(by_topic)
        unknown = [
            t for t in wanted + [_abs(t) for t in exclude] + list(mapping) if t not in by_topic
        ]
        if unknown:
            raise SystemExit(
                self._fatal(
                    f"topics not in bag {self.bag}: {', '.join(sorted(set(unknown)))} "
                    f"(it has {', '.join(sorted(by_topic))})"
                )
            )
        excluded = {_abs(t) for t in exclude}
        self.clock_ticks = itf.CLOCK if self.publish_clock and itf.CLOCK in by_topic else None
        self.outs: dict[str, _Out] = {}
        for src in wanted:
            if src in excluded or (self.publish_clock and src == itf.CLOCK):
                continue
            types = {c.msgtype for c in by_topic[src]}
            if len(types) != 1:
                raise SystemExit(self._fatal(f"topic {src} has several types {sorted(types)}"))
            msgtype = types.pop()
            dst = mapping.get(src, src)
            if dst in {o.topic for o in self.outs.values()} or (
                self.publish_clock and dst == itf.CLOCK
            ):
                raise SystemExit(self._fatal(f"remap: two sources publish {dst}"))
            try:
                cls = kbag.message_class(msgtype)
            except (ImportError, AttributeError, ValueError) as exc:
                raise SystemExit(
                    self._fatal(f"topic {src}: type {msgtype} is not available ({exc})")
                ) from None
            out = _Out(src, dst, msgtype)
            out.pub = self.create_publisher(cls, dst, _publisher_qos(by_topic[src]))
            self.outs[src] = out
        if not self.outs and not self.publish_clock:
            raise SystemExit(self._fatal("nothing to replay (every topic excluded)"))
        self.clock_pub = None
        if self.publish_clock:
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST,
                depth=100,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.VOLATILE,
            )
            self.clock_pub = self.create_publisher(Clock, itf.CLOCK, qos)
        self._setup_lockstep(by_topic)
        self.state = "waiting"
        self.bag_time = 0
        self.clock_count = 0
        self.get_logger().info(
            f"replaying {self.bag}: {self.total} messages, "
            f"{(self.end_ns - self.start_ns) * 1e-9:.3f} s at rate {self.rate:g}"
            f"{' (as fast as possible)' if self.rate == 0 else ''}; topics "
            + ", ".join(
                o.source + (f" -> {o.topic}" if o.topic != o.source else "")
                for o in self.outs.values()
            )
            + (" + /clock" if self.publish_clock else "")
        )

    def _setup_lockstep(self, by_topic) -> None:
        """The recorded answer stamps, the live answers' subscription, the stamped outputs."""
        self.lockstep_timeouts = 0
        self.answers: list[int] = []  # recorded answer stamps [ns], sorted
        self._answered: set[int] = set()
        self._answer_cv = threading.Condition()
        self._stamped = {s for s, o in self.outs.items() if _has_header(o.msgtype)}
        if not self.lockstep:
            return
        topic = _abs(self.lockstep)
        if topic not in by_topic:
            raise SystemExit(self._fatal(f"lockstep: topic {topic} is not in bag {self.bag}"))
        types = {c.msgtype for c in by_topic[topic]}
        if len(types) != 1 or not _has_header(next(iter(types))):
            raise SystemExit(self._fatal(f"lockstep: {topic} is not one stamped message type"))
        if topic in {o.topic for o in self.outs.values()}:
            raise SystemExit(self._fatal(f"lockstep: {topic} is also replayed"))
        with kbag.open_bag(self.bag) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            recorded = _checked(reader.messages(connections=conns), self.bag)
            self.answers = sorted({header_stamp_ns(raw) for _, _, raw in recorded})
        cls = kbag.message_class(types.pop())
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1000,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )
        self.create_subscription(cls, topic, self._on_answer, qos, raw=True)
        self.lockstep_topic = topic

    def _on_answer(self, data: bytes) -> None:
        with self._answer_cv:
            self._answered.add(header_stamp_ns(data))
            self._answer_cv.notify_all()

    def _await_answers(self, stamp: int, pos: int, stop: threading.Event) -> int:
        """Wait until every recorded answer stamp before ``stamp`` (from index ``pos`` on) is
        answered live; return the index of the first recorded answer not before ``stamp``."""
        answers = self.answers
        while pos < len(answers) and answers[pos] < stamp:
            want = answers[pos]
            with self._answer_cv:
                ok = self._answer_cv.wait_for(
                    lambda want=want: want in self._answered or stop.is_set(),
                    self.lockstep_timeout,
                )
                self._answered.discard(want)
            if stop.is_set():
                return pos
            if not ok:
                self.lockstep_timeouts += 1
                self.get_logger().warning(
                    f"lockstep: no answer on {self.lockstep_topic} for stamp "
                    f"{want * 1e-9:.3f} s within {self.lockstep_timeout:g} s; going on",
                    throttle_duration_sec=5.0,
                )
            pos += 1
        return pos

    # ------------------------------------------------------------------------------ play
    def _outputs(self):
        pubs = [(o.topic, o.pub) for o in self.outs.values()]
        if self.clock_pub is not None:
            pubs.append((itf.CLOCK, self.clock_pub))
        return pubs

    def _wait_for_subscribers(self, stop: threading.Event) -> None:
        deadline = time.monotonic() + self.wait
        while not stop.is_set():
            missing = [t for t, p in self._outputs() if p.get_subscription_count() == 0]
            if not missing:
                return
            if time.monotonic() >= deadline:
                self.get_logger().warning(
                    f"starting after {self.wait:g} s without subscribers on {', '.join(missing)}"
                )
                return
            stop.wait(0.02)

    def play(self, stop: threading.Event) -> int:
        """Replay (blocking) until the end of the bag or ``stop``; return the exit code: 0, 2
        when the bag cannot be read to its end, 1 on another error."""
        try:
            return self._play(stop)
        except Exception as exc:  # noqa: BLE001
            if stop.is_set() or not self.context.ok():  # SIGINT/SIGTERM: rcl calls fail
                self.state = "stopped"
                return 0
            if isinstance(exc, kbag.BagError):
                self._fatal(str(exc))
                return 2
            self._fatal(f"replay failed: {exc!r}")
            return 1

    def _play(self, stop: threading.Event) -> int:
        if self.wait > 0:
            self._wait_for_subscribers(stop)
        self.state = "playing"
        while not stop.is_set():
            self._play_once(stop)
            if not self.loop:
                break
        if stop.is_set():
            self.state = "stopped"
            return 0
        self.state = "done"
        deadline = time.monotonic() + ACK_TIMEOUT
        for _, pub in self._outputs():
            left = deadline - time.monotonic()
            if left > 0:
                pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        counts = ", ".join(f"{o.topic}: {o.count}" for o in self.outs.values())
        clock = f"; generated /clock: {self.clock_count}" if self.clock_pub is not None else ""
        self.get_logger().info(f"end of bag: published {counts}{clock}")
        if self.keep_alive:
            stop.wait()
        return 0

    def _play_once(self, stop: threading.Event) -> None:
        outs = self.outs
        clock_pub = self.clock_pub
        ticks = self.clock_ticks
        rate = self.rate
        last_clock = None
        t0_bag = t0_wall = None
        lockstep = bool(self.answers)
        stamped = self._stamped
        pos = 0  # next recorded answer stamp to wait for
        with self._answer_cv:
            self._answered.clear()
        with kbag.open_bag(self.bag) as reader:
            conns = [c for c in reader.connections if c.topic in outs or c.topic == ticks]
            items = _checked(reader.messages(connections=conns), self.bag)
            if lockstep:  # in stamp order, as the simulator published them
                items = _in_stamp_order(items, stamped)
            for conn, t, raw in items:
                if stop.is_set():
                    return
                if t0_bag is None:
                    t0_bag, t0_wall = t, time.perf_counter()
                if rate > 0:
                    delay = t0_wall + (t - t0_bag) * 1e-9 / rate - time.perf_counter()
                    if delay > 0 and stop.wait(delay):
                        return
                self.bag_time = t
                if clock_pub is not None and t != last_clock:
                    last_clock = t
                    msg = Clock()
                    msg.clock.sec, msg.clock.nanosec = divmod(t, 1_000_000_000)
                    clock_pub.publish(msg)
                    self.clock_count += 1
                out = outs.get(conn.topic)
                if out is not None:
                    if lockstep and conn.topic in stamped:
                        pos = self._await_answers(header_stamp_ns(raw), pos, stop)
                        if stop.is_set():
                            return
                    out.pub.publish(bytes(raw))
                    out.count += 1

    def diagnostic_values(self) -> dict[str, Any]:
        values: dict[str, Any] = {
            "bag": str(self.bag),
            "state": self.state,
            "rate": self.rate,
            "bag_time": self.bag_time * 1e-9,
            "generated_clock": self.clock_count,
        }
        if self.lockstep:
            values["lockstep_timeouts"] = self.lockstep_timeouts
        for o in self.outs.values():
            values[topic_key("published", o.topic)] = o.count
        return values


def _checked(messages, path):
    """The bag's messages; a read error (damaged bag) becomes a :class:`kbag.BagError`."""
    it = iter(messages)
    while True:
        try:
            item = next(it)
        except StopIteration:
            return
        except Exception as exc:  # noqa: BLE001 - rosbags reader errors
            raise kbag.BagError(f"cannot read bag {path}: {exc}") from None
        yield item


#: how far [ns of bag time] a message may be logged after one with a later stamp (a recorder
#: behind on a loaded machine logs samples seconds late: 6.7 s measured in the test suite)
REORDER_WINDOW_NS = 60_000_000_000


def _in_stamp_order(items, stamped: set[str]):
    """The bag's messages with the stamped topics' ones in header-stamp order, each message's
    time its stamp (else its log time, never going backwards).

    The recorder logs a message at the latest ``/clock`` it has received, so a sample of step
    ``k`` can be logged after one of step ``k + 1`` (the clock ticked between their deliveries;
    on a loaded machine the recorder's data callbacks fall seconds behind its clock).
    A lockstep replay in log order would then wait for the answer to step ``k`` before
    publishing the sample it needs. Messages are held up to :data:`REORDER_WINDOW_NS` and
    released in stamp order, those of one stamp in the simulator's order
    (``interface.SENSOR_ORDER``)."""
    rank = {topic: k for k, topic in enumerate(itf.SENSOR_ORDER)}
    heap: list = []
    seq = 0
    last = None
    for conn, t, raw in items:
        key = header_stamp_ns(raw) if conn.topic in stamped else t
        heapq.heappush(heap, (key, rank.get(conn.topic, len(rank)), seq, conn, raw))
        seq += 1
        while heap and heap[0][0] < t - REORDER_WINDOW_NS:
            key, _, _, c, r = heapq.heappop(heap)
            last = key if last is None else max(last, key)
            yield c, last, r
    while heap:
        key, _, _, c, r = heapq.heappop(heap)
        last = key if last is None else max(last, key)
        yield c, last, r


def _has_header(msgtype: str) -> bool:
    fields = kbag.message_class(msgtype).get_fields_and_field_types()
    return next(iter(fields), None) == "header"


def _abs(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def main(args: list[str] | None = None) -> int:
    """Init, create the node, spin it in a thread while the main thread replays (the loop of
    every node process, kite_gu.ros.spin); SIGINT/SIGTERM stop the replay and shut down
    cleanly (exit 0); 2 on a refused parameter or an unreadable bag."""
    return spin.run(
        [ReplayNode], args, work=lambda nodes, stop: nodes[0].play(stop), timeout_sec=0.1
    )


if __name__ == "__main__":
    sys.exit(main())
