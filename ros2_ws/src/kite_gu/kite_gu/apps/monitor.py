"""Watch a running graph: print progress, end when the cycles are done.

Subscribes ``/controller/phase``, ``/controller/state`` and ``/diagnostics`` (sim time) and
prints one line per phase change (sim time, cycle, real-time factor) to stderr. Exits with

* 0 when the phase ``done`` is published (all cycles flown),
* 3 when ``--max-sim-time`` of sim time passes first,
* 4 when ``sim_node`` reports that the simulation ended (crash, ...),
* 5 when no ``/clock`` arrives for ``--stall-timeout`` wall seconds (the graph is stuck),
* 6 when the graph does not come up within ``--startup-timeout``.

Process faults (``--process-faults FILE``, lines in the syntax of docs/faults.md, and
``--nodes-dir DIR`` where the script left ``<node>.pid`` and ``<node>.argv``): at the fault's
sim time the monitor sends SIGKILL (then restarts the node from its argv after the fault's
wall delay, the controller with ``resume_phase``/``resume_cycle``/``resume_side`` from the
last ``/controller/phase`` and ``/controller/state``, and writes the new PID) or SIGSTOP
(then SIGCONT after the delay). Each action is printed with the wall and sim time.

Used by ``scripts/full_cycle.sh``; run as ``python -m kite_gu.apps.monitor``.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from kite_gu.core.faults import ProcessFault, parse_fault
from kite_gu.ros import interface as itf


def _log(text: str) -> None:
    print(f"[monitor] {text}", file=sys.stderr, flush=True)


class ProcessFaults:
    """Carries out kill/stop faults on the nodes the script started (see module docstring)."""

    def __init__(self, faults: list[ProcessFault], nodes_dir: Path, logs_dir: Path | None):
        self.todo = sorted(faults, key=lambda f: f.start)
        self.dir = nodes_dir
        self.logs = logs_dir
        self.later: list[tuple[float, str, ProcessFault]] = []  # (wall time, action, fault)
        self.children: list[subprocess.Popen] = []
        self.done: list[dict] = []

    def _pid(self, node: str) -> int:
        return int((self.dir / f"{node}.pid").read_text().split()[0])

    def step(self, sim_t: float, resume: dict) -> None:
        now = time.monotonic()
        while self.todo and sim_t >= self.todo[0].start:
            f = self.todo.pop(0)
            pid = self._pid(f.node)
            sig = signal.SIGKILL if f.kind == "kill" else signal.SIGSTOP
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                _log(f"fault {f.text()}: {f.node} (pid {pid}) is not running")
                continue
            _log(f"fault {f.text()}: {sig.name} to {f.node} (pid {pid}) at t = {sim_t:.2f} s")
            self.done.append({"fault": f.text(), "sim_time": sim_t, "signal": sig.name})
            if f.kind == "stop":
                self.later.append((now + f.duration, "cont", f))
            elif f.duration > 0.0:
                self.later.append((now + f.duration, "restart", f))
        for item in [x for x in self.later if x[0] <= now]:
            self.later.remove(item)
            _, action, f = item
            if action == "cont":
                os.kill(self._pid(f.node), signal.SIGCONT)
                _log(f"fault {f.text()}: SIGCONT to {f.node} at t = {sim_t:.2f} s")
            else:
                self._restart(f, sim_t, resume)

    def _restart(self, f: ProcessFault, sim_t: float, resume: dict) -> None:
        argv = (self.dir / f"{f.node}.argv").read_bytes().split(b"\0")
        argv = [a.decode() for a in argv if a]
        if f.node == "controller_node" and resume.get("phase"):
            argv += ["-p", f"resume_phase:={resume['phase']}"]
            argv += ["-p", f"resume_cycle:={int(resume.get('cycle', 0))}"]
            argv += ["-p", f"resume_side:={float(resume.get('side', 1.0))}"]
        log = open(self.logs / f"{f.node}.log", "ab") if self.logs else subprocess.DEVNULL  # noqa: SIM115
        child = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT)
        self.children.append(child)
        (self.dir / f"{f.node}.pid").write_text(f"{child.pid}\n")
        _log(f"fault {f.text()}: restarted {f.node} (pid {child.pid}) at t = {sim_t:.2f} s")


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
        self.resume: dict = {}  # the controller's phase, cycle and side (for a restart)

    def follow_controller_state(self) -> None:
        self.create_subscription(JointState, itf.CONTROLLER_STATE, self._on_state, 10)

    def _on_state(self, msg: JointState) -> None:
        p = msg.position
        if len(p) == len(itf.CONTROLLER_NAMES):
            self.resume["side"] = p[6]
            self.resume["cycle"] = p[7]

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
        if msg.data != "safe":  # a restarted controller resumes the phase it was flying
            self.resume["phase"] = msg.data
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
    ap.add_argument("--process-faults", type=Path, help="kill/stop faults, one per line")
    ap.add_argument("--nodes-dir", type=Path, help="<node>.pid and <node>.argv of the nodes")
    ap.add_argument("--logs-dir", type=Path, help="where a restarted node appends its log")
    args = ap.parse_args(argv)
    faults = None
    if args.process_faults and args.process_faults.read_text().strip():
        if args.nodes_dir is None:
            ap.error("--process-faults needs --nodes-dir")
        lines = args.process_faults.read_text().split()
        parsed = [parse_fault(x) for x in lines]
        faults = ProcessFaults(parsed, args.nodes_dir, args.logs_dir)
    rclpy.init()
    node = Monitor(args.cycles)
    if faults is not None and any(f.node == "controller_node" for f in faults.todo):
        node.follow_controller_state()
    code = 0
    try:
        while rclpy.ok():
            rclpy.spin_once(node, timeout_sec=0.02 if faults else 0.1)
            now = time.monotonic()
            if faults is not None:
                faults.step(node.sim_t, node.resume)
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
