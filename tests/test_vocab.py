"""kite_gu.ros.vocab: the phases, levels and diagnostic keys every node uses."""

from __future__ import annotations

import re
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.serialization import serialize_message
from std_msgs.msg import String

import kite_gu
from kite_gu.core import control as ctl
from kite_gu.ros import vocab
from kite_gu.ros.node_base import _level_byte
from kite_gu.ros.vocab import Phase

PKG = Path(kite_gu.__file__).resolve().parent


def test_phases_are_the_core_strings_in_the_core_order():
    assert [p.value for p in Phase] == list(ctl.PHASES)
    assert [p.code for p in Phase] == list(range(len(ctl.PHASES)))
    for name in ctl.PHASES:
        p = Phase(name)
        assert p == name and hash(p) == hash(name) and {name: 1}[p] == 1
        assert str(p) == name and f"{p}" == name and f"{p:>12}" == f"{name:>12}"
        # the same bytes on /controller/phase as the plain string
        assert serialize_message(String(data=p)) == serialize_message(String(data=name))
    assert Phase.parse("retraction") is Phase.RETRACTION
    for bad in ("", "Traction", "retraction ", "bogus"):
        assert Phase.parse(bad) is None


def test_levels_are_the_diagnostic_status_constants():
    assert vocab.LEVELS == (
        DiagnosticStatus.OK,
        DiagnosticStatus.WARN,
        DiagnosticStatus.ERROR,
        DiagnosticStatus.STALE,
    )
    for level in vocab.LEVELS:
        assert _level_byte(level) == level


def test_topic_keys():
    assert vocab.topic_key("received", "/gu/drums") == "received_gu_drums"
    assert vocab.topic_key("input_lost", "/estimator/estimate") == "input_lost_estimator_estimate"
    assert vocab.topic_key("published", "/clock") == "published_clock"


def test_no_level_literals_in_the_nodes():
    pattern = re.compile(r"diag_level\s*(=|!=|==)\s*\d|diag_level, self\.diag_message = \d")
    for path in sorted((PKG / "nodes").glob("*.py")):
        assert not pattern.search(path.read_text()), path.name
