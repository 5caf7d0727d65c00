"""foxglove_bridge as a real process: a WebSocket client of the Foxglove protocol connects,
sees the graph's topics as channels with their ros2msg schemas, subscribes one and decodes the
CDR bytes it receives into the message that was published."""

from __future__ import annotations

import asyncio
import json
import re
import struct
import threading

import pytest
import rclpy
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rosutil import NodeProcess, spin_until
from sensor_msgs.msg import JointState

from kite_gu.ros import interface as itf

pytestmark = pytest.mark.integration

SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
"""the protocol's WebSocket subprotocol: the SDK's server speaks ``foxglove.sdk.v1`` (the
Foxglove WebSocket protocol under its current name)"""
MESSAGE_DATA = 0x01  # server binary opcode: subscription id u32, log time u64, payload


def _port(proc: NodeProcess, timeout: float = 30.0) -> int:
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = re.search(r"ws://127\.0\.0\.1:(\d+)", proc.output())
        if m:
            return int(m.group(1))
        assert proc.poll() is None, proc.output()
        time.sleep(0.1)
    raise AssertionError(f"the bridge did not say its port:\n{proc.output()}")


async def _client(port: int, topic: str, timeout: float = 30.0):
    """Connect, wait for ``topic`` to be advertised, subscribe, return (channel, payload)."""
    import websockets

    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS) as ws:
        assert ws.subprotocol in SUBPROTOCOLS
        channels: dict[int, dict] = {}
        info = None
        async with asyncio.timeout(timeout):
            while True:
                frame = await ws.recv()
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg["op"] == "serverInfo":
                        info = msg
                    elif msg["op"] == "advertise":
                        channels.update({c["id"]: c for c in msg["channels"]})
                        mine = [c for c in channels.values() if c["topic"] == topic]
                        if mine:
                            ch = mine[0]
                            sub = {"id": 7, "channelId": ch["id"]}
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [sub]}))
                    continue
                if frame[0] == MESSAGE_DATA:
                    sub_id, _log_time = struct.unpack_from("<IQ", frame, 1)
                    assert sub_id == 7
                    return info, channels, ch, bytes(frame[13:])


def test_a_websocket_client_sees_the_topics_and_decodes_a_sample(ros_env):
    rclpy.init()
    node = Node("fox_driver")
    pub = node.create_publisher(JointState, itf.LINE_ANGLES, itf.STREAM_QOS)
    stop = threading.Event()
    proc = NodeProcess("foxglove_bridge", ["-p", "port:=0", "-p", "discovery_period:=0.1"], ros_env)
    try:
        port = _port(proc)
        assert spin_until(node, lambda: pub.get_subscription_count() > 0, 30.0)

        def publish():
            k = 0
            while not stop.is_set():  # until the client has one (it subscribes after joining)
                k += 1
                pub.publish(itf.joint_state(0.01 * k, itf.LINE_ANGLE_NAMES, [0.25, 0.75]))
                stop.wait(0.05)

        t = threading.Thread(target=publish, daemon=True)
        t.start()
        info, channels, ch, payload = asyncio.run(_client(port, itf.LINE_ANGLES))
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
