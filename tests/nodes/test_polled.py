"""kite_gu.ros.polled: the newest /clock read when asked, never dispatched by an executor."""

from __future__ import annotations

import os
import time

import pytest
import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from rosutil import isolation

from kite_gu.ros import interface as itf
from kite_gu.ros.polled import PolledClock
from kite_gu.ros.spin import make_executor


@pytest.fixture()
def ros():
    with isolation():
        rclpy.init()
        yield
        rclpy.shutdown()


@pytest.mark.parametrize("executor", ["events", "single"])
def test_the_newest_clock_is_read_and_no_message_is_dispatched(ros, monkeypatch, executor):
    monkeypatch.setenv("KITE_EXECUTOR", executor)
    topic = f"/test_polled/clock_{os.getpid()}"
    node = Node("polled_reader")
    sim = Node("polled_sim")
    waitables = len(list(node.waitables))
    clock = PolledClock(node, topic)
    assert len(list(node.waitables)) == waitables  # no event handlers in any wait set
    # a later entity of the node (the executor then collects the node's entities again)
    node.create_subscription(Clock, topic + "_other", lambda m: None, 1, raw=True)
    ex = make_executor()
    ex.add_node(node)
    ex.add_node(sim)
    pub = sim.create_publisher(Clock, topic, itf.CLOCK_QOS)
    assert clock.ns(default=-1) == -1 and clock.last_ns is None  # nothing yet: the default
    end = time.monotonic() + 10.0
    while pub.get_subscription_count() < 1 and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    assert pub.get_subscription_count() == 1  # the graph shows it as node's subscription
    subs = node.get_subscriber_names_and_types_by_node("polled_reader", "/")
    assert (topic, ["rosgraph_msgs/msg/Clock"]) in subs

    def send(sec: int, nsec: int) -> None:
        m = Clock()
        m.clock.sec, m.clock.nanosec = sec, nsec
        pub.publish(m)

    for k in range(30):
        send(k, 5)
        ex.spin_once(timeout_sec=0.002)  # a dispatched /clock would raise here
    end = time.monotonic() + 5.0
    while clock.ns() != 29_000_000_005 and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    assert clock.ns() == 29_000_000_005  # the newest of the 30, read when asked
    assert not clock.poll()  # taken: nothing new since
    assert clock.ns() == 29_000_000_005  # kept
    send(31, 0)
    end = time.monotonic() + 5.0
    while not clock.poll() and time.monotonic() < end:
        time.sleep(0.005)
    assert clock.last_ns == 31_000_000_000
    ex.shutdown()
    clock.destroy()
    for n in (node, sim):
        n.destroy_node()
