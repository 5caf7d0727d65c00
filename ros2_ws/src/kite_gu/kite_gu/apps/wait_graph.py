"""Wait until topics have at least the given numbers of subscribers (for scripts).

    python -m kite_gu.apps.wait_graph /topic=N [/topic=N ...] [--timeout S]

Exit 0 when all counts are reached, 1 after the timeout (naming what is missing).
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from rclpy.node import Node


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="wait_graph", description=__doc__.split("\n")[0])
    ap.add_argument("want", nargs="+", metavar="TOPIC=N")
    ap.add_argument("--timeout", type=float, default=30.0)
    args = ap.parse_args(argv)
    want = {}
    for item in args.want:
        topic, sep, n = item.rpartition("=")
        if not sep or not n.isdigit():
            print(f"wait_graph: error: expected TOPIC=N, got {item!r}", file=sys.stderr)
            return 2
        want[topic] = int(n)
    rclpy.init()
    node = Node("wait_graph")
    end = time.monotonic() + args.timeout
    try:
        while True:
            missing = {t: n for t, n in want.items() if node.count_subscribers(t) < n}
            if not missing:
                return 0
            if time.monotonic() > end:
                print(f"wait_graph: still missing subscribers: {missing}", file=sys.stderr)
                return 1
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
