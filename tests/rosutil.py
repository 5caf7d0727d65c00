"""The one harness for tests that start node processes: isolation, the processes, waiting.

- :func:`new_domain`: a ``ROS_DOMAIN_ID`` no other test of this pytest process had (a node of
  an earlier test that is still shutting down never meets a later one);
- :func:`isolated_env` / :func:`isolation`: the environment of a run, the one definition of
  :func:`kite_gu.graph.processes.isolated_env` (discovery on this machine, the domain), as a
  dict for child processes or applied to this process for its own participants (the
  ``ros_env`` fixtures of ``tests/conftest.py`` use it);
- :class:`NodeProcess`: a node executable as a child process on the launcher's
  :class:`~kite_gu.graph.processes.Graph` (log file, stopped by its PID only);
- :func:`spin_until`: spin a test node until a condition holds;
- :class:`Recording`: a stand-in Graph for ``full_cycle.start_nodes`` that starts nothing and
  notes each process's command prefix.

Waiting on discovery: a test that needs a node's first messages waits until its own node
sees the node's publishers (:func:`wait_discovered`) and the node under test waits for its
subscribers (the sim's start-up check, the replay's ``wait_for_subscribers``): both sides,
never a sleep.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import json
import os
import re
import signal
import struct
import subprocess
import tempfile
from collections.abc import Callable, Collection, Iterator, Sequence
from pathlib import Path

import rclpy
from rclpy.node import Node

from kite_gu.graph import processes as gp

DOMAINS = 100
"""ids 1..100 (Fast DDS on this machine: ports for up to 232, ROS recommends <= 101)"""

_next = itertools.count()
_RUN = os.environ.get("PYTEST_XDIST_TESTRUNUID")
"""set in the workers of one ``pytest -n N`` run (pytest-xdist), the same in all of them"""
if _RUN:
    _WORKERS = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    _WORKER = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw"))
    _BASE = int(_RUN[:8], 16)
else:
    _WORKERS, _WORKER, _BASE = 1, 0, os.getpid() * 37


def new_domain() -> int:
    """A domain id not handed out before in this pytest process (parallel pytest processes
    start at different offsets); after :data:`DOMAINS` ids it raises, rather than reuse one.

    The workers of one ``pytest -n N`` run share the ids out: worker ``i`` takes every N-th
    one from offset ``i``, so no two workers ever hand out the same id. A worker that has
    used its share (100 // N) starts again at its oldest id: its processes of that many
    allocations ago are long stopped, and a module holds its domains only while its own tests
    run (which modules a worker gets depends on the distribution, so a fixed share could run
    out)."""
    k = next(_next)
    share = DOMAINS // _WORKERS
    if _WORKERS == 1 and k >= share:
        raise RuntimeError(f"more than {DOMAINS} domains in one pytest process")
    return 1 + (_BASE + _WORKER + (k % share) * _WORKERS) % DOMAINS


def isolated_env(domain: int, transport: str = gp.SHM) -> dict[str, str]:
    """The environment of a child process of a run on ``domain`` (``transport``: one of
    :data:`kite_gu.graph.processes.TRANSPORTS` but ``auto``)."""
    return gp.isolated_env(domain, transport=transport)


@contextlib.contextmanager
def isolation(domain: int | None = None) -> Iterator[dict[str, str]]:
    """This process in a fresh (or the given) domain for the block; the environment of its
    children as the value; the old variables restored afterwards."""
    env = isolated_env(new_domain() if domain is None else domain)
    old = {k: os.environ.get(k) for k in gp.ISOLATION}
    gp.join(env)
    try:
        yield env
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def exe(name: str) -> str:
    """Installed console script of the kite_gu package (what ``ros2 run kite_gu name`` runs)."""
    return gp.node_command(name)[-1]


class NodeProcess:
    """A node executable (``ros_args`` after ``--ros-args``) as a child process.

    Output goes to ``log`` (default: a file in a new temporary directory); the process is
    stopped by its PID only, and on leaving a ``with`` block at the latest.
    """

    def __init__(
        self,
        name: str,
        ros_args: list[str],
        env: dict[str, str],
        log: Path | None = None,
        args: list[str] | None = None,
    ):
        self.name = name
        if log is None:
            log = Path(tempfile.mkdtemp(prefix=f"{name}_")) / f"{name}.log"
        self.log = Path(log)
        self.graph = gp.Graph(self.log.parent, env=env)
        argv = [*gp.node_command(name), *(args or []), "--ros-args", *ros_args]
        self.proc = self.graph.start(name, argv, log=self.log.stem).popen

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.poll() is None

    def poll(self) -> int | None:
        return self.proc.poll()

    @property
    def returncode(self) -> int | None:
        return self.proc.returncode

    def wait(self, timeout: float) -> int:
        return self.proc.wait(timeout=timeout)

    def stop(self, sig: int = signal.SIGINT, timeout: float = 20.0, strict: bool = False) -> int:
        """``sig`` (default SIGINT, as Ctrl-C) and the exit code; SIGKILL after ``timeout``
        (with ``strict``, then :class:`AssertionError`: the node ignored the signal)."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                if strict:
                    raise AssertionError(
                        f"{self.name} ignored signal {sig} for {timeout} s"
                    ) from None
        return self.proc.returncode

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def output(self) -> str:
        return self.log.read_text(errors="replace") if self.log.exists() else ""

    def __enter__(self) -> NodeProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.kill()


def wait_discovered(
    node: Node,
    publishers: dict[str, int] | None = None,
    subscribers: dict[str, int] | None = None,
    timeout: float = 30.0,
) -> None:
    """Spin ``node`` until it sees at least the given numbers of publishers and subscribers
    per topic (its participant has matched them); :class:`AssertionError` naming what is
    missing after ``timeout``."""

    def missing() -> dict[str, str]:
        out = {}
        for t, n in (publishers or {}).items():
            if node.count_publishers(t) < n:
                out[t] = f"publishers {node.count_publishers(t)}/{n}"
        for t, n in (subscribers or {}).items():
            if node.count_subscribers(t) < n:
                out[t] = f"subscribers {node.count_subscribers(t)}/{n}"
        return out

    if not spin_until(node, lambda: not missing(), timeout):
        raise AssertionError(f"not discovered within {timeout} s: {missing()}")


def spin_until(node: Node, cond: Callable[[], bool], timeout: float) -> bool:
    """Spin ``node`` until ``cond()`` holds or ``timeout`` [s] of wall time passes."""
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
        if cond():
            return True
    return cond()


# ------------------------------------------------------------------- the Foxglove protocol
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
"""the protocol's WebSocket subprotocol: the SDK's server speaks ``foxglove.sdk.v1`` (the
Foxglove WebSocket protocol under its current name)"""
MESSAGE_DATA = 0x01  # server binary opcode: subscription id u32, log time u64, payload


def bridge_port(output: Callable[[], str], timeout: float = 30.0) -> int:
    """The port foxglove_bridge serves on, from its log (``output()``: the text so far)."""
    import re
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = re.search(r"ws://127\.0\.0\.1:(\d+)", output())
        if m:
            return int(m.group(1))
        time.sleep(0.1)
    raise AssertionError(f"the bridge did not say its port:\n{output()}")


async def foxglove_collect(
    port: int, topics: Sequence[str], advertised: Collection[str] = (), timeout: float = 30.0
):
    """A client of the Foxglove WebSocket protocol on 127.0.0.1:``port``, over one connection:
    subscribe to each of ``topics`` once it is advertised, and wait until each has sent a
    message and each of ``advertised`` is advertised too (the bridge polls the graph, so a
    topic appears once the bridge has discovered its publisher). Returns (the serverInfo
    message, every advertised channel by id, ``{topic: (its channel, the CDR payload of its
    first message)}``). One connection waits for all of it at once: a short run may be over
    before a second connection would be made."""
    import websockets

    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS) as ws:
        assert ws.subprotocol in SUBPROTOCOLS
        channels: dict[int, dict] = {}
        subscribed: dict[int, dict] = {}  # subscription id -> channel
        first: dict[str, tuple[dict, bytes]] = {}
        info = None

        def complete() -> bool:
            seen = {c["topic"] for c in channels.values()}
            return len(first) == len(set(topics)) and set(advertised) <= seen

        async def subscribe(ch: dict) -> None:
            sub_id = len(subscribed) + 1
            subscribed[sub_id] = ch
            sub = {"id": sub_id, "channelId": ch["id"]}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [sub]}))

        async with asyncio.timeout(timeout):
            while not complete():
                try:
                    frame = await ws.recv()
                except websockets.ConnectionClosed as exc:
                    seen = sorted({c["topic"] for c in channels.values()})
                    raise AssertionError(
                        f"the bridge closed the connection ({exc}) with messages of "
                        f"{sorted(first)} of {sorted(topics)}, advertised {seen}"
                    ) from exc
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg["op"] == "serverInfo":
                        info = msg
                    elif msg["op"] == "advertise":
                        channels.update({c["id"]: c for c in msg["channels"]})
                        taken = {c["topic"] for c in subscribed.values()}
                        for c in msg["channels"]:
                            if c["topic"] in topics and c["topic"] not in taken:
                                taken.add(c["topic"])
                                await subscribe(c)
                    elif msg["op"] == "status" and (
                        m := re.fullmatch(r"Unknown channel ID: (\d+)", msg.get("message", ""))
                    ):
                        # The SDK's server (0.30.3) can advertise a channel a moment before it
                        # takes subscriptions to it, and then refuses one with this status
                        # (seen in 1 of 2 short real-time runs here): ask again, a little later.
                        await asyncio.sleep(0.1)
                        await subscribe(channels[int(m.group(1))])
                    continue
                if frame[0] == MESSAGE_DATA:
                    sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
                    ch = subscribed[sub_id]
                    first.setdefault(ch["topic"], (ch, bytes(frame[13:])))
        return info, channels, first


async def foxglove_subscribe(port: int, topic: str, timeout: float = 30.0):
    """:func:`foxglove_collect` of one topic: (the serverInfo message, every advertised channel
    by id, the topic's channel, the CDR payload of its first message)."""
    info, channels, first = await foxglove_collect(port, [topic], timeout=timeout)
    ch, payload = first[topic]
    return info, channels, ch, payload


class Recording:
    """A Graph for full_cycle.start_nodes that starts nothing and notes each node's prefix."""

    node_args: list = []

    def __init__(self):
        self.prefixes: dict[str, list[str]] = {}

    def start_node(self, name, ros_args=(), *, prefix=(), **kw):
        self.prefixes[name] = list(prefix)

    def start(self, name, argv, **kw):
        self.prefixes[name] = list(kw.get("prefix", ()))


SHORT_RUN = ["--cycles", "1", "--turbulence", "0.1", "--seed", "3", "--max-sim-time", "6"]
"""the short lockstep run the option tests fly (6 s of sim time in turbulence, one seed)"""


def fly_short(out: Path, **options) -> tuple[Path, dict[str, tuple[int, int]]]:
    """Fly :data:`SHORT_RUN` into ``out`` through ``full_cycle.run``, its options those of
    :data:`SHORT_RUN` with ``options`` replaced (fields of ``full_cycle.Options``), in a fresh
    domain; return its bag and the scheduling ``{process name: (policy, priority)}`` each
    process had while it flew (sampled by the monitor's tick). The bag must hold every message
    of the run (bag_metrics' ``bag_completeness``)."""
    from dataclasses import replace

    from kite_gu.graph import full_cycle

    args = full_cycle.parser().parse_args([*SHORT_RUN, "--out", str(out)])
    sc, out = full_cycle.resolve(args)
    out = full_cycle.write_run(sc, out)
    seen: dict[str, tuple[int, int]] = {}

    def sample(g: gp.Graph) -> None:
        for name, p in g.procs.items():
            if name not in seen and p.popen is not None and p.popen.poll() is None:
                pid = p.popen.pid
                seen[name] = (os.sched_getscheduler(pid), os.sched_getparam(pid).sched_priority)

    with isolation():
        res = full_cycle.run(
            sc,
            out,
            replace(full_cycle.Options.from_args(args), **options),
            on_tick=sample,
            say=lambda _t: None,
        )
    assert res.monitor == 3 and res.metrics is not None, res  # the sim-time limit ended it
    # nothing lost: every step's messages, every latched reel-in change (bag_metrics' check)
    complete = json.loads((Path(out) / "metrics.json").read_text())["bag_completeness"]
    assert complete["complete"], complete
    return Path(out) / "bag", seen


def assert_same_bags(a: Path, b: Path) -> None:
    """Two bags of :func:`fly_short` are the same run: every message of every topic equal
    (``compare_runs.compare_bags``, the wall-clock topics left out) and the same nodes
    reporting on ``/diagnostics``. ``/controller/reel_in_speed`` is unstamped (a Float64 at
    each change of the scheduled speed): compared as a sequence, one run's a prefix of the
    other's, as the runs go on for different moments past 6 s before they are stopped."""
    from kite_gu import bag as kbag
    from kite_gu.apps.compare_runs import WALL_TOPICS, compare_bags
    from kite_gu.ros import interface as itf

    speed, diag = itf.REEL_IN_SPEED, itf.DIAGNOSTICS
    diffs, summary = compare_bags(a, b, {*WALL_TOPICS, speed})
    assert diffs == [], summary
    read = [kbag.read_bag(p, [speed, diag]) for p in (a, b)]
    x, y = ([m.data for _, m in r[speed]] for r in read)
    n = min(len(x), len(y))
    assert n > 10 and x[:n] == y[:n]
    names = [{s.name for _, m in r[diag] for s in m.status} for r in read]
    assert names[0] == names[1] and len(names[0]) >= 5, names
