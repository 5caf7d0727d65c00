"""controller_node: the phase supervisor with the traction, transition and both retraction
controllers (core/control.py) on the ROS graph.

Answers every ``/estimator/estimate`` with ``/gu/steering_cmd`` of the same stamp, publishes
``/controller/state`` (references, errors, target, gains; the mode in ``header.frame_id``) and
``/controller/phase`` (latched, on every change). A malformed estimate message is refused and
answered with the safe command (neutral steering) so the lockstep never waits for nothing;
invalid estimates are handled by the supervisor (``safe`` phase after its timeout).

The elevation controller's design (gains, ``delta_eq`` schedule) is computed at start from the
configuration (the controller's model of the wing, ``config``); a configuration without a
static position at the design point is refused at start.
"""

from __future__ import annotations

import math
import sys

from sensor_msgs.msg import JointState
from std_msgs.msg import String

from kite_gu.core import control as ctl
from kite_gu.core.errors import ConfigError
from kite_gu.nodes.estimator_node import estimate_from_message
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, run_node


class ControllerNode(KiteNode):
    def __init__(self) -> None:
        super().__init__("controller_node", ("control",))
        try:
            self.sup = ctl.Supervisor(self.params)
        except ConfigError as exc:
            raise SystemExit(self._fatal(str(exc))) from None
        self.pub_cmd = self.create_publisher(JointState, itf.STEERING_CMD, itf.STREAM_QOS)
        self.pub_state = self.create_publisher(JointState, itf.CONTROLLER_STATE, itf.STREAM_QOS)
        self.pub_phase = self.create_publisher(String, itf.PHASE, itf.LATCHED_QOS)
        self.create_subscription(
            JointState, itf.ESTIMATE, self.guarded(self._on_estimate), itf.STREAM_QOS
        )
        self._phase = ""
        self._publish_phase(self.sup.phase)
        self.last: ctl.ControlOutput | None = None
        self._last_stamp = None

    def on_params_changed(self, old, new) -> None:
        if new.control == old.control:
            return
        sup = ctl.Supervisor(new)  # raises ConfigError (change rejected) if not designable
        # keep the run's state: phase, cycle count, side, guidance
        for attr in ("phase", "cycle", "side", "phase_start", "launch", "recover", "guidance"):
            setattr(sup, attr, getattr(self.sup, attr))
        sup._started = self.sup._started
        self.sup = sup
        self.get_logger().info("control settings changed and applied")

    def _publish_phase(self, phase: str) -> None:
        if phase != self._phase:
            self._phase = phase
            self.pub_phase.publish(String(data=phase))
            self.get_logger().info(f"phase: {phase}")

    def _on_estimate(self, msg: JointState) -> None:
        est = estimate_from_message(msg)
        if est is None:
            self.count("rejected estimates")
            self.diag_message = "rejected a malformed estimate"
            self._send(msg.header.stamp, 0.0)
            return
        out = self.sup.update(est.t, est)
        self.last = out
        self._send(msg.header.stamp, out.delta_ref)
        k1, k2 = self.sup.design.k
        state = itf.joint_state(
            est.t,
            itf.CONTROLLER_NAMES,
            [
                out.delta_ref,
                out.gamma_ref,
                out.error,
                out.theta_ref,
                out.target_phi,
                out.target_theta,
                out.side,
                float(out.cycle),
                out.feedforward,
                k1,
                k2,
                float(ctl.PHASES.index(out.phase)),
            ],
        )
        state.header.frame_id = out.mode
        self.pub_state.publish(state)
        self._publish_phase(out.phase)
        self.count("commands")
        if out.phase == ctl.SAFE:
            self.diag_level, self.diag_message = 1, "safe: estimate invalid"
        elif self.diag_level != 2:
            self.diag_level, self.diag_message = 0, "ok"

    def _send(self, stamp, delta_ref: float) -> None:
        if not math.isfinite(delta_ref):
            delta_ref = 0.0
        msg = JointState()
        msg.header.stamp = stamp
        msg.name = list(itf.STEERING_NAMES)
        msg.position = [float(delta_ref)]
        self.pub_cmd.publish(msg)

    def diagnostic_values(self) -> dict:
        o = self.last
        if o is None:
            return {"phase": self.sup.phase}
        return {
            "phase": o.phase,
            "mode": o.mode,
            "cycle": o.cycle,
            "delta_ref": o.delta_ref,
            "k1": self.sup.design.k[0],
            "k2": self.sup.design.k[1],
        }


def main(args: list[str] | None = None) -> int:
    return run_node(ControllerNode, args)


if __name__ == "__main__":
    sys.exit(main())
