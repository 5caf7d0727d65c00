"""reeling_node: torque reeling of the main drum (core/reeling.py) on the ROS graph.

Answers every ``/gu/drums`` message with ``/gu/main_drum_cmd`` of the same stamp: the torque
for the last phase received on ``/controller/phase`` (``traction`` until the first one arrives),
the main drum's reel-out speed (``velocity[0]``) and the load-cell force (``effort[0]``). The
command is bounded and slew-rate limited by the core; a malformed message is refused and
answered with the last command (the drum is never handed a NaN). ``/reeling/state`` carries the
torque, the speed reference and the unbounded torque (the mode in ``header.frame_id``).
"""

from __future__ import annotations

import math
import sys

from sensor_msgs.msg import JointState
from std_msgs.msg import String

from kite_gu.core.control import PHASES
from kite_gu.core.reeling import Reeling, ReelingOutput
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, run_node


class ReelingNode(KiteNode):
    def __init__(self) -> None:
        super().__init__("reeling_node", ("control",))
        self.reel = Reeling(self.params)
        self.phase = "traction"
        self.pub_cmd = self.create_publisher(JointState, itf.MAIN_DRUM_CMD, itf.STREAM_QOS)
        self.pub_state = self.create_publisher(JointState, itf.REELING_STATE, itf.STREAM_QOS)
        self.create_subscription(
            JointState, itf.DRUMS, self.guarded(self._on_drums), itf.STREAM_QOS
        )
        self.create_subscription(String, itf.PHASE, self.guarded(self._on_phase), itf.LATCHED_QOS)
        self.last: ReelingOutput | None = None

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

    def _on_drums(self, msg: JointState) -> None:
        c = itf.check_joint_state(
            msg, itf.DRUM_NAMES, need_position=True, need_velocity=True, need_effort=True
        )
        if not c.ok:
            self.count("rejected drums")
            self.diag_message = f"rejected /gu/drums: {c.error}"
            torque = self.reel.torque if self.reel.torque == self.reel.torque else 0.0
            return self._send(msg.header.stamp, torque)
        out = self.reel.update(c.t, self.phase, c.velocity[0], c.effort[0])
        self.last = out
        self._send(msg.header.stamp, out.torque)
        state = itf.joint_state(
            c.t, itf.REELING_NAMES, [out.torque, out.speed_ref, out.torque_unlimited]
        )
        state.header.frame_id = out.mode
        self.pub_state.publish(state)
        self.count("commands")

    def _send(self, stamp, torque: float) -> None:
        msg = JointState()
        msg.header.stamp = stamp
        msg.name = list(itf.MAIN_DRUM_NAMES)
        msg.effort = [float(torque) if math.isfinite(torque) else 0.0]
        self.pub_cmd.publish(msg)

    def diagnostic_values(self) -> dict:
        o = self.last
        if o is None:
            return {"phase": self.phase}
        return {"phase": self.phase, "mode": o.mode, "torque": o.torque, "speed_ref": o.speed_ref}


def main(args: list[str] | None = None) -> int:
    return run_node(ReelingNode, args)


if __name__ == "__main__":
    sys.exit(main())
