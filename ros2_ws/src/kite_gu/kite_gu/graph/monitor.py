"""Watch a running graph: progress lines, the end of the run, the process faults.

:class:`Monitor` subscribes ``/controller/phase``, ``/clock``, ``/diagnostics`` (and
``/controller/state`` when a controller restart needs its cycle and side) in its own rclpy
context and prints one line per phase change (sim time, cycle, real-time factor) to stderr.
It watches, it does not take part: ``/clock`` (100 messages per sim second) is not handled
message by message but read when needed (best effort, depth 1: the newest value, every 50 ms
wall, every 5 ms while a process fault is due, and at each phase change), and the monitor's
node runs on the wall clock, so the run is not slowed by its observer. A ground unit in a
namespace is watched there (``namespace``: its topics, its ``/clock``, its sim_node's status).
:meth:`Monitor.run` returns

* 0 when the phase ``done`` is published (all cycles flown), :data:`DONE_TAIL_S` of sim time
  later,
* 3 when ``max_sim_time`` of sim time passes first,
* 4 when ``sim_node`` reports that the simulation ended (crash, ...),
* 5 when no ``/clock`` arrives for ``stall_timeout`` wall seconds (the graph is stuck),
* 6 when the graph does not start (no ``/clock``) within ``startup_timeout``.

Process faults (``kill:``/``stop:`` of docs/faults.md) act on the :class:`~kite_gu.graph.
processes.Graph` that started the nodes: at the fault's sim time SIGKILL (then a restart after
the fault's wall delay, the controller with ``resume_phase``/``resume_cycle``/``resume_side``
from the last ``/controller/phase`` and ``/controller/state``) or SIGSTOP (then SIGCONT after
the delay). Each action is printed with the wall and sim time.

``python -m kite_gu.graph.monitor [--cycles N] [--max-sim-time S] ...`` runs it as its own
process (inside a network namespace, where the launcher cannot see the graph).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

from kite_gu.core.faults import ProcessFault
from kite_gu.graph.processes import Graph
from kite_gu.ros import interface as itf

EXIT_DONE, EXIT_SIM_TIME, EXIT_SIM_ENDED, EXIT_STALLED, EXIT_NO_START = 0, 3, 4, 5, 6

DONE_TAIL_S = 1.0
"""sim seconds the run goes on after ``done`` before the monitor ends it: the last cycle's
closing samples (the truth, the controller's state in ``done``) reach the recorder first"""
DONE_TAIL_WALL_S = 5.0
"""... unless the sim stops stepping: the wall seconds the tail may take at most"""


def _log(text: str) -> None:
    print(f"[monitor] {text}", file=sys.stderr, flush=True)


@dataclass
class Progress:
    """What the monitor knows of the run (passed to ``on_progress``)."""

    sim_t: float = 0.0
    phase: str = ""
    cycle: int = 0
    """completed cycles"""
    cycles: int = 0
    missed: str = "0"
    real_time_factor: float = 0.0
    """sim time over the wall time since the monitor began to watch (start-up included)"""
    sim_real_time_factor: float = float("nan")
    """sim_node's own figure in its last ``/diagnostics``: sim seconds per wall second since
    its first step (NaN before one came)"""


class ProcessFaults:
    """Carries out kill/stop faults on the processes of a :class:`Graph`."""

    def __init__(self, faults: list[ProcessFault], graph: Graph):
        self.todo = sorted(faults, key=lambda f: f.start)
        self.graph = graph
        self.later: list[tuple[float, str, ProcessFault]] = []  # (wall time, action, fault)
        self.done: list[dict] = []

    def step(self, sim_t: float, resume: dict) -> None:
        now = time.monotonic()
        while self.todo and sim_t >= self.todo[0].start:
            f = self.todo.pop(0)
            proc = self.graph[f.node]
            if not proc.running():
                _log(f"fault {f.text()}: {f.node} (pid {proc.pid}) is not running")
                continue
            if f.kind == "kill":
                pid, sig = self.graph.kill(f.node), "SIGKILL"
            else:
                pid, sig = self.graph.suspend(f.node), "SIGSTOP"
            _log(f"fault {f.text()}: {sig} to {f.node} (pid {pid}) at t = {sim_t:.2f} s")
            self.done.append({"fault": f.text(), "sim_time": sim_t, "signal": sig})
            if f.kind == "stop":
                self.later.append((now + f.duration, "cont", f))
            elif f.duration > 0.0:
                self.later.append((now + f.duration, "restart", f))
        for item in [x for x in self.later if x[0] <= now]:
            self.later.remove(item)
            _, action, f = item
            if action == "cont":
                self.graph.resume(f.node)
                _log(f"fault {f.text()}: SIGCONT to {f.node} at t = {sim_t:.2f} s")
            else:
                extra: list[str] = []
                if f.node == "controller_node" and resume.get("phase"):
                    extra = [
                        "-p",
                        f"resume_phase:={resume['phase']}",
                        "-p",
                        f"resume_cycle:={int(resume.get('cycle', 0))}",
                        "-p",
                        f"resume_side:={float(resume.get('side', 1.0))}",
                    ]
                p = self.graph.restart(f.node, extra)
                _log(f"fault {f.text()}: restarted {f.node} (pid {p.pid}) at t = {sim_t:.2f} s")


class Monitor:
    """The watching node and its loop (see the module docstring)."""

    def __init__(
        self,
        cycles: int = 0,
        *,
        faults: ProcessFaults | None = None,
        on_progress: Callable[[Progress], None] | None = None,
        on_tick: Callable[[], None] | None = None,
        say: Callable[[str], None] | None = None,
        namespace: str = "/",
        subscribe: bool = True,
    ):
        """With ``subscribe=False`` the node is made but subscribes nothing until
        :meth:`subscribe`: a launcher makes it while the graph connects (its participant is
        discovered meanwhile) and subscribes once the graph is connected, since sim_node takes
        no step before this ``/clock`` subscription is there."""
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("monitor", context=self.context)
        self.namespace = namespace
        self._polled_clock = None
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.faults = faults
        self.on_progress = on_progress
        self.on_tick = on_tick
        self.say = say or (lambda text: print(text, file=sys.stderr, flush=True))
        self.progress = Progress(cycles=cycles)
        self.wall0 = time.monotonic()
        self.last_clock_wall: float | None = None
        self.sim_ended = ""
        self.done = False
        self.done_at = (0.0, 0.0)  # sim and wall time of "done"
        self.resume: dict = {}  # the controller's phase, cycle and side (for a restart)
        self.sim_status = itf.status_name("sim_node", namespace)
        if subscribe:
            self.subscribe()

    def subscribe(self) -> None:
        """The monitor's subscriptions (once; see ``subscribe`` of the constructor)."""
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        from kite_gu.ros.polled import PolledClock

        if self._polled_clock is not None:
            return
        n, ns, faults = self.node, self.namespace, self.faults
        # /clock is read by polling (_poll_clock), never dispatched by the executor
        self._polled_clock = PolledClock(n, itf.qualified(itf.CLOCK, ns))
        n.create_subscription(String, itf.qualified(itf.PHASE, ns), self._on_phase, itf.LATCHED_QOS)
        n.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, self._on_diag, 50)
        if faults is not None and any(f.node == "controller_node" for f in faults.todo):
            n.create_subscription(
                JointState, itf.qualified(itf.CONTROLLER_STATE, ns), self._on_state, 10
            )

    def _on_state(self, msg) -> None:
        p = msg.position
        if len(p) == len(itf.CONTROLLER_NAMES):
            self.resume["side"] = p[6]
            self.resume["cycle"] = p[7]

    def _poll_clock(self) -> None:
        """The newest ``/clock`` received, if one came since the last poll."""
        if not self._polled_clock.poll():
            return
        self.progress.sim_t = self._polled_clock.last_ns * 1e-9
        self.last_clock_wall = time.monotonic()

    def _on_diag(self, msg) -> None:
        for st in msg.status:
            if st.name != self.sim_status:
                continue
            values = {kv.key: kv.value for kv in st.values}
            self.progress.missed = values.get("missed_deadlines", self.progress.missed)
            try:
                self.progress.sim_real_time_factor = float(values["real_time_factor"])
            except (KeyError, ValueError):
                pass
            ended = values.get("ended", "")
            if ended and ended not in ("", "none", "running", "duration"):
                self.sim_ended = ended

    def _on_phase(self, msg) -> None:
        self._poll_clock()
        pr = self.progress
        if msg.data == "traction" and pr.phase in ("retraction",):
            pr.cycle += 1
        pr.phase = msg.data
        if msg.data != "safe":  # a restarted controller resumes the phase it was flying
            self.resume["phase"] = msg.data
        wall = time.monotonic() - self.wall0
        pr.real_time_factor = pr.sim_t / wall if wall > 0 else 0.0
        total = f"/{pr.cycles}" if pr.cycles else ""
        self.say(
            f"[monitor] t = {pr.sim_t:7.2f} s  cycle {pr.cycle + 1}{total}  phase "
            f"{msg.data:<10}  {pr.real_time_factor:5.1f}x real time  missed deadlines "
            f"{pr.missed}"
        )
        if self.on_progress is not None:
            self.on_progress(pr)
        if msg.data == "done" and not self.done:
            self.done = True
            self.done_at = (pr.sim_t, time.monotonic())

    def run(
        self,
        max_sim_time: float = 1e9,
        stall_timeout: float = 30.0,
        startup_timeout: float = 60.0,
    ) -> int:
        """Spin until the run ends; the exit code of the module docstring."""
        self.subscribe()
        self.wall0 = time.monotonic()
        while True:
            due = self.faults is not None and bool(self.faults.todo or self.faults.later)
            self.executor.spin_once(timeout_sec=0.005 if due else 0.05)
            self._poll_clock()
            now = time.monotonic()
            if self.faults is not None:
                self.faults.step(self.progress.sim_t, self.resume)
            if self.on_tick is not None:
                self.on_tick()
            if self.done:
                sim0, wall0 = self.done_at
                if self.progress.sim_t >= sim0 + DONE_TAIL_S or now > wall0 + DONE_TAIL_WALL_S:
                    return EXIT_DONE
                continue
            if self.sim_ended:
                self.say(f"[monitor] the simulation ended: {self.sim_ended}")
                return EXIT_SIM_ENDED
            if self.progress.sim_t >= max_sim_time:
                self.say(f"[monitor] sim-time limit {max_sim_time} s reached")
                return EXIT_SIM_TIME
            if self.last_clock_wall is None:
                if now - self.wall0 > startup_timeout:
                    self.say("[monitor] no /clock: the graph did not start")
                    return EXIT_NO_START
            elif now - self.last_clock_wall > stall_timeout:
                self.say(f"[monitor] /clock stalled at t = {self.progress.sim_t:.2f} s")
                return EXIT_STALLED

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.executor.shutdown()
        if self._polled_clock is not None:
            self._polled_clock.destroy()
        self.node.destroy_node()
        self.context.try_shutdown()

    def __enter__(self) -> Monitor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="monitor", description=__doc__.split("\n")[0])
    ap.add_argument("--cycles", type=int, default=0)
    ap.add_argument("--max-sim-time", type=float, default=1e9)
    ap.add_argument("--stall-timeout", type=float, default=30.0)
    ap.add_argument("--startup-timeout", type=float, default=60.0)
    ap.add_argument("--namespace", default="/", help="the ground unit's namespace (default /)")
    args = ap.parse_args(argv)
    try:
        namespace = itf.check_namespace(args.namespace)
    except ValueError as exc:
        ap.error(str(exc))
    from kite_gu.graph.processes import Interrupted, interrupt_on_signals

    try:
        with interrupt_on_signals(), Monitor(args.cycles, namespace=namespace) as mon:
            return mon.run(args.max_sim_time, args.stall_timeout, args.startup_timeout)
    except Interrupted as exc:
        return exc.exit_code


if __name__ == "__main__":
    sys.exit(main())
