"""The node graph split over two network namespaces ("hosts") joined by a veth pair, and the
link between them cut for a while during the flight.

    python -m kite_gu.graph.netns_split [--out DIR] [--cycles N] [--cut-at SIM_S]
        [--cut-duration S] [--cut-side gu|ctl] [--max-sim-time S] [--net A.B.C]
        [--fastdds-profile FILE] [--capture] [--set KEY=VALUE ...]
                                                    (what scripts/netns_split.sh runs)

Namespace gu: sim_node, recorder_node, the monitor and a probe; namespace ctl:
estimator_node, controller_node, reeling_node and a probe. Discovery:
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST plus ROS_STATIC_PEERS = the other namespace's
address (no multicast), a fresh ROS_DOMAIN_ID. Flies in lockstep; when sim time reaches
--cut-at (default 20 s) the veth is set down in namespace --cut-side (default ctl) for
--cut-duration wall seconds (default 2), then up again. The run goes on until the monitor
ends (--cycles done, or --max-sim-time). --fastdds-profile FILE is given to every process
as FASTRTPS_DEFAULT_PROFILES_FILE (scripts/fastdds_cross_host.xml: writer heartbeat every
0.1 s instead of 3 s, so samples lost in the cut are repaired at once; docs/deployment.md).
Leaves DIR/bag/, DIR/metrics.json, DIR/report.json (figures: discovery, missed deadlines,
safe phase, recovery), DIR/params.yaml, DIR/logs/ (and DIR/logs/veth.pcap with --capture,
which needs tcpdump).

Needs root and `ip netns`. The namespaces and the veth pair are deleted on exit, whatever
happens (also on SIGINT/SIGTERM). Exit 0 when the run finished and commands and samples
flowed again after the cut, 1 when not, 2 on bad options, 4 when network namespaces cannot
be made here, 130 when interrupted.

The steps, in order: the two namespaces and the veth pair, each link waited for until it has
its carrier; in gu the capture (--capture), the gu probe and the recorder, then in ctl a
fresh probe that must see the recorder across the link (once more after 30 s without it,
the evidence kept in logs/discovery_failure.txt and logs/first_attempt/); the control nodes in
ctl; :mod:`kite_gu.graph.observe` in gu until the graph and the probes are connected on both
sides; sim_node and :mod:`kite_gu.graph.monitor` in gu; the cut at the sim time the gu probe
reports; every process stopped at once, the recorder last (:meth:`Graph.stop`); the bag's
metrics, the probes' report (:mod:`kite_gu.graph.netns_probe`) and the checks on it.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from kite_gu.apps import run_params
from kite_gu.core.errors import ConfigError
from kite_gu.graph import netns_probe, rundir, topology
from kite_gu.graph.processes import (
    Graph,
    Interrupted,
    interrupt_on_signals,
    isolated_env,
    join,
    node_command,
    python_command,
    signals_deferred,
)
from kite_gu.ros import interface as itf

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_NO_NETNS, EXIT_INTERRUPTED = 0, 1, 2, 4, 130
PROG = "netns_split"
SIDES = ("gu", "ctl")
CONTROL_NODES = ("estimator_node", "controller_node", "reeling_node")
LAST = ("recorder_node",)
"""stopped after everything else: it must hear all the others said"""
LINK_TIMEOUT_S = 10.0
PROBE_START_TIMEOUT_S = 30.0
DISCOVERY_TIMEOUT_S = (30.0, 60.0)
"""the ctl probe must see the recorder within this (first attempt, second attempt)"""
CONNECT_TIMEOUT_S = 90.0

PROBES = {
    "probe_gu": {
        "side": "gu",
        "watch": (itf.STEERING_CMD, itf.MAIN_DRUM_CMD, itf.ESTIMATE),
        "expect": ("controller_node", "estimator_node", "reeling_node"),
    },
    "probe_ctl": {
        "side": "ctl",
        "watch": (itf.CLOCK, itf.LINE_ANGLES, itf.DRUMS),
        "expect": ("recorder_node", "sim_node"),
    },
}
"""the listening probes: their namespace, watched topics and the nodes they wait to see"""

FLOW_CHECKED = (
    ("gu_side", itf.STEERING_CMD),
    ("gu_side", itf.MAIN_DRUM_CMD),
    ("ctl_side", itf.CLOCK),
)
"""the streams that must stop during the cut and come back after it"""


def say(text: str) -> None:
    print(f"[netns] {text}", file=sys.stderr, flush=True)


class Exit(Exception):
    """Ends the run with ``code`` (its message was printed already); cleanup still runs."""

    def __init__(self, code: int):
        super().__init__(code)
        self.code = code


def no_netns(text: str) -> Exit:
    print(f"{PROG}: {text}", file=sys.stderr, flush=True)
    return Exit(EXIT_NO_NETNS)


# ------------------------------------------------------------------------------ options
_SECONDS = re.compile(r"[0-9]+([.][0-9]+)?")
_NET = re.compile(r"[0-9]{1,3}\.[0-9]{1,3}\.[0-9]{1,3}")


def _seconds(text: str) -> float:
    if not _SECONDS.fullmatch(text):
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}")
    return float(text)


def _positive_int(text: str) -> int:
    if not re.fullmatch(r"[1-9][0-9]*", text):
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return int(text)


def _net(text: str) -> str:
    if not _NET.fullmatch(text):
        raise argparse.ArgumentTypeError(f"expected A.B.C, got {text!r}")
    return text


def _file(text: str) -> Path:
    if not Path(text).is_file():
        raise argparse.ArgumentTypeError(f"no such file {text!r}")
    return Path(text).resolve()


def parser() -> argparse.ArgumentParser:
    paragraphs = __doc__.split("\n\n")
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="\n\n".join([paragraphs[0], *paragraphs[2:-1]]),  # not the synopsis, steps
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--out",
        metavar="DIR",
        help="output directory (default: a new out/netns_split/YYYY_MM_DD-HH_MM_SS)",
    )
    ap.add_argument("--cycles", type=_positive_int, default=1, metavar="N", help="default 1")
    ap.add_argument("--cut-at", type=_seconds, default=20.0, metavar="SIM_S", help="default 20")
    ap.add_argument("--cut-duration", type=_seconds, default=2.0, metavar="S", help="default 2")
    ap.add_argument("--cut-side", choices=SIDES, default="ctl", help="default ctl")
    ap.add_argument("--max-sim-time", type=_seconds, metavar="S", help="default: none")
    ap.add_argument("--net", type=_net, default="10.77.0", metavar="A.B.C", help="default 10.77.0")
    ap.add_argument("--fastdds-profile", type=_file, metavar="FILE", help="a Fast DDS XML")
    ap.add_argument("--capture", action="store_true", help="tcpdump the veth (logs/veth.pcap)")
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="a parameter override"
    )
    ap.add_argument("--default-out", default="out/netns_split", help=argparse.SUPPRESS)
    return ap


# --------------------------------------------------------------------------- namespaces
def _ip(*args: str, capture: bool = False) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["ip", *args], stdin=subprocess.DEVNULL, capture_output=capture, text=True, check=False
    )


@dataclass
class Net:
    """The two namespaces ``kgu<tag>``/``kctl<tag>`` joined by the veth ``kvg<tag>``/
    ``kvc<tag>``, addresses ``<net>.1`` (gu) and ``<net>.2`` (ctl). A context manager: on
    leaving it whatever is left in the namespaces is killed and they and the veth deleted."""

    tag: int
    net: str = "10.77.0"

    def __post_init__(self):
        self.ns = {"gu": f"kgu{self.tag}", "ctl": f"kctl{self.tag}"}
        self.dev = {"gu": f"kvg{self.tag}", "ctl": f"kvc{self.tag}"}
        self.addr = {"gu": f"{self.net}.1", "ctl": f"{self.net}.2"}

    def prefix(self, side: str) -> list[str]:
        """Run a command in ``side``'s namespace, the other side as its static peer."""
        peer = self.addr["ctl" if side == "gu" else "gu"]
        return ["ip", "netns", "exec", self.ns[side], "env", f"ROS_STATIC_PEERS={peer}"]

    def create(self) -> None:
        for side in SIDES:
            if _ip("netns", "add", self.ns[side]).returncode != 0:
                raise no_netns("cannot create a network namespace")
        gu, ctl = self.ns["gu"], self.ns["ctl"]
        steps = [
            ("link", "add", self.dev["gu"], "netns", gu, "type", "veth")
            + ("peer", "name", self.dev["ctl"], "netns", ctl),
            *(
                ("-n", self.ns[s], "addr", "add", f"{self.addr[s]}/24", "dev", self.dev[s])
                for s in SIDES
            ),
            *(("-n", self.ns[s], "link", "set", "lo", "up") for s in SIDES),
            *(("-n", self.ns[s], "link", "set", self.dev[s], "up") for s in SIDES),
        ]
        for step in steps:
            rc = _ip(*step).returncode
            if rc != 0:
                raise no_netns(f"'ip {' '.join(step)}' failed (exit {rc})")
        # Fast DDS takes a participant's interfaces when it is created: one created while its
        # link has no carrier yet never talks over that link (docs/deployment.md). The kernel
        # reports the carrier (LOWER_UP) and the operational state (state UP) a moment after
        # `link set up`: wait for both.
        for side in SIDES:
            self.wait_link(side)

    def wait_link(self, side: str, timeout: float = LINK_TIMEOUT_S) -> None:
        ns, dev = self.ns[side], self.dev[side]
        end = time.monotonic() + timeout
        while not re.search(
            r"LOWER_UP.* state UP ", _ip("-n", ns, "-o", "link", "show", dev, capture=True).stdout
        ):
            if time.monotonic() >= end:
                raise no_netns(f"{dev} in {ns} did not come up")
            time.sleep(0.05)

    def set_link(self, side: str, state: str) -> None:
        """``ip link set DEV up`` or ``down`` in ``side``'s namespace."""
        ns, dev = self.ns[side], self.dev[side]
        if _ip("-n", ns, "link", "set", dev, state).returncode != 0:
            say(f"cannot set {dev} in {ns} {state}")
            raise Exit(EXIT_FAILED)

    def exists(self, side: str) -> bool:
        listed = _ip("netns", "list", capture=True).stdout.splitlines()
        return any(line.split()[:1] == [self.ns[side]] for line in listed)

    def in_ns(self, side: str, argv: Sequence[str], out) -> int:
        """Run ``argv`` in ``side``'s namespace in the foreground, output to ``out``."""
        return subprocess.run(
            [*self.prefix(side), *argv],
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            check=False,
        ).returncode

    def delete(self) -> None:
        with signals_deferred():  # a teardown must not be cut short
            for side in SIDES:
                ns = self.ns[side]
                if not self.exists(side):
                    continue
                # only this run's processes can be in its namespaces; none should be left
                for pid in _ip("netns", "pids", ns, capture=True).stdout.split():
                    say(f"process {pid} still in {ns}; killing it")
                    with contextlib.suppress(OSError, ValueError):
                        os.kill(int(pid), signal.SIGKILL)
                if _ip("netns", "delete", ns, capture=True).returncode != 0:
                    say(f"could not delete namespace {ns}")
            # the veth pair goes with its namespaces; make sure no end was left in this one
            for dev in self.dev.values():
                if _ip("link", "show", dev, capture=True).returncode == 0:
                    _ip("link", "delete", dev, capture=True)

    def __enter__(self) -> Net:
        return self

    def __exit__(self, *exc) -> None:
        self.delete()


# ------------------------------------------------------------------------------ the run
@dataclass
class Flight:
    """What the run in the namespaces left for the report."""

    monitor: int
    wall: float
    """wall seconds from the monitor's start to its end"""
    cut_down: float
    cut_up: float
    cut_sim: str
    """the sim time [s] at the cut, as the gu probe wrote it"""


def fail(out: Path, text: str) -> Exit:
    say(f"{text}; see {out / 'logs'}/")
    return Exit(EXIT_FAILED)


def wait_event(path: Path, pattern: str, timeout: float) -> bool:
    """Until a probe has written ``pattern`` to its event file; False after ``timeout``."""
    end = time.monotonic() + timeout
    while True:
        with contextlib.suppress(OSError):
            if pattern in path.read_text():
                return True
        if time.monotonic() >= end:
            return False
        time.sleep(0.05)


class Run:
    """One run's processes in the namespaces (``g``) and its directory."""

    def __init__(self, g: Graph, net: Net, out: Path, args: argparse.Namespace):
        self.g, self.net, self.out, self.args = g, net, out, args
        self.logs = out / "logs"
        self.stopped = False

    def stop(self, names: Sequence[str] | None = None) -> None:
        """Every process (or ``names``) at once, then the recorder (once per run: the end of
        the flight or, on any other path, the cleanup)."""
        if not self.stopped:
            self.stopped = True
            self.g.stop(names, last=LAST)

    def launch(self, side: str, name: str, argv: Sequence[str]) -> None:
        """Start ``argv`` as ``name`` in ``side``'s namespace; a name started before (the
        second bring-up) starts again with the same command line."""
        if name in self.g:
            if self.g[name].argv != list(argv):
                raise ValueError(f"{name} started again with another command line")
            self.g.restart(name)
        else:
            self.g.start(name, argv, prefix=self.net.prefix(side))

    def node(self, side: str, name: str, *ros_args: str) -> None:
        config = f"config:={self.out / 'params.yaml'}"
        self.launch(side, name, [*node_command(name), "--ros-args", "-p", config, *ros_args])

    def probe(self, name: str) -> None:
        spec = PROBES[name]
        argv = [*python_command("kite_gu.graph.netns_probe"), "probe", "--name", name]
        argv += ["--out", str(self.logs / f"{name}.jsonl")]
        if spec["side"] == "gu":
            argv += ["--status", str(self.logs / "sim_time")]
        for t in spec["watch"]:
            argv += ["--watch", t]
        for n in spec["expect"]:
            argv += ["--expect-node", n]
        self.launch(spec["side"], name, argv)

    def bring_up(self, timeout: float) -> bool:
        """The capture, the gu probe, the recorder, then a fresh participant in ctl: whether
        it saw the recorder across the link within ``timeout``."""
        if self.args.capture:
            pcap = str(self.logs / "veth.pcap")
            dev = self.net.dev["gu"]
            self.launch(
                "gu", "tcpdump", ["tcpdump", "-i", dev, "-n", "-s", "128", "-w", pcap, "udp"]
            )
        self.probe("probe_gu")
        self.node("gu", "recorder_node", "-p", f"output:={self.out / 'bag'}")
        if not wait_event(self.logs / "probe_gu.jsonl", '"created"', PROBE_START_TIMEOUT_S):
            raise fail(self.out, "the gu probe did not start")
        # discovery across the link: the ctl probe finds the recorder in gu
        self.probe("probe_ctl")
        return wait_event(self.logs / "probe_ctl.jsonl", '"node": "recorder_node"', timeout)

    def keep_discovery_failure(self) -> None:
        """The sockets and link counters of both namespaces, then the first attempt's logs
        aside and its processes stopped."""
        with open(self.logs / "discovery_failure.txt", "w") as fh:
            for side in SIDES:
                ns = self.net.ns[side]
                fh.write(f"== {ns}\n")
                fh.flush()
                for argv in (["ip", "-n", ns, "-s", "link"], ["ip", "-n", ns, "addr"]):
                    subprocess.run(argv, stdout=fh, stderr=subprocess.STDOUT, check=False)
                self.net.in_ns(side, ["ss", "-uapn"], fh)
        first = DISCOVERY_TIMEOUT_S[0]
        evidence = "logs/discovery_failure.txt"
        say(f"no discovery across the link in {first:g} s ({evidence}); starting again")
        self.g.stop(last=LAST)
        aside = self.logs / "first_attempt"
        aside.mkdir(exist_ok=True)
        for f in [*self.logs.glob("*.jsonl"), *self.logs.glob("*.log")]:
            os.replace(f, aside / f.name)
        shutil.rmtree(self.out / "bag", ignore_errors=True)
        (self.logs / "veth.pcap").unlink(missing_ok=True)

    def observe_args(self) -> list[str]:
        """``kite_gu.graph.observe`` for the recorder and the control nodes, plus the probes'
        subscriptions of the topics these nodes publish."""
        nodes = ["recorder_node", *CONTROL_NODES]
        published = {t for n in nodes for t in topology.PUBLISHES[n]}
        subs = collections.Counter(
            t
            for spec in PROBES.values()
            for t in netns_probe.subscriptions(spec["watch"])
            if t in published
        )
        argv = [*python_command("kite_gu.graph.observe"), *nodes]
        for t, n in sorted(subs.items()):
            argv += ["--topic", f"{t}=0/{n}"]
        return [*argv, "--timeout", f"{CONNECT_TIMEOUT_S:g}"]

    def fly(self) -> Flight:
        a, g, logs = self.args, self.g, self.logs
        if not self.bring_up(DISCOVERY_TIMEOUT_S[0]):
            # Seen once in fifteen runs: no discovery across the link for a minute, cause
            # unknown (docs/deployment.md). Keep the evidence, then start these processes once
            # more.
            self.keep_discovery_failure()
            if not self.bring_up(DISCOVERY_TIMEOUT_S[1]):
                raise fail(self.out, "the ctl namespace does not see the recorder across the link")
        for n in CONTROL_NODES:
            self.node("ctl", n, *topology.LOCKSTEP_ARGS[n])
        # the recorder (gu) must have subscribed to every topic of the ctl nodes, and the
        # probes to theirs, before the sim starts (both sides of discovery, seen from gu)
        self.launch("gu", "observe", self.observe_args())
        if g.wait("observe") != 0:
            raise fail(self.out, "the nodes did not come up across the link")
        # the monitor before sim_node, which waits for every /clock subscription (the
        # monitor's, the probes', the recorder's and the controller's across the link), so
        # none of them misses the first steps (topology.sim_startup_args, as full_cycle)
        mon = [*python_command("kite_gu.graph.monitor"), "--cycles", str(a.cycles)]
        mon += ["--startup-timeout", f"{CONNECT_TIMEOUT_S:g}"]
        if a.max_sim_time is not None:
            mon += ["--max-sim-time", repr(a.max_sim_time)]
        self.launch("gu", "monitor", mon)
        started = ["recorder_node", *CONTROL_NODES]
        self.node("gu", "sim_node", *topology.sim_startup_args(started, 1 + len(PROBES)))
        t0 = time.time()

        # --- the cut
        say(
            f"flying; the link goes down in {a.cut_side} at sim t = {a.cut_at:g} s for "
            f"{a.cut_duration:g} s"
        )
        status = logs / "sim_time"
        while True:
            if not g["monitor"].running():
                raise fail(self.out, f"the run ended before sim t = {a.cut_at:g} s")
            try:
                t_text = status.read_text().strip()
                t = float(t_text)
            except (OSError, ValueError):
                t_text, t = "nan", math.nan
            if not math.isnan(t) and t >= a.cut_at:
                break
            time.sleep(0.02)
        t_down = time.time()
        self.net.set_link(a.cut_side, "down")
        time.sleep(a.cut_duration)
        self.net.set_link(a.cut_side, "up")
        t_up = time.time()
        cut = {
            "down": t_down,
            "up": t_up,
            "sim": t,
            "side": a.cut_side,
            "domain": int(os.environ["ROS_DOMAIN_ID"]),
            "fastdds_profile": os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", ""),
        }
        (logs / "cut.json").write_text(json.dumps(cut) + "\n")
        say(f"link down at sim t = {t_text} s, up again after {t_up - t_down:.2f} s")

        code = g.wait("monitor")
        t1 = time.time()
        for side in SIDES:
            with open(logs / f"udp_ports_{side}.txt", "w") as fh:
                self.net.in_ns(side, ["ss", "-ulpn"], fh)
        # the monitor is done (its code is judged below): the others at once, the recorder last
        self.stop([n for n in g.procs if n != "monitor"])
        with contextlib.suppress(OSError):
            for line in (logs / "monitor.log").read_text().splitlines():
                print(f"  {line}", file=sys.stderr)
        started = {n: p.started for n, p in g.procs.items() if n != "observe"}
        (logs / "started.json").write_text(json.dumps(started) + "\n")
        return Flight(code, t1 - t0, t_down, t_up, t_text)


def check_flow(report: Path) -> bool:
    """The streams of :data:`FLOW_CHECKED` stopped during the cut and came back after it."""
    try:
        rep = json.loads(report.read_text())
        flow = rep["flow"]
    except (OSError, ValueError, KeyError) as exc:
        say(f"cannot read the flow of {report}: {exc}")
        return False
    missing = [t for side, t in FLOW_CHECKED if t not in flow[side]]
    bad = [
        t
        for side, t in FLOW_CHECKED
        if t in flow[side] and flow[side][t].get("resumed_after_up") is None
    ]
    if missing:
        say(f"no gap over the cut on {missing}: the cut did not stop them")
    if bad:
        say(f"{bad} did not come back after the cut")
    return not (bad or missing)


def report(out: Path, flight: Flight, cycles: int) -> tuple[int, int]:
    """bag_metrics and the probes' report; their exit codes."""
    logs = out / "logs"
    with open(logs / "bag_metrics.log", "w") as fh:
        metrics = subprocess.run(
            [*python_command("kite_gu.apps.bag_metrics"), str(out / "bag")]
            + ["--out", str(out / "metrics.json"), "--cycles", str(cycles)]
            + ["--wall-time", repr(flight.wall)],
            stdout=fh,
            stderr=subprocess.STDOUT,
            check=False,
        ).returncode
    rep = subprocess.run(
        [*python_command("kite_gu.graph.netns_probe"), "report"]
        + ["--gu", str(logs / "probe_gu.jsonl"), "--ctl", str(logs / "probe_ctl.jsonl")]
        + ["--cut-down", repr(flight.cut_down), "--cut-up", repr(flight.cut_up)]
        + ["--cut-sim", flight.cut_sim, "--metrics", str(out / "metrics.json")]
        + ["--started", str(logs / "started.json"), "--out", str(out / "report.json")],
        check=False,
    ).returncode
    with contextlib.suppress(OSError):
        sys.stderr.write((logs / "bag_metrics.log").read_text())
    return metrics, rep


def run(args: argparse.Namespace, out: Path) -> int:
    """Set up, fly, tear down, report: the exit code."""
    net = Net(os.getpid(), args.net)
    try:
        # the processes share the launcher's scheduling group (as the bash script's jobs did):
        # in sessions of their own the graph flies faster than the probes can listen
        with net, Graph(out / "logs", env=os.environ, say=say, new_session=False) as g:
            r = Run(g, net, out, args)
            try:
                net.create()
                dom = os.environ["ROS_DOMAIN_ID"]
                say(
                    f"namespaces {net.ns['gu']} ({net.addr['gu']}: sim, recorder) and "
                    f"{net.ns['ctl']} ({net.addr['ctl']}: estimator, controller, reeling), "
                    f"domain {dom}, discovery LOCALHOST + static peer"
                )
                flight = r.fly()
            finally:
                r.stop()  # on every path the recorder last (Graph.close has nothing left)
    except Exit as exc:
        return exc.code
    metrics, rep = report(out, flight, args.cycles)
    say(f"bag {out / 'bag'}, report {out / 'report.json'}, logs {out / 'logs'}/")

    ok = True
    mon = flight.monitor
    if mon != 0 and not (mon == 3 and args.max_sim_time is not None):
        say(f"the run did not finish (monitor exit {mon})")
        ok = False
    if rep != 0:
        say("no report")
        ok = False
    if not check_flow(out / "report.json"):
        ok = False
    if args.max_sim_time is None and metrics != 0:
        say(f"bag metrics: not every cycle complete within the safety bounds (exit {metrics})")
        ok = False
    return EXIT_OK if ok else EXIT_FAILED


def environment(profile: Path | None) -> None:
    """Discovery on this machine plus the static peer, a fresh domain, the profile: set in
    this process's environment, which every process of the run inherits."""
    join(isolated_env())
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    if profile is not None:
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    if os.geteuid() != 0:
        print(f"{PROG}: network namespaces need root", file=sys.stderr)
        return EXIT_NO_NETNS
    try:
        listed = _ip("netns", "list", capture=True).returncode == 0
    except OSError:
        listed = False
    if not listed:
        print(f"{PROG}: 'ip netns' is not available", file=sys.stderr)
        return EXIT_NO_NETNS
    if args.capture and shutil.which("tcpdump") is None:
        ap.error("--capture needs tcpdump")
    try:
        out = rundir.output_dir(args.out, args.default_out, "bag")
    except ConfigError as exc:
        ap.error(str(exc))
    (out / "logs").mkdir(parents=True, exist_ok=True)
    out = out.resolve()
    for f in [*(out / "logs").glob("*.jsonl"), out / "report.json", out / "metrics.json"]:
        f.unlink(missing_ok=True)

    sets = ["--set", f"control.supervisor.cycles={args.cycles}"]
    for s in args.set:
        sets += ["--set", s]
    if run_params.main(["--out", str(out / "params.yaml"), *sets]) != 0:
        return EXIT_USAGE
    environment(args.fastdds_profile)
    try:
        with interrupt_on_signals():
            return run(args, out)
    except Interrupted as exc:
        say(f"interrupted ({exc}); every process stopped, the namespaces deleted")
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
