"""Graph connection helpers: wait, on the wall clock, until a node's output reaches its partner.

A reliable, volatile writer loses what it sends before it has matched its reader, and in
lockstep a lost message costs the simulator a deadline. :func:`when_connected` holds a lockstep
node's inputs back until its output is matched to the node that answers it, so the first
messages of a run are not lost to discovery. (It lived in :mod:`kite_gu.ros.fastmsg`, which is
about wire formats; ``fastmsg.when_connected`` still resolves to it.)
"""

from __future__ import annotations

import time
from collections.abc import Callable

from rclpy.clock import Clock
from rclpy.clock_type import ClockType


def when_connected(
    node,
    publisher,
    partner_topic: str,
    start: Callable[[], None],
    timeout: float = 10.0,
    period: float = 0.02,
):
    """Call ``start()`` (which subscribes the node's inputs) once the lockstep output
    ``publisher`` is connected to its partner, or after ``timeout`` wall seconds.

    Connected: the graph shows a subscription on the publisher's topic from a node that
    publishes ``partner_topic`` (the node that answers: the controller for the estimate, the
    ground unit for the commands), and every subscription the graph shows on the topic is
    matched by the publisher. Only in lockstep with sim_node (the node's ``lockstep``
    parameter, by default ``use_sim_time``): there a
    message a reliable, volatile writer sends before it has matched its reader is lost, and
    sim_node then waits for a deadline. sim_node starts when its samples have matched
    subscribers; with this, those exist only once every node downstream is connected, so the
    first step cannot be lost to discovery. Otherwise ``start()`` runs at once.

    Checked every ``period`` wall seconds; returns the wall timer (cancelled once ``start``
    has run), or ``None`` when ``start`` ran at once.
    """
    topic = publisher.topic_name

    def connected() -> bool:
        n = publisher.get_subscription_count()
        if n == 0:
            return False
        subs = node.get_subscriptions_info_by_topic(topic)
        if n < len(subs):
            return False
        partners = {
            (i.node_namespace, i.node_name)
            for i in node.get_publishers_info_by_topic(partner_topic)
        }
        return any((i.node_namespace, i.node_name) in partners for i in subs)

    lockstep = getattr(node, "lockstep", None)
    if lockstep is None:
        lockstep = node.get_parameter("use_sim_time").value
    if not lockstep or connected():
        start()
        return None
    t0 = time.monotonic()
    timer = None

    def check() -> None:
        ok = connected()
        if not (ok or time.monotonic() - t0 >= timeout):
            return
        timer.cancel()
        if ok:
            node.get_logger().info(f"{topic} is connected: taking inputs")
        else:
            node.get_logger().warning(
                f"{topic} has no matched subscriber publishing {partner_topic} after "
                f"{timeout:g} s: taking inputs anyway"
            )
        start()

    timer = node.create_timer(period, check, clock=Clock(clock_type=ClockType.STEADY_TIME))
    return timer
