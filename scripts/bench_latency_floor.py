#!/usr/bin/env python3
"""The floor under the graph's real-time control latency: the same message path with no work.

    python scripts/bench_latency_floor.py [--seconds S] [--recorder] [--clock]

Three bare rclpy processes (EventsExecutor, the stream QoS of our topics, raw bytes) in the
shape of the steering path: ``ground`` publishes three JointState samples per 10 ms wall
period (as sim_node: line angles, anemometer, drums) and three more afterwards (as its
truth topics); ``est`` answers the third sample with one JointState (the estimate) and one
more (the estimated wind); ``ctl`` answers the estimate with one command and one state
message; ``ground`` measures the wall time from its last sample published to the command
taken, as sim_node does (kite_gu.ros.latency). ``--recorder`` adds a process that takes every
message (as recorder_node), ``--clock`` a /clock message before the samples, taken by ``ctl``
(as the controller on sim time). Nothing is computed in the callbacks: what it prints (p50,
p99, max) is what rclpy and DDS cost on this machine for that path. Only a benchmark: it
prints figures, it asserts nothing.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

TOPICS_IN = ("s_angles", "s_wind", "s_drums")
TOPICS_TRUTH = ("s_odom", "s_simwind", "s_state")


def _qos():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1000,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def _payload(n: int) -> bytes:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    m = JointState()
    m.name = [f"j{i}" for i in range(n)]
    m.position = [0.1] * n
    m.velocity = [0.2] * n
    return serialize_message(m)


def _none(data: bytes) -> None:
    pass


def role(name: str, seconds: float, clock: bool) -> None:
    import numpy as np
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node(f"floor_{name}")
    qos = _qos()
    ex = EventsExecutor()
    ex.add_node(node)
    sample, estimate = _payload(3), _payload(12)
    keep = []

    if name == "est":
        pub_e = node.create_publisher(JointState, "f_estimate", qos)
        pub_w = node.create_publisher(JointState, "f_estwind", qos)

        def on_drums(data: bytes) -> None:
            pub_e.publish(estimate)
            pub_w.publish(sample)

        keep.append(
            node.create_subscription(JointState, "f_ctlstate", lambda d: None, qos, raw=True)
        )
        for t in TOPICS_IN[:2]:
            keep.append(node.create_subscription(JointState, t, lambda d: None, qos, raw=True))
        keep.append(node.create_subscription(JointState, "s_drums", on_drums, qos, raw=True))
    elif name == "ctl":
        pub_c = node.create_publisher(JointState, "f_cmd", qos)
        pub_s = node.create_publisher(JointState, "f_ctlstate", qos)

        def on_est(data: bytes) -> None:
            pub_c.publish(sample)
            pub_s.publish(estimate)

        keep.append(node.create_subscription(JointState, "f_estimate", on_est, qos, raw=True))
        if clock:
            keep.append(node.create_subscription(Clock, "f_clock", lambda d: None, qos, raw=True))
    elif name == "reel":
        pub_r = node.create_publisher(JointState, "f_drumcmd", qos)
        pub_rs = node.create_publisher(JointState, "f_reelstate", qos)

        def on_drums_reel(data: bytes) -> None:
            pub_r.publish(sample)
            pub_rs.publish(sample)

        keep.append(node.create_subscription(JointState, "s_drums", on_drums_reel, qos, raw=True))
        keep.append(
            node.create_subscription(JointState, "f_ctlstate", lambda d: None, qos, raw=True)
        )
    elif name == "rec":
        every = (*TOPICS_IN, *TOPICS_TRUTH, "f_estimate", "f_estwind", "f_cmd", "f_ctlstate")
        every += ("f_drumcmd", "f_reelstate")
        for t in every:
            keep.append(node.create_subscription(JointState, t, lambda d: None, qos, raw=True))
    if name != "ground":
        from rclpy.executors import ExternalShutdownException

        try:
            while rclpy.ok():
                ex.spin_once(timeout_sec=0.5)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        return

    pubs = [node.create_publisher(JointState, t, qos) for t in (*TOPICS_IN, *TOPICS_TRUTH)]
    pub_clock = node.create_publisher(Clock, "f_clock", qos)
    from rclpy.serialization import serialize_message

    clock_bytes = serialize_message(Clock())
    sent = [0.0]
    lat: list[float] = []

    def on_cmd(data: bytes) -> None:
        if sent[0]:
            lat.append(time.monotonic() - sent[0])
            sent[0] = 0.0

    keep.append(node.create_subscription(JointState, "f_cmd", on_cmd, qos, raw=True))
    keep.append(node.create_subscription(JointState, "f_drumcmd", lambda d: None, qos, raw=True))

    def step() -> None:
        if clock:
            pub_clock.publish(clock_bytes)
        for p in pubs[:3]:
            p.publish(sample)
        sent[0] = time.monotonic()
        for p in pubs[3:]:
            p.publish(sample)

    # wait until est and ctl answer, then measure
    deadline = time.monotonic() + 15.0
    while pubs[2].get_subscription_count() < 1 or node.count_subscribers("f_cmd") < 1:
        ex.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise SystemExit("the other processes did not come up")
    while not lat and time.monotonic() < deadline:
        step()
        ex.spin_once(timeout_sec=0.05)
    lat.clear()
    node.create_timer(0.01, step)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    a = np.array(lat) * 1e3
    p50, p99 = np.percentile(a, [50, 99])
    print(f"p50 {p50:.3f} ms  p99 {p99:.3f} ms  max {a.max():.3f} ms  n {a.size}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--recorder", action="store_true")
    ap.add_argument("--clock", action="store_true")
    ap.add_argument("--role", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.role:
        role(a.role, a.seconds, a.clock)
        return 0
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("ROS_DOMAIN_ID", str(150 + os.getpid() % 50))
    me = [sys.executable, __file__, "--seconds", str(a.seconds)] + (["--clock"] if a.clock else [])
    roles = ["est", "ctl", "reel"] + (["rec"] if a.recorder else [])
    helpers = [subprocess.Popen([*me, "--role", r], env=env) for r in roles]
    try:
        return subprocess.run([*me, "--role", "ground"], env=env).returncode
    finally:
        for p in helpers:
            p.terminate()
        for p in helpers:
            p.wait(timeout=10)


if __name__ == "__main__":
    sys.exit(main())
