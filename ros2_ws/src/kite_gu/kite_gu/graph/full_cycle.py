"""Fly full power cycles through the ROS 2 node graph and record everything to a bag.

    python -m kite_gu.graph.full_cycle [SCENARIO OPTIONS] [--realtime] [--compression none|zstd]
        [--compose] [--no-record] [--rt-priority N] [--max-sim-time S] [--out DIR]
                                                           (what scripts/full_cycle.sh runs)

The steps, in order: options (:func:`parser`, :func:`resolve`), the run's directory with
``params.yaml``; the recorder, then the estimator, controller and reeling nodes (or one
container of the three) and sim_node, all starting together; wait until the graph is
connected (:mod:`kite_gu.graph.topology`, both sides of discovery and the writers' matches); the
:class:`~kite_gu.graph.monitor.Monitor` until the cycles are done, in a process of its own
(:class:`~kite_gu.graph.monitor.MonitorProcess`; the launcher carries out the process faults on
the processes); every node stopped at once, then the recorder, then the monitor's process; the
bag's metrics. The launcher itself holds no DDS participant.
sim_node takes its first step only once its subscribers, the command publishers and every
``/clock`` subscription are there, the monitor's among them (:func:`sim_node_args`): not
before the graph is connected. :func:`run` is the same job for Python callers (the paper
reproduction, the soak run, the tests), with a progress callback instead of parsing output.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from kite_gu import scenario
from kite_gu.core.errors import ConfigError
from kite_gu.core.params import SystemParams, load_params, replace_path, to_mapping
from kite_gu.core.schedule import write_schedule
from kite_gu.graph import rundir, topology
from kite_gu.graph.monitor import MonitorProcess, ProcessFaults, Progress
from kite_gu.graph.processes import (
    AUTO,
    TRANSPORTS,
    UDP,
    Graph,
    Interrupted,
    interrupt_on_signals,
    isolated_env,
    launcher_env,
    python_command,
    resolve_transport,
)
from kite_gu.ros import interface as itf

CONNECT_TIMEOUT_S = 60.0
CONTROL_NODES = ("estimator_node", "controller_node", "reeling_node")
STOP_SETTLE_S = 0.2
"""wall seconds sim_node is stopped before the other nodes, so the samples of its last steps
are answered (and recorded) before the nodes answering them stop; far below their input
watchdogs (0.5-1 s). In real time (it was 50 ms there) the 2-4 steps by which a SCHED_FIFO
sim_node outlived the others when all were stopped at once; in lockstep the one step the run
ended at: stopped at once with the others, the last step's steering command of a 12 s run was
once missing from its bag (the graph tests beside a busy loop; answers take 1-16 ms on this
machine under load, and the launcher's own DDS teardown, which came before the stop until
2026-12-25, had given them that time by accident: docs/benchmarks.md)"""


# ------------------------------------------------------------------------------ options
DESCRIPTION = """\
Fly full power cycles through the ROS 2 node graph, each node its own process, and record
everything to a bag. No launch system: kite_gu.graph starts, watches and stops the processes.
"""
EPILOG = """\
--fault injects a fault (repeatable; syntax and designed reactions in docs/faults.md), e.g.
dropout:line_angles@60+5, gust@60+5=0.5, stuck:steering@70+3, kill:controller_node@60.

Leaves DIR/bag/ (rosbag2, MCAP), DIR/metrics.json, DIR/params.yaml, DIR/process_faults.txt,
DIR/logs/*.log. Exit code 0 only if every cycle completed within the safety bounds, 1 if not,
2 on a bad option. Discovery is restricted to localhost and a fresh ROS_DOMAIN_ID is used, so
parallel runs never see each other. The scenario options and their parameters are those of
scripts/run.sh (kite_gu.scenario).
"""


def _positive_seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text!r}") from None
    if not (v > 0.0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text!r}")
    return v


def parser() -> argparse.ArgumentParser:
    """The parser of every option of ``scripts/full_cycle.sh``."""
    ap = argparse.ArgumentParser(
        prog="full_cycle.sh",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        allow_abbrev=False,  # exact option names, as the script's own parser had
    )
    # the script's: where --out goes by default (the repo's out/full_cycle)
    ap.add_argument("--default-out", default="out/full_cycle", help=argparse.SUPPRESS)
    scenario.add_arguments(
        ap,
        out_help="output directory (default: a new out/full_cycle/YYYY_MM_DD-HH_MM_SS of the repo)",
    )
    g = ap.add_argument_group("node graph")
    g.add_argument(
        "--realtime",
        action="store_true",
        help="sim_node in real time (sim.mode = realtime) instead of lockstep",
    )
    g.add_argument(
        "--compression",
        choices=("none", "zstd"),
        default="none",
        help="bag compression (default none)",
    )
    g.add_argument(
        "--compose",
        action="store_true",
        help="estimator, controller and reeling in one process (a component container)",
    )
    g.add_argument(
        "--no-record",
        action="store_true",
        help="fly without the recorder: no bag and no metrics, the monitor's lines only (a "
        "benchmark of the control graph alone, a smoke run)",
    )
    g.add_argument(
        "--viz",
        action="store_true",
        help="also run viz_node: the live 3D view as visualization_msgs/MarkerArray on "
        f"{itf.VIZ_MARKERS} (frame gu), recorded with the rest",
    )
    g.add_argument(
        "--foxglove",
        action="store_true",
        help="also serve the graph live to the Foxglove app: viz_node (as --viz) and "
        "foxglove_bridge on ws://127.0.0.1:PORT (layout: config/foxglove_layout.json); "
        "with --realtime the view runs at the wing's own pace",
    )
    g.add_argument(
        "--foxglove-port",
        type=int,
        default=8765,
        metavar="PORT",
        help="the bridge's port (default 8765; 0: any free port, printed in its log)",
    )
    g.add_argument(
        "--namespace",
        default="/",
        metavar="NS",
        help="fly the ground unit under the ROS namespace NS (e.g. /gu2: /gu2/gu/line_angles, "
        "..., its /clock remapped to NS/clock), so another unit can share the domain "
        "(default /); the recorder keeps to NS and the global topics",
    )
    g.add_argument(
        "--rt-priority",
        type=int,
        metavar="N",
        help="run the control path (sim_node, estimator, controller, reeling, or their "
        "container) under the real-time policy SCHED_FIFO at priority N (1-"
        f"{topology.RT_PRIORITY_MAX}, with chrt), in lockstep the recorder at N+1: lower "
        "control latency in real time, a faster lockstep run; needs CAP_SYS_NICE or an "
        "RLIMIT_RTPRIO of N+1 (ulimit -r); default: normal scheduling",
    )
    g.add_argument(
        "--transport",
        choices=TRANSPORTS,
        default=AUTO,
        help="the nodes' DDS transport: shm, the rmw's for discovery on this machine (shared "
        "memory, UDPv4); udp, UDPv4 on 127.0.0.1 only (config/fastdds_loopback_udp.xml); "
        "auto (default): udp when a node is killed (a kill: fault), whose shared memory can "
        "leave a peer deaf for good (docs/faults.md), else shm",
    )
    g.add_argument(
        "--max-sim-time",
        type=_positive_seconds,
        metavar="S",
        help="stop the run after S seconds of sim time",
    )
    return ap


def resolve(args: argparse.Namespace) -> tuple[scenario.Scenario, Path]:
    """The validated scenario (``--realtime`` applied) and the output directory (not made).

    Raises
    ------
    ConfigError
        a bad value or combination, naming the option
    """
    sc = scenario.from_args(args)
    params: SystemParams = sc.params
    if args.realtime:
        params = load_params(to_mapping(replace_path(params, "sim.mode", "realtime")))
    if params.control.supervisor.cycles < 1:
        raise ConfigError(
            "control.supervisor.cycles = 0 (fly on forever) cannot be run by full_cycle.sh, "
            "which ends when the cycles are done: give --cycles N (N >= 1)"
        )
    try:
        args.namespace = itf.check_namespace(args.namespace)
    except ValueError as exc:
        raise ConfigError(f"--namespace: {exc}") from None
    if not 0 <= args.foxglove_port <= 65535:
        raise ConfigError(f"--foxglove-port: expected a TCP port 0-65535, got {args.foxglove_port}")
    if args.rt_priority is not None and (why := topology.check_realtime(args.rt_priority)):
        raise ConfigError(f"--rt-priority: {why}")
    if args.compose and sc.process_faults:
        raise ConfigError(
            f"--compose: process faults ({sc.process_faults[0].text()}) need the nodes as "
            "separate processes"
        )
    try:
        isolated_env(transport=transport_of(args.transport, sc))
    except ValueError as exc:
        raise ConfigError(f"--transport: {exc}") from None
    out = rundir.output_dir(args.out, args.default_out, "bag")
    return scenario.Scenario(params, sc.process_faults, sc.schedule), out


def transport_of(choice: str, sc: scenario.Scenario) -> str:
    """The nodes' transport (``shm`` or ``udp``) of a run of ``sc`` for the option's
    ``choice``: ``auto`` takes ``udp`` when a process fault kills a node."""
    return resolve_transport(choice, any(f.kind == "kill" for f in sc.process_faults))


SCHEDULE_FILE = "schedule.yaml"
"""a run's settings schedule, in its output directory (``--schedule``)"""


def write_run(sc: scenario.Scenario, out: Path) -> Path:
    """Make ``out/logs``; write ``out/params.yaml``, ``out/process_faults.txt`` and, with a
    settings schedule, ``out/schedule.yaml``. Returns ``out`` as an absolute path."""
    (out / "logs").mkdir(parents=True, exist_ok=True)
    out = out.resolve()
    (out / "process_faults.txt").write_text("".join(f.text() + "\n" for f in sc.process_faults))
    (out / "params.yaml").write_text(scenario.params_yaml(sc.params, "scripts/full_cycle.sh"))
    if sc.schedule is not None:
        write_schedule(sc.schedule, out / SCHEDULE_FILE, "the settings schedule flown")
    return out


# ------------------------------------------------------------------------------ the run
def _say(text: str) -> None:
    print(f"full_cycle: {text}", file=sys.stderr, flush=True)


@dataclass
class Options:
    """What a run needs beyond its scenario (the graph options of :func:`parser`)."""

    compression: str = "none"
    compose: bool = False
    max_sim_time: float | None = None
    connect_timeout: float = CONNECT_TIMEOUT_S
    record: bool = True
    viz: bool = False
    """also run viz_node (the live view's markers)"""
    foxglove_port: int | None = None
    """also run foxglove_bridge on this port (and viz_node)"""
    namespace: str = "/"
    """the ground unit's ROS namespace (checked: :func:`kite_gu.ros.interface.check_namespace`)"""
    rt_priority: int | None = None
    """SCHED_FIFO priority of the control path (checked: :func:`topology.check_realtime`;
    :func:`topology.realtime_prefix`); ``None``: normal scheduling"""
    transport: str = AUTO
    """the node processes' DDS transport, one of :data:`kite_gu.graph.processes.TRANSPORTS`
    (``auto``: :func:`kite_gu.graph.processes.resolve_transport` with the run's faults)"""
    monitor_command: tuple[str, ...] = ()
    """the monitor process's command (default ``python -m kite_gu.graph.monitor``): a test
    puts a wrapper here"""

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> Options:
        """The graph options of :func:`parser`'s ``args`` (after :func:`resolve`): the one
        mapping of those options, for full_cycle.sh and the scripts that take its options."""
        return cls(
            args.compression,
            args.compose,
            args.max_sim_time,
            record=not args.no_record,
            viz=args.viz,
            foxglove_port=args.foxglove_port if args.foxglove else None,
            namespace=args.namespace,
            rt_priority=args.rt_priority,
            transport=args.transport,
        )

    def control_prefix(self) -> list[str]:
        """The command prefix of sim_node and the control nodes (or their container)."""
        rt = self.rt_priority
        return [] if rt is None else list(topology.realtime_prefix(rt))

    def recorder_prefix(self, realtime: bool) -> list[str]:
        """The recorder's: in real time :data:`topology.BACKGROUND_PREFIX`; in lockstep under
        ``rt_priority`` one priority above the control path (at or below it, it lost
        messages: docs/benchmarks.md), else none."""
        if realtime:
            return list(topology.BACKGROUND_PREFIX)
        rt = self.rt_priority
        return [] if rt is None else list(topology.realtime_prefix(rt + 1))


@dataclass
class Result:
    """How a run ended."""

    out: Path
    monitor: int
    """the monitor's exit code (0: the cycles are done; see kite_gu.graph.monitor)"""
    metrics: int | None
    """bag_metrics' exit code (None: not run: the graph did not come up, or no recorder)"""
    wall: float
    """wall seconds from the sim's start to the end of the cycles"""
    exit_codes: dict
    """``{name: exit code}`` of the stopped processes"""
    recorded: bool = True
    """False: flown without the recorder (``--no-record``)"""

    @property
    def code(self) -> int:
        """The script's exit code: 0 only if every cycle completed within the safety bounds."""
        if self.monitor != 0:
            return 1
        if not self.recorded:
            return 0  # --no-record: the monitor's word is all there is
        return 1 if self.metrics is None else self.metrics


def start_nodes(
    g: Graph, out: Path, opts: Options, realtime: bool = False, schedule: bool = False
) -> list[str]:
    """The recorder and the control nodes (or their container); the names started. In real
    time the nodes off the control path run under :data:`topology.BACKGROUND_PREFIX`; with
    ``opts.rt_priority`` the control nodes run under :func:`topology.realtime_prefix`, and in
    lockstep the recorder one priority above them; with ``schedule`` the controller reads
    ``out/schedule.yaml``."""
    config = f"config:={out / 'params.yaml'}"
    sched = ["-p", f"schedule:={out / SCHEDULE_FILE}"] if schedule else []
    bg = list(topology.BACKGROUND_PREFIX) if realtime else []
    rt = opts.control_prefix()
    if opts.record:
        rec = ["-p", f"output:={out / 'bag'}", "-p", f"compression:={opts.compression}"]
        g.start_node("recorder_node", ["-p", config, *rec], prefix=opts.recorder_prefix(realtime))
    if opts.compose:
        g.start(
            "container",
            [*python_command("kite_gu.apps.container"), "--nodes", ",".join(topology.CONTAINED)]
            + ["--ros-args", *g.node_args, "-p", config, *topology.CONTAINER_ARGS, *sched],
            prefix=rt,
        )
    else:
        for n in CONTROL_NODES:
            own = sched if n == "controller_node" else []
            g.start_node(n, ["-p", config, *topology.LOCKSTEP_ARGS[n], *own], prefix=rt)
    started = ["recorder_node", *CONTROL_NODES] if opts.record else list(CONTROL_NODES)
    if opts.viz or opts.foxglove_port is not None:
        g.start_node("viz_node", prefix=bg)
        started.append("viz_node")
    if opts.foxglove_port is not None:
        g.start_node("foxglove_bridge", ["-p", f"port:={opts.foxglove_port}"], prefix=bg)
        started.append("foxglove_bridge")
    return started


def sim_node_args(out: Path, started: list[str]) -> list[str]:
    """sim_node's arguments after the other nodes ``started``. It waits for the command
    publishers and for the subscribers of its streams (estimator, reeling, recorder) before
    the first step, so nothing is lost at the start (without the recorder: nothing to wait for
    beyond its inputs' subscribers), and for every ``/clock`` subscription: the monitor's
    (made before sim_node's first step, so a process fault at t is carried out at t even in
    a run of a few wall seconds; and made only once the graph is connected, so sim_node,
    started with the other nodes, cannot step before) and the started nodes'
    (:func:`topology.clock_subscribers`: the recorder's too, which it makes only once sim_node
    is up; counting two of three let a short run start before the monitor had discovered it:
    in a suite run the kill planned at t = 10 s came at 13 s, docs/interfaces.md):
    :func:`topology.sim_startup_args`."""
    return ["-p", f"config:={out / 'params.yaml'}", *topology.sim_startup_args(started, 1)]


def run(
    sc: scenario.Scenario,
    out: Path,
    opts: Options,
    on_progress: Callable[[Progress], None] | None = None,
    on_tick: Callable[[Graph], None] | None = None,
    env: dict | None = None,
    say: Callable[[str], None] | None = None,
) -> Result:
    """Fly the scenario through the graph into ``out`` (made by :func:`write_run`).

    ``on_progress`` gets the monitor's progress at each phase change, ``on_tick`` the
    :class:`Graph` about every 0.1 s (e.g. to sample the processes' memory); ``say`` takes
    the launcher's and the monitor's lines (default: stderr). Raises ``ConfigError`` when
    ``opts.rt_priority`` cannot be had here (:func:`topology.check_realtime`) or the
    environment's own Fast DDS profile conflicts with the transport
    (:func:`kite_gu.graph.processes.transport_env`).
    """
    own = say  # the caller's for every line; else only the launcher's lines get a prefix
    say = say or _say
    if opts.rt_priority is not None and (why := topology.check_realtime(opts.rt_priority)):
        raise ConfigError(f"rt_priority: {why}")  # before any process starts
    p = sc.params
    cycles = p.control.supervisor.cycles
    transport = transport_of(opts.transport, sc)
    try:
        env = isolated_env(env=env, transport=transport)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    if transport == UDP:
        why = " (a node is killed: docs/faults.md)" if opts.transport == AUTO else ""
        say(f"the nodes' transport: {transport}{why}")
    if sc.schedule is not None:
        # the reel-in tables of the schedule's points (seconds each when not cached): solved
        # here, so the controller reads them from the disk cache at its start
        from kite_gu.core import control as ctl
        from kite_gu.core.ground_view import ground_view

        t0 = time.perf_counter()
        ctl.schedule_points(ground_view(p), sc.schedule)
        n = len(sc.schedule.wind_speed)
        say(f"the settings schedule's {n} points ready ({time.perf_counter() - t0:.1f} s)")
    node_args = itf.namespace_args(opts.namespace)
    with Graph(out / "logs", env=env, say=say, node_args=node_args) as g:
        nodes = start_nodes(
            g, out, opts, realtime=p.sim.mode == "realtime", schedule=sc.schedule is not None
        )
        # sim_node with them: its start-up (the plant's kernels) overlaps theirs; it takes no
        # step before the monitor's /clock subscription, made once the graph is connected
        # (sim_node_args), and the monitor's node is made now, so its participant is
        # discovered meanwhile
        g.start_node("sim_node", sim_node_args(out, nodes), prefix=opts.control_prefix())
        t0 = time.monotonic()
        faults = ProcessFaults(list(sc.process_faults), g) if sc.process_faults else None
        # the monitor in a process of its own, started now so that its participant is
        # discovered meanwhile: this process holds no DDS participant, whose teardown could
        # deadlock here (MonitorProcess). It waits for the graph with sim_node among the nodes:
        # started already, sim_node makes the control nodes' lockstep inputs appear
        # (topology.LOCKSTEP_INPUTS), and a writer's match count is only sure when every
        # subscription it may have matched is wanted. Without sim_node the estimate writer's
        # 2 of 2 (recorder, viewer) was once the recorder and the controller: the viewer
        # matched 1.47 s into the run, its first 14 marker arrays never drawn (the graph tests
        # beside a busy loop, 2026-12-25)
        mon = MonitorProcess(
            g,
            cycles=cycles,
            connect=[*nodes, "sim_node"],
            connect_timeout=opts.connect_timeout,
            max_sim_time=opts.max_sim_time or 1e9,
            namespace=opts.namespace,
            faults=faults,
            env=launcher_env(env),
            on_progress=on_progress,
            on_tick=(lambda: on_tick(g)) if on_tick else None,
            say=own,
            command=opts.monitor_command,
        )
        if not mon.wait_connected():
            g.close()
            say(f"the nodes did not come up ({mon.why}); see {out / 'logs'}/")
            return Result(out, 6, None, 0.0, g.exited())
        if opts.foxglove_port is not None:
            say(
                f"Foxglove: connect to ws://127.0.0.1:{opts.foxglove_port} (the bridge's "
                "log names the port when 0 was asked), layout share/kite_gu/config/"
                "foxglove_layout.json"
            )
        code = mon.run()
        sim_t = mon.progress.sim_t
        sim_rtf = mon.sim_rtf
        wall = time.monotonic() - t0
        # sim_node a moment before the other nodes (the samples of its last steps are still
        # to be answered: they are, in the bag), then those all at once, then the recorder
        # (started first), which hears all; the monitor's process last, its teardown bounded
        # (MonitorProcess.finish)
        codes = g.stop(
            [n for n in g.procs if n != mon.name],
            last=["recorder_node"] if opts.record else [],
            source=["sim_node"],
            settle=STOP_SETTLE_S,
        )
        mon.finish()
    if not opts.record:
        say(
            f"{sim_t:.1f} s of sim time in {wall:.1f} s wall, "
            f"{sim_t / wall if wall > 0 else 0.0:.1f}x real time, not recorded (--no-record); "
            f"sim_node's own figure from its first step: {sim_rtf:.2f}x real time"
        )
        return Result(out, code, None, wall, codes, recorded=False)
    metrics = subprocess.run(
        [
            *python_command("kite_gu.apps.bag_metrics"),
            str(out / "bag"),
            "--out",
            str(out / "metrics.json"),
            "--cycles",
            str(cycles),
            "--wall-time",
            repr(wall),
        ],
        check=False,
    ).returncode
    return Result(out, code, metrics, wall, codes)


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    try:
        sc, out = resolve(args)
    except ConfigError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    out = write_run(sc, out)
    opts = Options.from_args(args)
    try:
        with interrupt_on_signals():
            res = run(sc, out, opts)
    except Interrupted as exc:
        _say(f"interrupted ({exc}); every node stopped")
        return exc.exit_code
    if res.recorded:
        _say(f"bag {out / 'bag'}, metrics {out / 'metrics.json'}, logs {out / 'logs'}/")
    else:
        _say(f"logs {out / 'logs'}/")
    if res.monitor != 0:
        _say(f"the run did not finish its cycles (monitor exit {res.monitor}); see {out}/logs/")
    return res.code


if __name__ == "__main__":
    sys.exit(main())
