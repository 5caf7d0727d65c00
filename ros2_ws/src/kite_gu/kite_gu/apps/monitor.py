"""Watch a running graph: print progress, end when the cycles are done.

Subscribes ``/controller/phase``, ``/controller/state`` and ``/diagnostics`` (sim time) and
prints one line per phase change (sim time, cycle, real-time factor) to stderr. Exits with

* 0 when the phase ``done`` is published (all cycles flown),
* 3 when ``--max-sim-time`` of sim time passes first,
* 4 when ``sim_node`` reports that the simulation ended (crash, ...),
* 5 when no ``/clock`` arrives for ``--stall-timeout`` wall seconds (the graph is stuck),
* 6 when the graph does not come up within ``--startup-timeout``.

Used by ``scripts/full_cycle.sh``; run as ``python -m kite_gu.apps.monitor``.
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from kite_gu.ros import interface as itf


class Monitor(Node):
    def __init__(self, cycles: int):
        super().__init__("monitor", parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.cycles = cycles
        self.phase = ""
        self.cycle = 0
        self.sim_t = 0.0
        self.wall0 = time.monotonic()
        self.last_clock_wall = None
        self.sim_ended = ""
        self.missed = "0"
        self.done = False
        self.create_subscription(String, itf.PHASE, self._on_phase, itf.LATCHED_QOS)
        self.create_subscription(Clock, itf.CLOCK, self._on_clock, itf.CLOCK_QOS)
        self.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, self._on_diag, 50)

    def _on_clock(self, msg: Clock) -> None:
        self.sim_t = itf.from_time(msg.clock)
        self.last_clock_wall = time.monotonic()

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name != "kite_gu/sim_node":
                continue
            values = {kv.key: kv.value for kv in st.values}
            self.missed = values.get("missed_deadlines", self.missed)
            ended = values.get("ended", "")
            if ended and ended not in ("", "none", "running", "duration"):
                self.sim_ended = ended

    def _on_phase(self, msg: String) -> None:
        if msg.data == "traction" and self.phase in ("retraction",):
            self.cycle += 1
        self.phase = msg.data
        wall = time.monotonic() - self.wall0
        rt = self.sim_t / wall if wall > 0 else 0.0
        total = f"/{self.cycles}" if self.cycles else ""
        print(
            f"[monitor] t = {self.sim_t:7.2f} s  cycle {self.cycle + 1}{total}  phase "
            f"{msg.data:<10}  {rt:5.1f}x real time  missed deadlines {self.missed}",
            file=sys.stderr,
            flush=True,
        )
        if msg.data == "done":
            self.done = True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="monitor", description=__doc__.split("\n")[0])
    ap.add_argument("--cycles", type=int, default=0)
    ap.add_argument("--max-sim-time", type=float, default=1e9)
    ap.add_argument("--stall-timeout", type=float, default=30.0)
    ap.add_argument("--startup-timeout", type=float, default=60.0)
    args = ap.parse_args(argv)
    rclpy.init()
    node = Monitor(args.cycles)
    code = 0
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.1)
            now = time.monotonic()
            if node.done:
                break
            if node.sim_ended:
                print(f"[monitor] the simulation ended: {node.sim_ended}", file=sys.stderr)
                code = 4
                break
            if node.sim_t >= args.max_sim_time:
                print(f"[monitor] sim-time limit {args.max_sim_time} s reached", file=sys.stderr)
                code = 3
                break
            if node.last_clock_wall is None:
                if now - node.wall0 > args.startup_timeout:
                    print("[monitor] no /clock: the graph did not start", file=sys.stderr)
                    code = 6
                    break
            elif now - node.last_clock_wall > args.stall_timeout:
                print(f"[monitor] /clock stalled at t = {node.sim_t:.2f} s", file=sys.stderr)
                code = 5
                break
    except KeyboardInterrupt:
        code = 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
