"""foxglove_bridge: every topic of the graph, live, over the Foxglove WebSocket protocol.

A Foxglove app (or any client of the protocol) connects to ``ws://HOST:PORT`` (default
127.0.0.1:8765) and sees one channel per topic: message encoding ``cdr``, schema encoding
``ros2msg`` with the type's full definition (the same text the bags carry). The bridge finds
topics as they appear (polling the graph every ``discovery_period`` wall seconds), subscribes
each with a QoS that matches all its publishers (``interface.matching_qos``, as the recorder)
and forwards the CDR bytes as they arrive, unchanged, with the wall time as log time. The
Foxglove Python SDK (``foxglove-sdk`` from PyPI) serves the protocol.

Parameters (read at start): ``host`` (default 127.0.0.1), ``port`` (8765; 0: any free port,
logged), ``discovery_period`` [s] (0.5), ``exclude`` (topics not to serve).
"""

from __future__ import annotations

import sys
import time
from typing import Any

from kite_gu import bag as kbag
from kite_gu.ros.interface import matching_qos, published
from kite_gu.ros.node_base import KiteNode, declare, read_only_guard, run_node

NAME = "foxglove_bridge"
DEPTH = 100
"""KEEP_LAST depth of the bridge's subscriptions"""


def ros2msg_schema(msgtype: str) -> bytes:
    """The ``ros2msg`` schema of ``msgtype`` (``pkg/msg/Type``): its definition followed by
    those of the types it uses, as MCAP's ROS 2 profile and the Foxglove protocol expect."""
    store = kbag.jazzy_typestore()
    kbag.ensure_type(msgtype, store)
    text, _ = store.generate_msgdef(msgtype, ros_version=2)
    return text.encode()


class FoxgloveBridge(KiteNode):
    def __init__(self):
        super().__init__(NAME, sections=())
        host = declare(self, "host", "127.0.0.1", "address to serve on")
        port = declare(self, "port", 8765, "TCP port to serve on (0: any free port)")
        period = declare(self, "discovery_period", 0.5, "graph polling period [s] (wall)")
        self.excluded = set(declare(self, "exclude", [], "topics not to serve"))
        self.add_on_set_parameters_callback(
            read_only_guard({"host", "port", "discovery_period", "exclude"})
        )
        if not isinstance(port, int) or not 0 <= port <= 65535:
            raise SystemExit(self._fatal(f"port must be an integer 0-65535, got {port!r}"))
        if not period > 0:
            raise SystemExit(self._fatal(f"discovery_period must be > 0 s, got {period}"))

        import foxglove

        self._foxglove = foxglove
        try:
            self.server = foxglove.start_server(name="kite_gu", host=host, port=port)
        except Exception as exc:  # noqa: BLE001 - the SDK raises its own errors (address in use)
            raise SystemExit(self._fatal(f"cannot serve on {host}:{port}: {exc}")) from None
        self.port = self.server.port
        self.channels: dict[str, Any] = {}
        self.skipped: dict[str, str] = {}
        self.forwarded = 0
        self.get_logger().info(
            f"serving the Foxglove WebSocket protocol on ws://{host}:{self.port}"
        )
        self.create_timer(period, self._discover)

    def _discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name in self.channels or name in self.skipped or name in self.excluded:
                continue
            found = published(self, name, types)
            if found is None:
                continue
            if isinstance(found, str):
                self._skip(name, found)
                continue
            infos, msgtype, cls = found.infos, found.msgtype, found.cls
            try:
                schema = ros2msg_schema(msgtype)
            except Exception as exc:  # noqa: BLE001 - no definition
                self._skip(name, f"type {msgtype}: {exc}")
                continue
            fg = self._foxglove
            ch = fg.Channel(
                name,
                schema=fg.Schema(name=msgtype, encoding="ros2msg", data=schema),
                message_encoding="cdr",
            )
            self.channels[name] = ch
            log = ch.log

            def forward(data: bytes, log=log) -> None:
                log(data, log_time=time.time_ns())
                self.forwarded += 1

            self.create_subscription(cls, name, forward, matching_qos(infos, DEPTH), raw=True)
            self.get_logger().info(f"serving {name} [{msgtype}]")

    def _skip(self, name: str, reason: str) -> None:
        self.skipped[name] = reason
        self.get_logger().warning(f"not serving {name}: {reason}")

    def diagnostic_values(self) -> dict:
        return {"port": self.port, "channels": len(self.channels), "forwarded": self.forwarded}

    def close(self) -> None:
        self.server.stop()


def main(args: list[str] | None = None) -> int:
    return run_node(FoxgloveBridge, args)


if __name__ == "__main__":
    sys.exit(main())
