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

* 6 also when ``--connect`` is given and the graph does not connect in time,
* 7 (:data:`EXIT_LOST`, the launcher's side only) when the monitor's process ends without
  saying how the run ended.

``python -m kite_gu.graph.monitor [--cycles N] [--max-sim-time S] ...`` runs it as its own
process: inside a network namespace, where the launcher cannot see the graph, and for every
full_cycle run, with ``--events`` (:class:`MonitorProcess`): a launcher holds no DDS
participant of its own, whose teardown can deadlock in Fast DDS and cannot be cut short in a
call, where a process can be killed.

Process faults (``kill:``/``stop:`` of docs/faults.md, :class:`ProcessFaults`) act on the
:class:`~kite_gu.graph.processes.Graph` that started the nodes, in the launcher, when the
monitor's process says one is due: at the fault's sim time SIGKILL (then a restart after
the fault's wall delay, the controller with ``resume_phase``/``resume_cycle``/``resume_side``
from the last ``/controller/phase`` and ``/controller/state``) or SIGSTOP (then SIGCONT after
the delay). Each action is printed with the wall and sim time.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import selectors
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, replace

from kite_gu.core.faults import ProcessFault
from kite_gu.graph import topology
from kite_gu.graph.processes import Graph, python_command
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
        on_progress: Callable[[Progress], None] | None = None,
        say: Callable[[str], None] | None = None,
        namespace: str = "/",
        subscribe: bool = True,
        due: Sequence[float] = (),
        on_due: Callable[[float, dict], None] | None = None,
        on_resume: Callable[[dict], None] | None = None,
        controller_state: bool = False,
    ):
        """With ``subscribe=False`` the node is made but subscribes nothing until
        :meth:`subscribe`: a launcher makes it while the graph connects (its participant is
        discovered meanwhile) and subscribes once the graph is connected, since sim_node takes
        no step before this ``/clock`` subscription is there.

        The process faults are carried out by the launcher (the monitor in a process of its
        own: :class:`MonitorProcess`): ``on_due(sim_t, resume)`` once the sim time reaches
        each of ``due`` (the clock polled every 5 ms while one is ahead), ``on_resume`` with
        the controller's phase, cycle and side whenever they change (``/controller/state``
        subscribed with ``controller_state``: a controller restart resumes them)."""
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
        self.on_progress = on_progress
        self.say = say or (lambda text: print(text, file=sys.stderr, flush=True))
        self.progress = Progress(cycles=cycles)
        self.wall0 = time.monotonic()
        self.last_clock_wall: float | None = None
        self.sim_ended = ""
        self.done = False
        self.done_at = (0.0, 0.0)  # sim and wall time of "done"
        self.resume: dict = {}  # the controller's phase, cycle and side (for a restart)
        self.due = sorted(due)
        self.on_due = on_due
        self.on_resume = on_resume
        self.controller_state = controller_state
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
        n, ns = self.node, self.namespace
        # /clock is read by polling (_poll_clock), never dispatched by the executor
        self._polled_clock = PolledClock(n, itf.qualified(itf.CLOCK, ns))
        n.create_subscription(String, itf.qualified(itf.PHASE, ns), self._on_phase, itf.LATCHED_QOS)
        n.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, self._on_diag, 50)
        if self.controller_state:
            n.create_subscription(
                JointState, itf.qualified(itf.CONTROLLER_STATE, ns), self._on_state, 10
            )

    def _on_state(self, msg) -> None:
        p = msg.position
        if len(p) == len(itf.CONTROLLER_NAMES):
            self._set_resume(side=p[6], cycle=p[7])

    def _set_resume(self, **values) -> None:
        if all(self.resume.get(k) == v for k, v in values.items()):
            return
        self.resume.update(values)
        if self.on_resume is not None:
            self.on_resume(dict(self.resume))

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
            self._set_resume(phase=msg.data)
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
            self.executor.spin_once(timeout_sec=0.005 if self.due else 0.05)
            self._poll_clock()
            now = time.monotonic()
            if self.due and self.progress.sim_t >= self.due[0]:
                while self.due and self.progress.sim_t >= self.due[0]:
                    self.due.pop(0)
                if self.on_due is not None:
                    self.on_due(self.progress.sim_t, dict(self.resume))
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


# ----------------------------------------------------------- the monitor as a process
EXIT_LOST = 7
"""(:class:`MonitorProcess`) the monitor's process ended without saying how the run ended"""
TEARDOWN_TIMEOUT_S = 10.0
"""wall seconds the monitor's process has for its own DDS teardown once the launcher has
stopped the nodes, before it is killed: the backstop (it ends itself after
``kite_gu.ros.spin.TEARDOWN_TIMEOUT``, 3 s, with its stacks in its log). The Fast DDS deadlock
of docs/benchmarks.md (2026-12-25, twelfth session): a participant destroyed while a remote
one leaves can wait for ever."""


def emit(stream, **event) -> None:
    """One event of the monitor's process to its launcher: a JSON object on one line. The
    kinds (each event has one key of these, plus its data): ``say`` (a line for the user),
    ``connected``, ``not_connected`` (why), ``progress`` (:class:`Progress` as a mapping),
    ``resume`` (the controller's phase, cycle and side), ``due`` (the sim time a process fault
    came due, with ``resume``), ``end`` (the exit code of :meth:`Monitor.run`, with ``sim_t``
    and ``sim_rtf``)."""
    stream.write(json.dumps(event, allow_nan=True) + "\n")
    stream.flush()


class MonitorProcess:
    """The launcher's side of the monitor run as a process of its :class:`Graph`
    (``python -m kite_gu.graph.monitor --events``), so that the launcher itself holds no DDS
    participant: a participant's teardown can deadlock inside Fast DDS (seen once in five
    suite runs, two ground units ending at once in one domain), and a process can be killed
    where a call cannot be left. The process waits for the graph (``connect``: the nodes of
    :meth:`~kite_gu.graph.observe.Observer.wait_connected`), watches the run, and reports
    events (:func:`emit`); the process faults are carried out here, on the graph, when it says
    one is due. Once the launcher has stopped the nodes, :meth:`finish` lets it tear down,
    killing it after :data:`TEARDOWN_TIMEOUT_S`."""

    def __init__(
        self,
        g: Graph,
        *,
        cycles: int,
        connect: Sequence[str],
        connect_timeout: float,
        max_sim_time: float,
        namespace: str = "/",
        faults: ProcessFaults | None = None,
        env: Mapping[str, str] | None = None,
        on_progress: Callable[[Progress], None] | None = None,
        on_tick: Callable[[], None] | None = None,
        say: Callable[[str], None] | None = None,
        command: Sequence[str] = (),
        name: str = "monitor",
    ):
        argv = [*(command or python_command("kite_gu.graph.monitor")), "--events"]
        argv += ["--cycles", str(cycles), "--max-sim-time", repr(max_sim_time)]
        argv += ["--namespace", namespace, "--connect-timeout", repr(connect_timeout)]
        argv += ["--connect", *connect]
        if faults is not None:
            for f in faults.todo:
                argv += ["--due", repr(f.start)]
            if any(f.node == "controller_node" for f in faults.todo):
                argv.append("--controller-state")
        self.name, self.faults = name, faults
        self.on_progress, self.on_tick = on_progress, on_tick
        self.say = say or (lambda text: print(text, file=sys.stderr, flush=True))
        self.connect_timeout = connect_timeout
        self.proc = g.start(name, argv, base_env=env, pipes=True)
        self._buf = b""
        self._sel = selectors.DefaultSelector()
        self._sel.register(self.proc.popen.stdout, selectors.EVENT_READ)
        self.progress = Progress(cycles=cycles)
        self.resume: dict = {}
        self.connected: bool | None = None
        self.why = ""  # not connected: why
        self.code: int | None = None  # the monitor's exit code, once it said
        self.sim_rtf = float("nan")

    def _events(self, timeout: float) -> list[dict]:
        out = []
        for _key, _ev in self._sel.select(timeout):
            chunk = os.read(self.proc.popen.stdout.fileno(), 65536)
            if not chunk:
                self._sel.unregister(self.proc.popen.stdout)
                break
            self._buf += chunk
        while b"\n" in self._buf:
            line, self._buf = self._buf.split(b"\n", 1)
            if line.strip():
                out.append(json.loads(line))
        return out

    def _handle(self, ev: dict) -> None:
        if "say" in ev:
            self.say(ev["say"])
        elif "connected" in ev:
            self.connected = True
        elif "not_connected" in ev:
            self.connected, self.why = False, ev["not_connected"]
        elif "progress" in ev:
            self.progress = Progress(**ev["progress"])
            if self.on_progress is not None:
                self.on_progress(self.progress)
        elif "due" in ev:
            self.resume = ev["resume"]
            self.progress = replace(self.progress, sim_t=max(self.progress.sim_t, ev["due"]))
            if self.faults is not None:
                self.faults.step(ev["due"], self.resume)
        elif "resume" in ev:
            self.resume = ev["resume"]
        elif "end" in ev:
            self.code = int(ev["end"])
            self.progress = replace(self.progress, sim_t=ev["sim_t"])
            self.sim_rtf = ev["sim_rtf"]

    def _pump(self, timeout: float) -> None:
        for ev in self._events(timeout):
            self._handle(ev)
        if self.faults is not None:  # the restarts and SIGCONTs due after a wall delay
            self.faults.step(self.progress.sim_t, self.resume)

    def wait_connected(self) -> bool:
        """Until the process says whether the graph connected (its own time limit, then
        :data:`EXIT_NO_START`); False with :attr:`why` if not."""
        limit = self.connect_timeout + 30.0
        end = time.monotonic() + limit
        while self.connected is None and self.code is None:
            if not self.proc.running() and not self._sel.get_map():
                self.why = f"the monitor's process ended (exit {self.proc.returncode})"
                return False
            if time.monotonic() > end:
                self.why = f"the monitor's process said nothing within {limit:g} s"
                return False
            self._pump(0.05)
        if self.connected is None:  # it ended first
            self.why = self.why or "the monitor ended before the graph connected"
        return bool(self.connected)

    def run(self) -> int:
        """Until the process says how the run ended; that exit code (:meth:`Monitor.run`), or
        :data:`EXIT_LOST` when the process ends without saying."""
        while self.code is None:
            if not self._sel.get_map():
                rc = self.proc.popen.wait()
                self.say(f"[monitor] its process ended (exit {rc}) before the run did")
                return EXIT_LOST
            fast = self.faults is not None and bool(self.faults.todo or self.faults.later)
            self._pump(0.005 if fast else 0.05)
            if self.on_tick is not None:
                self.on_tick()
        return self.code

    def finish(self, timeout: float | None = None) -> int:
        """Let the process tear down (its stdin closed) and wait ``timeout`` s (default
        :data:`TEARDOWN_TIMEOUT_S`) for it; kill it if it is still there (said). Its exit
        code."""
        timeout = TEARDOWN_TIMEOUT_S if timeout is None else timeout
        p = self.proc.popen
        with contextlib.suppress(BrokenPipeError, OSError):
            p.stdin.close()
        try:
            rc = p.wait(timeout)
        except subprocess.TimeoutExpired:
            self.say(
                f"[monitor] its DDS teardown did not end within {timeout:g} s after the nodes "
                f"stopped (a Fast DDS deadlock: docs/benchmarks.md); killed (pid {p.pid})"
            )
            p.kill()
            rc = p.wait()
        self._sel.close()
        with contextlib.suppress(OSError):
            p.stdout.close()
        return rc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="monitor", description=__doc__.split("\n")[0])
    ap.add_argument("--cycles", type=int, default=0)
    ap.add_argument("--max-sim-time", type=float, default=1e9)
    ap.add_argument("--stall-timeout", type=float, default=30.0)
    ap.add_argument("--startup-timeout", type=float, default=60.0)
    ap.add_argument("--namespace", default="/", help="the ground unit's namespace (default /)")
    ap.add_argument(
        "--connect",
        nargs="+",
        default=[],
        metavar="NODE",
        choices=sorted(topology.PUBLISHES),
        help="first wait until the graph of these nodes is connected "
        "(kite_gu.graph.observe); the monitor subscribes only then",
    )
    ap.add_argument("--connect-timeout", type=float, default=60.0)
    ap.add_argument(
        "--due",
        type=float,
        action="append",
        default=[],
        metavar="T",
        help="(with --events) the sim time of a process fault the launcher carries out",
    )
    ap.add_argument(
        "--controller-state",
        action="store_true",
        help="follow /controller/state (the cycle and side a restarted controller resumes)",
    )
    ap.add_argument(
        "--events",
        action="store_true",
        help="report to a launcher in JSON lines on stdout (MonitorProcess); after the end, "
        "tear down only once stdin is closed",
    )
    args = ap.parse_args(argv)
    try:
        namespace = itf.check_namespace(args.namespace)
    except ValueError as exc:
        ap.error(str(exc))
    from kite_gu.graph.processes import Interrupted, interrupt_on_signals

    out = sys.stdout
    events = {}
    if args.events:
        events = {
            "say": lambda text: emit(out, say=text),
            "on_progress": lambda pr: emit(out, progress=asdict(pr)),
            "on_due": lambda t, resume: emit(out, due=t, resume=resume),
            "on_resume": lambda resume: emit(out, resume=resume),
        }
    try:
        with interrupt_on_signals(), contextlib.ExitStack() as stack:
            mon = stack.enter_context(
                Monitor(
                    args.cycles,
                    namespace=namespace,
                    subscribe=not args.connect,
                    due=args.due,
                    controller_state=args.controller_state,
                    **events,
                )
            )
            code = None
            if args.connect:
                from kite_gu.graph.observe import NotConnected, Observer

                # closed with the monitor, at the end: a participant destroyed while others
                # come and go is what can deadlock
                obs = stack.enter_context(Observer("monitor_observer"))
                try:
                    obs.wait_connected(args.connect, args.connect_timeout, namespace=namespace)
                except NotConnected as exc:
                    code = EXIT_NO_START
                    if args.events:
                        emit(out, not_connected=str(exc))
                    else:
                        print(f"[monitor] {exc}", file=sys.stderr, flush=True)
                else:
                    if args.events:
                        emit(out, connected=True)
            if code is None:
                code = mon.run(args.max_sim_time, args.stall_timeout, args.startup_timeout)
            if args.events:
                pr = mon.progress
                emit(out, end=code, sim_t=pr.sim_t, sim_rtf=pr.sim_real_time_factor)
                sys.stdin.buffer.read()  # the launcher's word (EOF): the nodes are stopped
                # a teardown past kite_gu.ros.spin's limit writes every thread's stack to the
                # log and ends the process (faulthandler's own thread needs no GIL); the
                # launcher kills it after TEARDOWN_TIMEOUT_S in any case
                import faulthandler

                from kite_gu.ros.spin import TEARDOWN_TIMEOUT

                faulthandler.dump_traceback_later(TEARDOWN_TIMEOUT, exit=True, file=sys.stderr)
            return code
    except Interrupted as exc:
        return exc.exit_code


if __name__ == "__main__":
    sys.exit(main())
