"""recorder_node: record every topic of the graph into a rosbag2 bag (MCAP storage).

Topics are found as they appear, by polling the graph every ``discovery_period`` seconds (wall
time), and subscribed with ``raw=True``: the serialized bytes are written as received, nothing
is decoded (about 25 k msg/s and more with the EventsExecutor). ``/clock``, ``/rosout``,
``/diagnostics`` and ``/parameter_events`` are recorded like any other topic.

In a namespace (``--ros-args -r __ns:=/gu2``, with ``/clock`` remapped into it as the launcher
does, :func:`kite_gu.ros.interface.namespace_args`) the recorder keeps to its ground unit: the
topics under its namespace and the global ``/diagnostics``, ``/rosout``, ``/parameter_events``;
in the root namespace every topic but another unit's (``kite_gu.ros.interface.in_unit``). Its
clock is ``/clock`` as remapped. Relative names in ``topics`` and ``exclude`` are taken in the
node's namespace.

Parameters (read at start only)
-------------------------------
output : str
    bag directory to create; it must not exist and its parent must (else exit code 2)
topics : list of str
    topics to record (default: empty = all)
exclude : list of str
    topics not to record
discovery_period : float
    graph polling period [s] (wall), default 0.2
compression : str
    ``none`` (default) or ``zstd`` (MCAP chunk compression, about 9x smaller at the same speed)
time_source : str
    log time of each message: ``sim`` (default) the latest ``/clock`` value received (0 before
    the first one), or ``wall`` the system time at reception
depth : int
    KEEP_LAST depth of every subscription (default 1000, so nothing is dropped)
chunk_period : float
    close the current MCAP chunk and flush it to the file at least this often [s] (wall,
    default 1.0; 0 = only when it reaches 1 MiB). A killed recorder loses at most this much:
    ``python -m kite_gu.bag recover BAG`` rebuilds the bag from the complete chunks.

QoS: each topic is subscribed reliable if all its publishers are reliable (else best effort),
transient local if all its publishers are transient local (else volatile; e.g. the latched
``/controller/phase``), KEEP_LAST ``depth``. When a new publisher needs a weaker QoS, the
subscription is recreated. The publishers' QoS profiles are stored in the bag (the replay
offers them again).

The node itself does not use sim time (its discovery, flush and diagnostics timers run on the
wall clock). On SIGINT/SIGTERM the writer is closed (``metadata.yaml`` complete) and the node
exits 0 after logging a per-topic summary. ``/diagnostics`` (1 Hz wall) carries the received
count of each topic (key ``received_<topic>``, e.g. ``received_gu_drums``), ``messages``,
``flushed`` (messages known to be in closed chunks on disk), ``chunks`` and ``clock`` (latest
sim time [s]).

    ros2 run kite_gu recorder_node --ros-args -p output:=bags/run1
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from kite_gu import bag as kbag
from kite_gu.ros import interface as itf
from kite_gu.ros.codecs import clock_ns
from kite_gu.ros.interface import matching_qos
from kite_gu.ros.node_base import KiteNode, declare, read_only_guard, run_node
from kite_gu.ros.vocab import topic_key

NAME = "recorder_node"


def _bag_qos(q) -> Any:
    """A rosbags ``Qos`` of an rclpy ``QoSProfile`` (as offered by a publisher)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def t(d) -> QosTime:
        ns = int(d.nanoseconds)
        return QosTime(ns // 1_000_000_000, ns % 1_000_000_000)

    def enum(cls, v, unknown):
        try:
            return cls(int(v))
        except ValueError:
            return unknown

    return Qos(
        enum(QosHistory, q.history, QosHistory.UNKNOWN),
        int(q.depth),
        enum(QosReliability, q.reliability, QosReliability.UNKNOWN),
        enum(QosDurability, q.durability, QosDurability.UNKNOWN),
        t(q.deadline),
        t(q.lifespan),
        enum(QosLiveliness, q.liveliness, QosLiveliness.UNKNOWN),
        t(q.liveliness_lease_duration),
        bool(q.avoid_ros_namespace_conventions),
    )


def _weaker(new: QoSProfile, old: QoSProfile) -> bool:
    return (
        new.reliability == ReliabilityPolicy.BEST_EFFORT
        and old.reliability == ReliabilityPolicy.RELIABLE
    ) or (
        new.durability == DurabilityPolicy.VOLATILE
        and old.durability == DurabilityPolicy.TRANSIENT_LOCAL
    )


@dataclass
class _Topic:
    name: str
    msgtype: str
    cls: Any
    qos: QoSProfile
    publishers: int
    conn: Any = None  # rosbags Connection; None: received (for the clock) but not recorded
    sub: Any = None
    count: int = 0


class RecorderNode(KiteNode):
    """Records every (selected) topic of the graph into a rosbag2 bag."""

    def __init__(self):
        super().__init__(NAME, sections=())
        output = declare(self, "output", "", "bag directory to create (must not exist) [path]")
        wanted = declare(self, "topics", [], "topics to record; empty: all of its ground unit")
        excluded = declare(self, "exclude", [], "topics not to record")
        period = declare(self, "discovery_period", 0.2, "graph polling period [s] (wall)")
        compression = declare(self, "compression", "none", "MCAP chunk compression: none|zstd")
        self.time_source = declare(self, "time_source", "sim", "log time: sim (/clock) or wall")
        self.depth = declare(self, "depth", 1000, "KEEP_LAST depth of the subscriptions")
        chunk_period = declare(self, "chunk_period", 1.0, "flush a chunk at least every [s]")
        names = {"output", "topics", "exclude", "discovery_period", "compression"}
        names |= {"time_source", "depth", "chunk_period"}
        self.add_on_set_parameters_callback(read_only_guard(names))

        try:
            self.wanted = {self.resolve_topic_name(t, only_expand=True) for t in wanted}
            self.excluded = {self.resolve_topic_name(t, only_expand=True) for t in excluded}
        except Exception as exc:  # noqa: BLE001 - rclpy raises its own InvalidTopicNameException
            raise SystemExit(self._fatal(f"topics / exclude: {exc}")) from None
        self.namespace = self.get_namespace()
        self.clock_topic = self.resolve_topic_name(itf.CLOCK)  # /clock as remapped
        if self.get_parameter("use_sim_time").value:
            raise SystemExit(self._fatal(f"{NAME} runs on the wall clock: do not set use_sim_time"))
        if compression not in ("none", "zstd"):
            raise SystemExit(self._fatal(f"compression must be none or zstd, got {compression!r}"))
        if self.time_source not in ("sim", "wall"):
            raise SystemExit(
                self._fatal(f"time_source must be sim or wall, got {self.time_source!r}")
            )
        if not period > 0:
            raise SystemExit(self._fatal(f"discovery_period must be > 0 s, got {period}"))
        if not chunk_period >= 0:
            raise SystemExit(self._fatal(f"chunk_period must be >= 0 s, got {chunk_period}"))
        if not isinstance(self.depth, int) or self.depth < 1:
            raise SystemExit(self._fatal(f"depth must be an integer >= 1, got {self.depth!r}"))
        if not output:
            raise SystemExit(self._fatal("parameter output (the bag directory) is required"))
        self.output = Path(output).expanduser().absolute()
        if self.output.exists():
            raise SystemExit(
                self._fatal(f"output {self.output} exists already (a bag is never overwritten)")
            )
        if not self.output.parent.is_dir():
            raise SystemExit(
                self._fatal(f"the parent directory of output {self.output} does not exist")
            )

        from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

        self.writer = Writer(self.output, version=9, storage_plugin=StoragePlugin.MCAP)
        if compression == "zstd":
            self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            self.writer.open()
        except Exception as exc:  # noqa: BLE001 - WriterError, OSError
            raise SystemExit(self._fatal(f"cannot create bag {self.output}: {exc}")) from None
        self.typestore = kbag.jazzy_typestore()
        self.sim = self.time_source == "sim"
        self.sim_ns = 0  # latest /clock [ns]
        self.clock_seen = False
        self.topics: dict[str, _Topic] = {}
        self.skipped: dict[str, str] = {}  # topic -> reason (warned once)
        self.flushed = 0
        self.chunks = 0
        self.write_errors = 0
        self.first_message_wall: float | None = None
        self.warned_no_clock = False
        self.started = time.time()
        self.discovery_timer = self.create_timer(period, self._discover)
        self.flush_timer = self.create_timer(chunk_period, self._flush) if chunk_period else None
        self.get_logger().info(
            f"recording into {self.output} (time source {self.time_source}, "
            f"compression {compression}); topics: {sorted(self.wanted) or 'all'}"
            + (f", excluding {sorted(self.excluded)}" if self.excluded else "")
        )
        self._discover()

    # ------------------------------------------------------------------------ discovery
    def _recorded(self, name: str) -> bool:
        if self.wanted:
            return name in self.wanted and name not in self.excluded
        own = name == self.clock_topic or itf.in_unit(name, self.namespace)
        return own and name not in self.excluded

    def _discover(self) -> None:
        if self.writer is None:
            return
        graph = self.get_topic_names_and_types()
        graph.sort(key=lambda nt: nt[0] != self.clock_topic)  # the clock first: it stamps the rest
        for name, types in graph:
            if name in self.skipped:
                continue
            t = self.topics.get(name)
            if t is None:
                record = self._recorded(name)
                if record or (name == self.clock_topic and self.sim):
                    self._add(name, types, record)
                continue
            n = self.count_publishers(name)
            if n != t.publishers:
                t.publishers = n
                qos = matching_qos(self.get_publishers_info_by_topic(name), self.depth)
                if n and _weaker(qos, t.qos):
                    self.get_logger().warning(
                        f"{name}: a new publisher offers a weaker QoS, resubscribing "
                        f"({qos.reliability.name.lower()}, {qos.durability.name.lower()})"
                    )
                    self.destroy_subscription(t.sub)
                    t.qos = qos
                    t.sub = self.create_subscription(t.cls, name, self._callback(t), qos, raw=True)
        if self.sim and not self.clock_seen and not self.warned_no_clock:
            if self.first_message_wall and time.monotonic() - self.first_message_wall > 5.0:
                self.warned_no_clock = True
                self.get_logger().warning(
                    "no /clock received for 5 s: log times stay 0 until it comes "
                    "(use time_source:=wall to record without a simulation)"
                )

    def _skip(self, name: str, reason: str) -> None:
        self.skipped[name] = reason
        self.get_logger().warning(f"not recording {name}: {reason}")

    def _add(self, name: str, types: list[str], record: bool) -> None:
        found = itf.published(self, name, types)
        if found is None:
            return  # no publisher yet: QoS unknown, try again at the next poll
        if isinstance(found, str):
            self._skip(name, found)
            return
        infos, msgtype, cls = found.infos, found.msgtype, found.cls
        conn = None
        if record:
            try:
                kbag.ensure_type(msgtype, self.typestore)
                conn = self.writer.add_connection(
                    name,
                    msgtype,
                    typestore=self.typestore,
                    offered_qos_profiles=[_bag_qos(i.qos_profile) for i in infos],
                )
            except Exception as exc:  # noqa: BLE001 - unknown type, bad definition
                self._skip(name, f"no message definition for {msgtype}: {exc}")
                return
        qos = matching_qos(infos, self.depth)
        t = _Topic(name, msgtype, cls, qos, len(infos), conn)
        t.sub = self.create_subscription(cls, name, self._callback(t), qos, raw=True)
        self.topics[name] = t
        self.get_logger().info(
            f"{'recording' if record else 'following'} {name} [{msgtype}] "
            f"({qos.reliability.name.lower()}, {qos.durability.name.lower()}, "
            f"{len(infos)} publisher(s))"
        )

    # -------------------------------------------------------------------------- writing
    def _callback(self, t: _Topic):
        write = self.writer.write
        conn = t.conn
        sim = self.sim
        wall = time.time_ns

        if t.name == self.clock_topic:

            def on_clock(data: bytes) -> None:
                t.count += 1
                try:
                    ns = clock_ns(data)
                    self.sim_ns = ns
                    if not self.clock_seen:
                        self.clock_seen = True
                        self.get_logger().info(f"first /clock: {ns * 1e-9:.6f} s")
                    if conn is not None:
                        write(conn, ns if sim else wall(), data)
                except Exception as exc:  # noqa: BLE001 - a callback must not kill the node
                    self._error(t, exc)

            return on_clock

        def on_message(data: bytes) -> None:
            t.count += 1
            try:
                write(conn, self.sim_ns if sim else wall(), data)
            except Exception as exc:  # noqa: BLE001
                self._error(t, exc)
            if self.first_message_wall is None:
                self.first_message_wall = time.monotonic()

        return on_message

    def _error(self, t: _Topic, exc: Exception) -> None:
        self.write_errors += 1
        if self.write_errors <= 10 or self.write_errors % 1000 == 0:
            self.get_logger().error(f"{t.name}: write failed ({self.write_errors}): {exc!r}")

    def _flush(self) -> None:
        """Close the pending chunk and push it to the file (bounds the loss of a kill)."""
        storage = self.writer.storage if self.writer is not None else None
        if storage is None:
            return
        try:  # rosbags' McapWriter internals (rosbags 0.11): the pending chunk and the file
            if storage.chunk.bio.tell():
                storage.close_chunk()
                self.chunks += 1
            storage.bio.flush()
        except AttributeError as exc:
            self.get_logger().warning(f"periodic chunk flush unavailable, disabled: {exc}")
            self.flush_timer.cancel()
            return
        self.flushed = sum(self.writer.counts.values())

    # ---------------------------------------------------------------------- diagnostics
    def diagnostic_values(self) -> dict[str, Any]:
        values: dict[str, Any] = {
            "bag": str(self.output),
            "time_source": self.time_source,
            "clock": self.sim_ns * 1e-9,
            "topics": sum(1 for t in self.topics.values() if t.conn is not None),
            "messages": sum(t.count for t in self.topics.values() if t.conn is not None),
            "flushed": self.flushed,
            "chunks": self.chunks,
            "write_errors": self.write_errors,
        }
        if self.skipped:
            values["skipped"] = ", ".join(sorted(self.skipped))
        for name in sorted(self.topics):
            values[topic_key("received", name)] = self.topics[name].count
        return values

    # -------------------------------------------------------------------------- closing
    def close(self) -> None:
        """Stop the subscriptions, close the bag (``metadata.yaml``), log a summary."""
        if self.writer is None:
            return
        for t in self.topics.values():
            self.destroy_subscription(t.sub)
        writer, self.writer = self.writer, None
        writer.close()
        recorded = [t for t in self.topics.values() if t.conn is not None]
        total = sum(writer.counts.values())
        span = max(0, writer.max_timestamp - writer.min_timestamp) * 1e-9 if total else 0.0
        width = max([len(t.name) for t in recorded] + [5])
        lines = [
            f"closed {self.output}: {total} messages on {len(recorded)} topics, "
            f"{span:.3f} s of {self.time_source} time, {time.time() - self.started:.1f} s wall"
        ]
        for t in sorted(recorded, key=lambda t: t.name):
            lines.append(f"  {t.name:<{width}} {writer.counts[t.conn.id]:>9}  {t.msgtype}")
        if self.skipped:
            lines.append(f"  not recorded: {self.skipped}")
        if self.write_errors:
            lines.append(f"  write errors: {self.write_errors}")
        text = "\n".join(lines)
        if self.context.ok():
            self.get_logger().info(text)
        else:  # after SIGINT/SIGTERM /rosout is gone: a node logger would complain
            print(f"[INFO] [{self.get_name()}]: {text}", file=sys.stderr, flush=True)


def main(args: list[str] | None = None) -> int:
    return run_node(RecorderNode, args)


if __name__ == "__main__":
    sys.exit(main())
