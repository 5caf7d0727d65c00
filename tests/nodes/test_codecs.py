"""kite_gu.ros.codecs: the command decoder's verdicts, the stamp readers, the module layout.

No graph: messages are serialized in this process and decoded again.
"""

from __future__ import annotations

import ast
import math
import struct
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

import kite_gu
from kite_gu.ros import codecs, fastmsg
from kite_gu.ros import interface as itf

PKG = Path(kite_gu.__file__).resolve().parent


def cmd_bytes(t, names, position=(), velocity=(), effort=(), frame_id="controller_node:1"):
    return serialize_message(itf.joint_state(t, names, position, velocity, effort, frame_id))


def test_a_well_formed_command_is_read_with_its_stamp_value_and_source():
    steering = codecs.decode_command(
        cmd_bytes(1.25, itf.STEERING_NAMES, [0.03]), itf.STEERING_NAMES, 0
    )
    assert steering == codecs.Command(1_250_000_000, 0.03, "controller_node:1")
    torque = codecs.decode_command(
        cmd_bytes(0.01, itf.MAIN_DRUM_NAMES, effort=[-12.5], frame_id="reeling_node:7"),
        itf.MAIN_DRUM_NAMES,
        2,
    )
    assert torque == codecs.Command(10_000_000, -12.5, "reeling_node:7")
    # what the nodes publish (the template) decodes the same
    w = codecs.steering_cmd_wire("controller_node:42")
    got = codecs.decode_command(w.encode(3, 5, (0.5,)), itf.STEERING_NAMES, 0)
    assert got == codecs.Command(3_000_000_005, 0.5, "controller_node:42")
    w = codecs.main_drum_cmd_wire("reeling_node:42")
    got = codecs.decode_command(w.encode(0, 7, (2.0,)), itf.MAIN_DRUM_NAMES, 2)
    assert got == codecs.Command(7, 2.0, "reeling_node:42")


@pytest.mark.parametrize(
    ("data", "why"),
    [
        (cmd_bytes(0.1, ("delta",), [0.1]), "joint names"),
        (cmd_bytes(0.1, itf.STEERING_NAMES, []), "position has 0 values"),
        (cmd_bytes(0.1, itf.STEERING_NAMES, [0.1, 0.2]), "position has 2 values"),
        (cmd_bytes(0.1, itf.STEERING_NAMES, [math.nan]), "non-finite"),
        (cmd_bytes(0.1, itf.STEERING_NAMES, [0.1], [math.inf]), "non-finite"),
        (b"\x00\x01\x00\x00" + struct.pack("<iI", 0, 5), "cannot decode"),
        (b"", "cannot decode"),
    ],
    # the ids name the case, not the bytes (serialized padding is not initialized, so ids from
    # the bytes differ between processes, and pytest -n N refuses differing collections)
    ids=["names", "empty", "two", "nan", "inf", "truncated", "no-bytes"],
)
def test_a_malformed_command_is_refused_with_the_reason(data, why):
    got = codecs.decode_command(data, itf.STEERING_NAMES, 0)
    assert isinstance(got, str) and why in got, got


def test_clock_and_header_stamps_are_read_from_the_bytes():
    m = Clock()
    m.clock.sec, m.clock.nanosec = 12, 345
    assert codecs.clock_ns(serialize_message(m)) == 12_000_000_345
    assert codecs.clock_ns(codecs.clock_wire().encode(7, 9)) == 7_000_000_009
    big = b"\x00\x00\x00\x00" + struct.pack(">iI", 2, 3)  # big-endian CDR
    assert codecs.clock_ns(big) == 2_000_000_003
    assert fastmsg.header_stamp_ns(big) == 2_000_000_003
    js = serialize_message(itf.joint_state(4.5, ("a",), [1.0]))
    assert fastmsg.header_stamp_ns(js) == 4_500_000_000


def test_sim_state_values_have_one_value_per_name():
    from kite_gu.core.params import SystemParams
    from kite_gu.core.simulator import Simulator

    p = SystemParams()
    tr = Simulator(p).truth
    position, rates = codecs.sim_state_values(tr, p.main_drum.radius)
    n = len(itf.SIM_STATE_NAMES)
    assert len(position) == n and len(rates) == n
    assert position[:3] == (tr.theta, tr.phi, tr.r)
    assert all(math.isnan(x) for x in rates[5:])
    data = codecs.sim_state_wire().encode(0, 0, position, rates)
    from rclpy.serialization import deserialize_message

    m = deserialize_message(data, JointState)
    assert tuple(m.name) == itf.SIM_STATE_NAMES and len(m.velocity) == n


def _imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            base = node.module
            if node.level:  # relative: resolve against kite_gu.nodes
                base = "kite_gu.nodes." + base if node.level == 1 else "kite_gu." + base
            found |= {base} | {f"{base}.{a.name}" for a in node.names}
    return found


def test_no_node_module_imports_another():
    for path in sorted((PKG / "nodes").glob("*.py")):
        others = {i for i in _imports(path) if i.startswith("kite_gu.nodes")}
        assert not others, f"{path.name} imports {sorted(others)}"


def test_when_connected_lives_in_connect_and_keeps_its_old_name():
    from kite_gu.ros import connect

    assert fastmsg.when_connected is connect.when_connected
    src = (PKG / "ros" / "fastmsg.py").read_text()
    assert "def when_connected" not in src and "get_publishers_info_by_topic" not in src


def test_frames_are_frames_and_the_modes_travel_as_codes():
    """Every state topic's frame_id is the frame gu; the mode and the rejected inputs that
    used to ride in it are values (docs/interfaces.md, "Frames")."""
    from kite_gu.core import control as ctl

    core_modes = {v for k, v in vars(ctl).items() if k.startswith("MODE_")}
    assert core_modes == set(itf.CONTROLLER_MODES)
    for modes in (itf.CONTROLLER_MODES, itf.REELING_MODES):
        for k, m in enumerate(modes):
            assert itf.mode_code(modes, m) == k and itf.mode_name(modes, k) == m
        assert math.isnan(itf.mode_code(modes, "no_such_mode"))
        assert itf.mode_name(modes, math.nan) == "" and itf.mode_name(modes, len(modes)) == ""
    assert itf.rejected_mask(()) == 0.0 and itf.rejected_names(0.0) == ()
    assert itf.rejected_mask(("drums", "angles")) == 2.0 + 4.0
    assert itf.rejected_names(6.0) == ("angles", "drums")
    every = itf.REJECTABLE
    assert itf.rejected_names(itf.rejected_mask(every)) == every
