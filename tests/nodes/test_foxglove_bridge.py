"""foxglove_bridge as a real process: a WebSocket client of the Foxglove protocol connects,
sees the graph's topics as channels with their ros2msg schemas, subscribes one and decodes the
CDR bytes it receives into the message that was published."""

from __future__ import annotations

import asyncio
import threading

import pytest
import rclpy
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rosutil import NodeProcess, bridge_port, foxglove_subscribe, spin_until
from sensor_msgs.msg import JointState

from kite_gu.ros import interface as itf

pytestmark = pytest.mark.integration


def test_a_websocket_client_sees_the_topics_and_decodes_a_sample(ros_env):
    rclpy.init()
    node = Node("fox_driver")
    pub = node.create_publisher(JointState, itf.LINE_ANGLES, itf.STREAM_QOS)
    stop = threading.Event()
    proc = NodeProcess("foxglove_bridge", ["-p", "port:=0", "-p", "discovery_period:=0.1"], ros_env)
    try:
        port = bridge_port(proc.output)
        assert spin_until(node, lambda: pub.get_subscription_count() > 0, 30.0)

        def publish():
            k = 0
            while not stop.is_set():  # until the client has one (it subscribes after joining)
                k += 1
                pub.publish(itf.joint_state(0.01 * k, itf.LINE_ANGLE_NAMES, [0.25, 0.75]))
                stop.wait(0.05)

        t = threading.Thread(target=publish, daemon=True)
        t.start()
        info, channels, ch, payload = asyncio.run(foxglove_subscribe(port, itf.LINE_ANGLES))
        stop.set()
        t.join()
        assert info["name"] == "kite_gu"
        assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg"
        assert ch["schemaName"] == "sensor_msgs/msg/JointState"
        assert "float64[] position" in ch["schema"] and "MSG: std_msgs/Header" in ch["schema"]
        assert "/rosout" in {c["topic"] for c in channels.values()}  # every topic, not one
        msg = deserialize_message(payload, JointState)
        assert tuple(msg.name) == itf.LINE_ANGLE_NAMES
        assert list(msg.position) == [0.25, 0.75]
        assert proc.poll() is None
    finally:
        stop.set()
        proc.stop()
        node.destroy_node()
        rclpy.shutdown()
    assert proc.returncode == 0, proc.output()


def test_a_port_in_use_is_refused_with_the_reason(ros_env):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        proc = NodeProcess("foxglove_bridge", ["-p", f"port:={port}"], ros_env)
        try:
            code = proc.wait(timeout=30.0)
        finally:
            proc.kill()
    assert code == 2, proc.output()
    assert f"cannot serve on 127.0.0.1:{port}" in proc.output()
