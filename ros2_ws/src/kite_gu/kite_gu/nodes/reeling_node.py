"""reeling_node: torque reeling of the main drum (core/reeling.py) on the ROS graph.

Answers every ``/gu/drums`` message with ``/gu/main_drum_cmd`` of the same stamp: the torque
for the last phase received on ``/controller/phase`` (``traction`` until the first one arrives),
the main drum's reel-out speed (``velocity[0]``), the load-cell force (``effort[0]``) and the
supervisor's ``reel_in_scale`` from the last ``/controller/state`` (overfly protection,
transition reel-in ramp; the set speeds until the first state arrives). The
command is bounded and slew-rate limited by the core; a malformed message is refused and
answered with the last command (the drum is never handed a NaN). ``/reeling/state`` carries the
torque, the speed reference and the unbounded torque (the mode in ``header.frame_id``).

Speed (kite_gu.ros.fastmsg): ``/gu/drums`` is read from its raw bytes when it has the layout
sim_node publishes; anything else is decoded in full and checked as before. The command and
the state are serialized templates (one per mode for the state) with the stamp and values
patched in place, published as bytes.

Start-up in lockstep (``use_sim_time``): ``/gu/drums`` is subscribed once
``/gu/main_drum_cmd`` is matched to the ground unit (a subscriber that publishes
``/gu/drums``), at most 10 s after start (``fastmsg.when_connected``): sim_node waits for
this subscription, so the first commands cannot be lost to discovery.
"""

from __future__ import annotations

import math
import sys

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from kite_gu.core.control import PHASES
from kite_gu.core.reeling import Reeling, ReelingOutput
from kite_gu.ros import fastmsg
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, run_node

_DRUMS = fastmsg.JointReader(itf.DRUM_NAMES, (3, 3, 3))
_N_CTRL = len(itf.CONTROLLER_NAMES)
_CTRL = fastmsg.JointReader(itf.CONTROLLER_NAMES, (_N_CTRL, 0, 0))
_SCALE = itf.CONTROLLER_NAMES.index("reel_in_scale")


def state_values(out: ReelingOutput) -> tuple[float, float, float]:
    """``/reeling/state`` positions (``interface.REELING_NAMES``)."""
    return out.torque, out.speed_ref, out.torque_unlimited


def state_message(out: ReelingOutput, t: float) -> JointState:
    """``/reeling/state`` at ``t`` [s] as a message (the mode in ``header.frame_id``)."""
    msg = itf.joint_state(t, itf.REELING_NAMES, state_values(out))
    msg.header.frame_id = out.mode
    return msg


def _state_wire(mode: str) -> fastmsg.Wire:
    return fastmsg.joint_wire(itf.REELING_NAMES, mode, position=len(itf.REELING_NAMES))


class ReelingNode(KiteNode):
    def __init__(self) -> None:
        super().__init__("reeling_node", ("control",))
        self.reel = Reeling(self.params)
        self.phase = "traction"
        self.pub_cmd = self.create_publisher(JointState, itf.MAIN_DRUM_CMD, itf.STREAM_QOS)
        self.pub_state = self.create_publisher(JointState, itf.REELING_STATE, itf.STREAM_QOS)
        self._cmd_wire = fastmsg.joint_wire(itf.MAIN_DRUM_NAMES, effort=1)
        self._state_wires = fastmsg.WireCache(_state_wire)
        self.create_subscription(String, itf.PHASE, self.guarded(self._on_phase), itf.LATCHED_QOS)
        # the supervisor's reel-in setting (overfly protection, transition ramp); NaN until the
        # first state arrives (the reeling then uses the set speeds)
        self.reel_in_scale = math.nan
        self.create_subscription(
            JointState,
            itf.CONTROLLER_STATE,
            self.guarded(self._on_controller_state),
            itf.STREAM_QOS,
            raw=True,
        )
        self.last: ReelingOutput | None = None
        # in lockstep, the drums once the command reaches the ground unit
        self._start_timer = fastmsg.when_connected(
            self, self.pub_cmd, itf.DRUMS, self._subscribe_inputs
        )

    def _subscribe_inputs(self) -> None:
        self.create_subscription(
            JointState, itf.DRUMS, self.guarded(self._on_drums), itf.STREAM_QOS, raw=True
        )

    def on_params_changed(self, old, new) -> None:
        if new.control.reeling != old.control.reeling or new.main_drum != old.main_drum:
            last = self.reel.torque
            self.reel = Reeling(new)
            self.reel.torque = last  # keep slewing from the torque the drum has now

    def _on_phase(self, msg: String) -> None:
        if msg.data not in PHASES:
            self.count("rejected phases")
            self.diag_message = f"rejected phase {msg.data!r}"
            return
        self.phase = msg.data

    def _on_controller_state(self, data: bytes) -> None:
        r = _CTRL.read(data)
        if r is None:
            try:
                msg = deserialize_message(data, JointState)
            except Exception:  # noqa: BLE001 - whatever the decoder refuses is malformed
                msg = None
            if msg is None or tuple(msg.name) != itf.CONTROLLER_NAMES:
                self.count("rejected controller states")
                return
            position = msg.position
        else:
            position = r[3]
        if len(position) == _N_CTRL and math.isfinite(position[_SCALE]):
            self.reel_in_scale = float(position[_SCALE])

    def _on_drums(self, data: bytes) -> None:
        r = _DRUMS.read(data)
        if r is None:
            return self._on_drums_slow(data)
        sec, nsec, _, _, v, e = r
        self._answer(sec, nsec, sec + nsec * 1e-9, v[0], e[0])

    def _on_drums_slow(self, data: bytes) -> None:
        """Anything the fast reader does not take: the full decoder and the checks."""
        try:
            msg = deserialize_message(data, JointState)
        except Exception as exc:  # noqa: BLE001 - whatever the decoder refuses is malformed
            msg, why = None, f"cannot decode: {exc!r}"
        else:
            c = itf.check_joint_state(
                msg, itf.DRUM_NAMES, need_position=True, need_velocity=True, need_effort=True
            )
            if c.ok:
                stamp = msg.header.stamp
                return self._answer(stamp.sec, stamp.nanosec, c.t, c.velocity[0], c.effort[0])
            why = c.error
        self.count("rejected drums")
        self.diag_message = f"rejected /gu/drums: {why}"
        torque = self.reel.torque if self.reel.torque == self.reel.torque else 0.0
        if msg is not None:
            self._send(msg.header.stamp.sec, msg.header.stamp.nanosec, torque)
        else:
            stamp = fastmsg.read_stamp(data)
            if stamp is not None:
                self._send(*stamp, torque)

    def _answer(self, sec: int, nsec: int, t: float, speed: float, force: float) -> None:
        """The command stamped ``sec, nsec`` (the drums'), and the state."""
        out = self.reel.update(t, self.phase, speed, force, self.reel_in_scale)
        self.last = out
        self._send(sec, nsec, out.torque)
        w = self._state_wires.get(out.mode)
        if w is None:
            self.pub_state.publish(state_message(out, t))
        else:
            self.pub_state.publish(w.encode(*fastmsg.split_stamp(t), state_values(out)))
        self.count("commands")

    def _send(self, sec: int, nsec: int, torque: float) -> None:
        value = float(torque) if math.isfinite(torque) else 0.0
        self.pub_cmd.publish(self._cmd_wire.encode(sec, nsec, (value,)))

    def diagnostic_values(self) -> dict:
        o = self.last
        if o is None:
            return {"phase": self.phase}
        return {"phase": self.phase, "mode": o.mode, "torque": o.torque, "speed_ref": o.speed_ref}


def main(args: list[str] | None = None) -> int:
    return run_node(ReelingNode, args)


if __name__ == "__main__":
    sys.exit(main())
