"""Waiting on the DDS graph: an observer node that counts publishers and subscribers.

    python -m kite_gu.graph.observe NODE [NODE ...] [--topic T=P/S ...] [--timeout S]

(the command form runs inside a network namespace, where the launcher's own participant would
not see the nodes). The wanted counts come from :mod:`kite_gu.graph.topology`: every topic
with a publisher and a subscriber among the named nodes must show at least that many of each
(both sides of discovery), and each of those publishers must report, on ``/diagnostics``,
that its writer has matched at least that many subscriptions (:func:`topology.matches`; a
subscription both sides have discovered is not yet one the writer sends to). Exit 0 when
connected, 1 after the timeout naming what is missing.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterable, Mapping

from kite_gu.graph import topology
from kite_gu.ros import interface as itf
from kite_gu.ros.vocab import matched_key


class NotConnected(RuntimeError):
    """The graph did not connect in time; ``missing`` is ``{topic or "node topic": what was
    seen / wanted}``."""

    def __init__(self, missing: Mapping[str, str], timeout: float):
        self.missing = dict(missing)
        text = ", ".join(f"{t} {v}" for t, v in sorted(self.missing.items()))
        super().__init__(f"the graph did not connect within {timeout:g} s: {text}")


class Observer:
    """An rclpy node in its own context, only for graph queries (it publishes nothing)."""

    def __init__(self, name: str = "graph_observer"):
        import rclpy
        from rclpy.context import Context

        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.reported: dict[str, dict[str, str]] = {}
        """status name -> the values of its latest ``/diagnostics`` status"""
        from diagnostic_msgs.msg import DiagnosticArray

        self.node.create_subscription(DiagnosticArray, itf.DIAGNOSTICS, self._on_diagnostics, 100)

    def _on_diagnostics(self, msg) -> None:
        for st in msg.status:
            self.reported[st.name] = {kv.key: kv.value for kv in st.values}

    def counts(self, topic: str) -> tuple[int, int]:
        return self.node.count_publishers(topic), self.node.count_subscribers(topic)

    def missing(self, want: Mapping[str, tuple[int, int]]) -> dict[str, str]:
        out = {}
        for t, (p, s) in want.items():
            cp, cs = self.counts(t)
            if cp < p or cs < s:
                out[t] = f"publishers {cp}/{p}, subscribers {cs}/{s}"
        return out

    def unmatched(self, want: Mapping[str, Mapping[str, int]], namespace: str = "/") -> dict:
        """What of ``want`` (:func:`topology.matches`) the nodes under ``namespace`` have not
        reported matched yet: ``{"node topic": "matched subscriptions seen/wanted"}``."""
        out = {}
        for node, topics in want.items():
            values = self.reported.get(itf.status_name(node, namespace), {})
            for t, n in topics.items():
                q = itf.qualified(t, namespace)
                seen = values.get(matched_key(q))
                if seen is None or int(seen) < n:
                    out[f"{node} {q}"] = f"matched subscriptions {seen or '?'}/{n}"
        return out

    def wait_for(
        self,
        want: Mapping[str, tuple[int, int]],
        timeout: float,
        matched: Mapping[str, Mapping[str, int]] | None = None,
        namespace: str = "/",
    ) -> None:
        """Until every topic of ``want`` has at least its (publishers, subscribers) and every
        publisher of ``matched`` (:meth:`unmatched`) has matched its subscriptions."""
        from rclpy.executors import SingleThreadedExecutor

        ex = SingleThreadedExecutor(context=self.context)
        ex.add_node(self.node)
        end = time.monotonic() + timeout
        try:
            while True:
                missing = self.missing(want)
                if not missing and matched:
                    missing = self.unmatched(matched, namespace)
                if not missing:
                    return
                if time.monotonic() > end:
                    raise NotConnected(missing, timeout)
                ex.spin_once(timeout_sec=0.05)
        finally:
            ex.remove_node(self.node)
            ex.shutdown()

    def wait_connected(
        self,
        nodes: Iterable[str],
        timeout: float,
        extra: Mapping[str, tuple[int, int]] | None = None,
        subscribes: Mapping[str, Iterable[str]] | None = None,
        namespace: str = "/",
    ) -> None:
        """Until the links among ``nodes`` (:func:`topology.links`, ``subscribes`` replacing
        a node's subscriptions) of the ground unit under ``namespace`` plus ``extra`` (graph
        names) are seen, and matched by their publishers (:func:`topology.matches`)."""
        nodes = list(nodes)
        want = {
            itf.qualified(t, namespace): n for t, n in topology.links(nodes, subscribes).items()
        }
        more = {}  # the extra subscriptions, by contract name
        # this observer's own /diagnostics subscription too: a writer's match count is only
        # sure when every subscription it may have matched is wanted (else 1 of 1 can be this
        # observer, not the recorder)
        extra = dict(extra or {})
        p0, s0 = extra.get(itf.DIAGNOSTICS, (0, 0))
        extra[itf.DIAGNOSTICS] = (p0, s0 + 1)
        for t, (p, s) in extra.items():
            p0, s0 = want.get(t, (0, 0))
            want[t] = (p0 + p, s0 + s)
            more[itf.local_name(t, namespace)] = s
        matched = topology.matches(nodes, subscribes, more)
        self.wait_for(want, timeout, matched, namespace)

    def close(self) -> None:
        self.node.destroy_node()
        self.context.try_shutdown()

    def __enter__(self) -> Observer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _count(text: str) -> tuple[str, tuple[int, int]]:
    topic, sep, counts = text.rpartition("=")
    p, sep2, s = counts.partition("/")
    if not sep or not sep2 or not p.isdigit() or not s.isdigit():
        raise argparse.ArgumentTypeError(f"expected TOPIC=PUBLISHERS/SUBSCRIBERS, got {text!r}")
    return topic, (int(p), int(s))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="observe", description=__doc__.split("\n")[0])
    ap.add_argument("nodes", nargs="*", choices=sorted(topology.PUBLISHES), metavar="NODE")
    ap.add_argument("--topic", type=_count, action="append", default=[], metavar="T=P/S")
    ap.add_argument("--timeout", type=float, default=30.0)
    args = ap.parse_args(argv)
    with Observer() as obs:
        try:
            obs.wait_connected(args.nodes, args.timeout, dict(args.topic))
        except NotConnected as exc:
            print(f"observe: {exc}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
