"""``/clock`` read when it is needed, not message by message.

A node that needs the sim time only now and then (the launcher's monitor for its progress, the
controller in lockstep for the stamp of its neutral answer when its input is lost) need not
take each of the 100 ``/clock`` messages per sim second: with ``use_sim_time`` every one wakes
the node's executor and runs rclpy's time source in Python. :class:`PolledClock` subscribes
``/clock`` best effort with depth 1 (the newest message only) and keeps the subscription out of
the executor: DDS still delivers each message into the reader's history, and :meth:`ns` takes
the newest when it is asked.

Out of the executor: the subscription is created on the node, so the graph shows it as the
node's (``tests/graph/test_graph_topology.py`` counts it among the ``/clock`` subscribers the
ground unit waits for), then removed from the node's list of subscriptions, which is what the
executors (rclpy 7.1: the EventsExecutor and the SingleThreadedExecutor) dispatch, and made
without QoS event handlers (rclpy's default ones are waitables of the node: in a
SingleThreadedExecutor's wait set they made rmw_fastrtps wake the executor on every
``/clock``, which slowed a lockstep graph watched by the launcher's monitor from 7.9-8.5x to
5.8-6.2x). ``tests/nodes/test_polled.py`` checks that no callback runs, that the node has no
more waitables, and that the newest value is read.
:meth:`destroy` destroys it (the node's ``destroy_node`` no longer knows it).
"""

from __future__ import annotations

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from kite_gu.ros import interface as itf
from kite_gu.ros.fastmsg import clock_ns

POLL_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)
"""the newest ``/clock`` only (a reliable ``/clock`` publisher matches it too)"""


def _never(_data) -> None:  # pragma: no cover - the executor never runs it
    raise AssertionError("a polled subscription was dispatched by an executor")


class PolledClock:
    """The newest ``/clock`` on ``node``, taken when :meth:`ns` is called.

    ``topic`` is the name the node creates (default ``/clock``, which a namespaced node's
    ``-r /clock:=NS/clock`` remaps like rclpy's own time source)."""

    def __init__(self, node, topic: str = itf.relative(itf.CLOCK)):
        self.node = node
        self.sub = node.create_subscription(
            Clock,
            topic,
            _never,
            POLL_QOS,
            raw=True,
            # no QoS event handlers: as waitables of the node they would put the reader into
            # the executor's wait set, and rmw_fastrtps then wakes it on every message
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
        )
        node._subscriptions.remove(self.sub)  # out of every executor's dispatch
        self.last_ns: int | None = None
        """the newest stamp taken [ns] (``None`` before the first)"""

    def poll(self) -> bool:
        """Take the newest message, if one came since the last poll; whether one did."""
        sub = self.sub
        with sub.handle:
            got = sub.handle.take_message(sub.msg_type, sub.raw)
        if got is None:
            return False
        self.last_ns = clock_ns(got[0])
        return True

    def ns(self, default: int = 0) -> int:
        """The newest sim time [ns] received so far, ``default`` before the first ``/clock``
        (the time a node on sim time has then)."""
        self.poll()
        return default if self.last_ns is None else self.last_ns

    def destroy(self) -> None:
        self.sub.destroy()
