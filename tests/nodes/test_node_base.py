"""kite_gu.ros.node_base helpers that need no graph."""

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.serialization import deserialize_message, serialize_message

from kite_gu.ros.node_base import _level_byte


def test_diagnostic_levels_reach_the_wire_as_their_byte():
    # DiagnosticStatus(level=<int>) does not convert: the byte on the wire is garbage, which
    # is why the nodes' int levels go through _level_byte.
    for level, want in ((0, b"\x00"), (1, b"\x01"), (2, b"\x02"), (3, b"\x03")):
        msg = DiagnosticStatus(level=_level_byte(level))
        assert deserialize_message(serialize_message(msg), DiagnosticStatus).level == want
    assert _level_byte(DiagnosticStatus.WARN) == DiagnosticStatus.WARN
