"""kite_gu.ros.vocab: the phases, levels and diagnostic keys every node uses."""

from __future__ import annotations

import ast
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
SNAKE = re.compile(r"^[a-z][a-z0-9_]*$")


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


def _literal_keys(path: Path):
    """String literals given to ``self.count(...)`` and dict keys of ``diagnostic_values``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "count"
            and node.args
        ):
            yield node.lineno, node.args[0]
        if isinstance(node, ast.FunctionDef) and node.name == "diagnostic_values":
            for d in ast.walk(node):
                if isinstance(d, ast.Dict):
                    for k in d.keys:
                        if k is not None:
                            yield k.lineno, k
                if isinstance(d, ast.Subscript) and isinstance(d.ctx, ast.Store):
                    yield d.lineno, d.slice


def _text(expr) -> str | None:
    """The text of a key expression, with ``{...}`` for each formatted part; None if it is
    not a literal or f-string (a function call builds it)."""
    if isinstance(expr, ast.Constant) and isinstance(expr.value, str):
        return expr.value
    if isinstance(expr, ast.JoinedStr):
        return "".join(v.value if isinstance(v, ast.Constant) else "x" for v in expr.values)
    return None


def test_every_diagnostic_key_of_the_nodes_is_snake_case():
    files = sorted((PKG / "nodes").glob("*.py")) + [PKG / "ros" / "node_base.py"]
    bad = []
    for path in files:
        for line, expr in _literal_keys(path):
            text = _text(expr)
            if text is not None and not SNAKE.match(text):
                bad.append(f"{path.name}:{line}: {text!r}")
    assert not bad, bad


def test_no_level_literals_in_the_nodes():
    pattern = re.compile(r"diag_level\s*(=|!=|==)\s*\d|diag_level, self\.diag_message = \d")
    for path in sorted((PKG / "nodes").glob("*.py")):
        assert not pattern.search(path.read_text()), path.name
