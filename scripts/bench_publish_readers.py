#!/usr/bin/env python3
"""What one more matched reader costs a publisher: the recorder's price on the control path.

    python scripts/bench_publish_readers.py [--messages N] [--readers K]

Publishes N JointState messages (three drums' worth, about sim_node's ``/gu/drums``) from
this process with 0, 1, ..., K readers in their own processes (rclpy EventsExecutor, raw
subscriptions, depth 1000, as the recorder's), twice each, pausing 0.5 ms every 20 messages,
and prints the publisher's wall and CPU time per publish. Only a benchmark: it prints, it
asserts nothing. Run it with ``ROS_DOMAIN_ID`` set to a free domain (``source env.sh`` first).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

READER = """
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import QoSProfile
from rclpy.task import Future
from sensor_msgs.msg import JointState
rclpy.init()
n = rclpy.create_node("bench_reader")
n.create_subscription(JointState, "/bench_publish", lambda d: None, QoSProfile(depth=1000),
                      raw=True)
e = EventsExecutor()
e.add_node(n)
try:
    while rclpy.ok():
        e.spin_until_future_complete(Future(), timeout_sec=1.0)
except Exception:
    pass
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--messages", type=int, default=20000)
    ap.add_argument("--readers", type=int, default=2)
    args = ap.parse_args()

    import rclpy
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    pub = node.create_publisher(JointState, "/bench_publish", QoSProfile(depth=1000))
    m = JointState()
    m.name = ["main", "left", "right"]
    m.position = m.velocity = m.effort = [1.0, 2.0, 3.0]
    readers: list[subprocess.Popen] = []
    pause, every = 0.0005, 20
    try:
        for k in range(args.readers + 1):
            if k:
                readers.append(subprocess.Popen([sys.executable, "-c", READER]))
                end = time.monotonic() + 30.0
                while pub.get_subscription_count() < k and time.monotonic() < end:
                    time.sleep(0.05)
                time.sleep(1.0)
            for _ in range(2):
                n = args.messages
                w0, c0 = time.perf_counter(), time.process_time()
                for i in range(n):
                    pub.publish(m)
                    if i % every == 0:
                        time.sleep(pause)
                w1, c1 = time.perf_counter(), time.process_time()
                wall = (w1 - w0 - n / every * pause) / n * 1e6
                print(
                    f"{pub.get_subscription_count()} reader(s): {wall:.1f} us wall, "
                    f"{(c1 - c0) / n * 1e6:.1f} us CPU per publish",
                    flush=True,
                )
    finally:
        for r in readers:
            r.terminate()
        for r in readers:
            r.wait(timeout=10)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
