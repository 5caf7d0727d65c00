"""How often does a SIGKILLed writer leave its reader deaf? A probe of the DDS transport.

    python -m kite_gu.graph.kill_probe [--transport shm|udp] [--minutes M] [--kills N]
                                                      (what scripts/kill_probe.sh runs)

One long-lived reader process subscribes ``/probe/a`` and publishes ``/probe/b`` every
2 ms; a writer process publishes its own pid on ``/probe/a`` every 1 ms and subscribes
``/probe/b`` (both ``interface.STREAM_QOS``, the QoS of the graph's streams). The loop:
start a writer, wait until the reader has heard that pid (at most ``--wait`` s), let it write
for 0-0.3 s more, SIGKILL it, again. A writer the reader never hears is a *deaf* kill; the
reader is then checked with the next writers (a deaf reader stays deaf: it is the wedge).

This is the graph's fault in small (``--fault kill:controller_node@T``, docs/faults.md), at
about 30-45 kills a minute instead of one every 7 s of a flight. Every line goes to stdout;
the last is the summary; exit 0 when no kill was deaf, 1 when one was, 2 on a bad option.
"""

from __future__ import annotations

import argparse
import os
import random
import selectors
import signal
import subprocess
import sys
import time

from kite_gu.graph.processes import SHM, UDP, isolated_env, python_command

MODULE = "kite_gu.graph.kill_probe"
TOPIC_W = "/probe/a"
TOPIC_R = "/probe/b"
WRITER_PERIOD_S = 0.001
READER_PERIOD_S = 0.002
STATUS_PERIOD_S = 5.0


def reader() -> None:
    """The long-lived process: prints ``heard PID`` at the first message of each writer,
    ``status PUBLISHERS`` every 5 s (the graph's count of ``/probe/a`` publishers)."""
    import rclpy
    from std_msgs.msg import Int64

    from kite_gu.ros.interface import STREAM_QOS

    rclpy.init()
    node = rclpy.create_node("kill_probe_reader")
    heard: set[int] = set()

    def on_msg(m) -> None:
        if m.data not in heard:
            heard.add(m.data)
            print(f"heard {m.data}", flush=True)

    node.create_subscription(Int64, TOPIC_W, on_msg, STREAM_QOS)
    pub = node.create_publisher(Int64, TOPIC_R, STREAM_QOS)
    own = Int64(data=os.getpid())
    node.create_timer(READER_PERIOD_S, lambda: pub.publish(own))
    node.create_timer(
        STATUS_PERIOD_S, lambda: print(f"status {node.count_publishers(TOPIC_W)}", flush=True)
    )
    print("ready", flush=True)
    from rclpy.executors import ExternalShutdownException

    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):  # the probe's SIGINT at its end
        pass


def writer() -> None:
    """The killed process: publishes its pid every 1 ms, subscribes the reader's topic."""
    import rclpy
    from std_msgs.msg import Int64

    from kite_gu.ros.interface import STREAM_QOS

    rclpy.init()
    node = rclpy.create_node("kill_probe_writer")
    pub = node.create_publisher(Int64, TOPIC_W, STREAM_QOS)
    node.create_subscription(Int64, TOPIC_R, lambda _m: None, STREAM_QOS)
    own = Int64(data=os.getpid())
    node.create_timer(WRITER_PERIOD_S, lambda: pub.publish(own))
    rclpy.spin(node)


class _Reader:
    """The reader process and what it has said."""

    def __init__(self, env: dict):
        self.proc = subprocess.Popen(
            [*python_command(MODULE), "--role", "reader"],
            env=env,
            stdout=subprocess.PIPE,
            text=True,
        )
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)
        self.heard: set[int] = set()
        self.publishers = -1
        self.ready = False

    def pump(self, timeout: float) -> None:
        for _key, _ev in self.sel.select(timeout):
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError(f"the reader ended (exit {self.proc.wait()})")
            word, _, value = line.strip().partition(" ")
            if word == "heard":
                self.heard.add(int(value))
            elif word == "status":
                self.publishers = int(value)
            elif word == "ready":
                self.ready = True

    def stop(self) -> None:
        self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def probe(args: argparse.Namespace) -> int:
    env = isolated_env(args.domain, transport=args.transport)
    rng = random.Random(args.seed)
    t_end = time.monotonic() + 60.0 * args.minutes
    kills = deaf = 0
    first_deaf = None

    def say(text: str) -> None:
        print(f"{time.strftime('%H:%M:%S')} kill_probe: {text}", flush=True)

    rd = _Reader(env)
    try:
        while not rd.ready:
            rd.pump(1.0)
        say(
            f"transport {args.transport}, domain {env['ROS_DOMAIN_ID']}, reader pid "
            f"{rd.proc.pid}; up to {args.kills} kills in {args.minutes:g} min"
        )
        while kills < args.kills and time.monotonic() < t_end:
            w = subprocess.Popen(
                [*python_command(MODULE), "--role", "writer"],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            t0 = time.monotonic()
            try:
                while w.pid not in rd.heard and time.monotonic() - t0 < args.wait:
                    rd.pump(0.05)
                if w.pid not in rd.heard:
                    deaf += 1
                    first_deaf = kills if first_deaf is None else first_deaf
                    say(
                        f"DEAF: writer {w.pid} (kill {kills + 1}) not heard in {args.wait:g} s; "
                        f"the reader's graph shows {rd.publishers} publisher(s)"
                    )
                    if deaf >= args.deaf_limit:
                        break
                time.sleep(rng.uniform(0.0, 0.3))
            finally:
                w.send_signal(signal.SIGKILL)
                w.wait()
                kills += 1
            if kills % 100 == 0:
                say(f"{kills} kills, {deaf} deaf")
    finally:
        rd.stop()
    where = "" if first_deaf is None else f" (the first after {first_deaf} heard)"
    say(f"done: {kills} kills, {deaf} deaf{where}, transport {args.transport}")
    return 1 if deaf else 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="kill_probe.sh",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--role", choices=("probe", "reader", "writer"), default="probe", help=argparse.SUPPRESS
    )
    ap.add_argument(
        "--transport",
        choices=(SHM, UDP),
        default=SHM,
        help="the transport (kite_gu.graph.processes.TRANSPORTS; default shm)",
    )
    ap.add_argument("--minutes", type=float, default=10.0, help="at most this long (default 10)")
    ap.add_argument("--kills", type=int, default=1_000_000, help="at most this many kills")
    ap.add_argument(
        "--wait", type=float, default=15.0, help="seconds a writer has to be heard (default 15)"
    )
    ap.add_argument(
        "--deaf-limit", type=int, default=3, help="stop after this many deaf kills (default 3)"
    )
    ap.add_argument("--domain", type=int, help="ROS_DOMAIN_ID (default: from the pid)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the kill delays (default 0)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.role == "reader":
        reader()
        return 0
    if args.role == "writer":
        writer()
        return 0
    if args.minutes <= 0 or args.kills < 1 or args.wait <= 0 or args.deaf_limit < 1:
        print(
            "kill_probe.sh: error: --minutes, --kills, --wait and --deaf-limit must be > 0",
            file=sys.stderr,
        )
        return 2
    if args.domain is not None and not 0 <= args.domain <= 101:
        # above 101 the ports of a process's participants leave Linux's ephemeral range
        print(f"kill_probe.sh: error: --domain: expected 0-101, got {args.domain}", file=sys.stderr)
        return 2
    return probe(args)


if __name__ == "__main__":
    sys.exit(main())
