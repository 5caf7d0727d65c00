"""controller_node: the phase supervisor with the traction, transition and both retraction
controllers (core/control/) on the ROS graph.

Answers every ``/estimator/estimate`` with ``/gu/steering_cmd`` of the same stamp, publishes
``/controller/state`` (references, errors, target, gains, the mode as ``mode_code``),
``/controller/phase``, ``/controller/reel_in_scale`` and ``/controller/reel_in_speed`` (each
latched, on every change; the reel-in rules: kite_gu.ros.latched). A malformed estimate message
is refused and answered with the safe command (neutral steering) so the lockstep never waits
for nothing; invalid estimates are handled by the supervisor (``safe`` phase after its
timeout).

The elevation controller's design (gains, ``delta_eq`` schedule) is computed at start from the
configuration (the controller's model of the wing, ``config``); a configuration without a
static position at the design point is refused at start.

Speed (kite_gu.ros.fastmsg, the layouts in kite_gu.ros.codecs): the estimate is read from its
raw bytes when it has the layout estimator_node publishes; anything else is decoded in full
and checked as before. The steering command and the state are serialized templates (one per
mode for the state) with the stamp and values patched in place, published as bytes.

Lost input (``control.supervisor.input_timeout_wall``, wall clock): when no estimate arrives
for that long, even with sim time standing still (a stopped estimator, a cut link), the node
publishes phase ``safe`` and neutral steering (10 Hz, stamped with its clock: in lockstep the
step the ground unit waits for) and reports WARN on ``/diagnostics``; the
next estimate resumes the supervisor where it was.

Settings schedule: the parameter ``schedule`` (a file, kite_gu.core.schedule) gives the
supervisor settings per estimated wind, picked at the start of each traction phase; the
traction torque factor reaches the reeling in ``/controller/state`` (``reel_out_factor``).

Restart: the node parameters ``resume_phase`` (one of the phases, empty: start in traction),
``resume_cycle`` and ``resume_side`` (+1 left, -1 right) start the supervisor mid-run, as a
process supervisor restarting a killed controller does (``scripts/full_cycle.sh --fault
kill:controller_node@T``).

Lockstep (parameter ``lockstep``, default ``use_sim_time``): the launcher runs the node with
``lockstep:=true`` on the wall clock (kite_gu.graph.topology.LOCKSTEP_ARGS); its commands carry
their estimates' stamps, and the neutral answers of a lost input the newest ``/clock``, read
when needed (kite_gu.ros.polled: not message by message, which with ``use_sim_time`` costs
every step an executor wake and rclpy's time source). On sim time (the container) the node's
clock gives the same stamp.

Start-up in lockstep: ``/estimator/estimate`` is subscribed once
``/gu/steering_cmd`` is matched to the ground unit (a subscriber that publishes
``/gu/line_angles``), at most 10 s after start (``connect.when_connected``).
"""

from __future__ import annotations

import math
import sys

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from kite_gu.core import control as ctl
from kite_gu.core.errors import ConfigError
from kite_gu.core.estimator import Estimate
from kite_gu.core.schedule import load_schedule
from kite_gu.ros import codecs, connect, fastmsg, latched
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, run_node
from kite_gu.ros.polled import PolledClock
from kite_gu.ros.vocab import ERROR, OK, WARN, Phase

_INFS = (math.inf, -math.inf)


class ControllerNode(KiteNode):
    def __init__(self) -> None:
        super().__init__("controller_node", itf.PARAM_SECTIONS["controller_node"])
        self.declare_lockstep()
        # lockstep on the wall clock: /clock polled for the neutral answer's stamp only
        sim_time = bool(self.get_parameter("use_sim_time").value)
        self._polled_clock = PolledClock(self) if self.lockstep and not sim_time else None
        path = self.declare_parameter(
            "schedule",
            "",
            ParameterDescriptor(
                description="settings schedule file (kite_gu.core.schedule: settings per "
                "estimated wind, read at each traction start; empty: none) [path]",
                read_only=True,
            ),
        ).value
        try:
            self.schedule = load_schedule(path, self.params) if path else None
        except ConfigError as exc:
            raise SystemExit(self._fatal(f"schedule: {exc}")) from None
        try:
            self.sup = ctl.Supervisor(self.params, schedule=self.schedule)
        except ConfigError as exc:
            raise SystemExit(self._fatal(str(exc))) from None
        self._resume()
        self.pub_cmd = self.create_publisher(
            JointState, itf.relative(itf.STEERING_CMD), itf.STREAM_QOS
        )
        self.pub_state = self.create_publisher(
            JointState, itf.relative(itf.CONTROLLER_STATE), itf.STREAM_QOS
        )
        self.pub_phase = self.create_publisher(String, itf.relative(itf.PHASE), itf.LATCHED_QOS)
        self.pub_scale = self.create_publisher(
            Float64, itf.relative(itf.REEL_IN_SCALE), itf.CHANGES_QOS
        )
        self.pub_speed = self.create_publisher(
            Float64, itf.relative(itf.REEL_IN_SPEED), itf.CHANGES_QOS
        )
        self._scale = latched.Latch(latched.scale_changed)
        self._speed = latched.Latch(latched.speed_changed)
        self._picks = 0  # the supervisor's schedule picks logged
        # header.frame_id: this process as the command's source (sim_node arbitrates)
        self._cmd_wire = codecs.steering_cmd_wire(fastmsg.source_id(self.get_name()))
        self._state_wire = codecs.controller_state_wire()  # frame gu, the mode as mode_code
        self._phase = ""
        self._publish_phase(self.sup.phase)
        self.last: ctl.ControlOutput | None = None
        self._last_stamp = (0, 0)
        self._last_ns = -1  # stamp of the last estimate controlled [ns]
        self._pending = None  # stamp of the estimate being handled
        self._safe_timer = None
        self.watch_input(itf.ESTIMATE, self.params.control.supervisor.input_timeout_wall)
        # in lockstep, the estimates once the command reaches the ground unit
        self._start_timer = connect.when_connected(
            self, self.pub_cmd, itf.relative(itf.LINE_ANGLES), self._subscribe_inputs
        )

    def _resume(self) -> None:
        d = ParameterDescriptor
        phase = self.declare_parameter(
            "resume_phase", "", d(description="start the supervisor in this phase (restart)")
        ).value
        cycle = self.declare_parameter(
            "resume_cycle", 0, d(description="completed cycles when resuming [-]")
        ).value
        side = self.declare_parameter(
            "resume_side", 1.0, d(description="retraction side when resuming: +1 left, -1 right")
        ).value
        if not phase:
            return
        if Phase.parse(phase) is None:
            raise SystemExit(self._fatal(f"resume_phase: {phase!r} is not one of {ctl.PHASES}"))
        if not (isinstance(cycle, int) and cycle >= 0):
            raise SystemExit(self._fatal(f"resume_cycle: expected an integer >= 0, got {cycle!r}"))
        if side not in (1.0, -1.0):
            raise SystemExit(self._fatal(f"resume_side: expected +1 or -1, got {side!r}"))
        self.sup.reset(phase)
        self.sup.cycle = cycle
        self.sup.side = float(side)
        self.get_logger().warning(f"resuming in phase {phase}, cycle {cycle}, side {side:+g}")

    def on_input_lost(self, name: str, age: float) -> None:
        self.diag_level, self.diag_message = WARN, f"safe: no estimate for {age:.2f} s (wall)"
        self._publish_phase(Phase.SAFE)
        self._send_neutral()
        self._safe_timer = self.create_timer(
            0.1, self.guarded(self._send_neutral), clock=self.steady
        )

    def on_input_back(self, name: str) -> None:
        if self._safe_timer is not None:
            self.destroy_timer(self._safe_timer)
            self._safe_timer = None
        self.diag_level, self.diag_message = OK, "ok"

    def _send_neutral(self) -> None:
        # in lockstep stamped with the sim time of the step the ground unit waits for (the
        # newest /clock: polled, or the node's clock on sim time), in real time now
        if self._polled_clock is not None:
            ns = self._polled_clock.ns()
        else:
            ns = self.get_clock().now().nanoseconds
        self._send(ns // 1_000_000_000, ns % 1_000_000_000, 0.0)
        self.count("neutral_commands")

    def on_callback_error(self, exc: Exception) -> None:
        """A step that failed is answered with neutral steering, so the lockstep goes on."""
        if self._pending is not None:
            self._send(*self._pending, 0.0)

    def _subscribe_inputs(self) -> None:
        self.create_subscription(
            JointState,
            itf.relative(itf.ESTIMATE),
            self.guarded(self._on_estimate),
            itf.STREAM_QOS,
            raw=True,
        )

    def on_params_changed(self, old, new) -> None:
        if new.control == old.control:
            return
        # raises ConfigError (change rejected) if not designable
        sup = ctl.Supervisor(new, schedule=self.schedule)
        # keep the run's state: phase, cycle count, side, guidance
        for attr in ("phase", "cycle", "side", "phase_start", "launch", "recover", "guidance"):
            setattr(sup, attr, getattr(self.sup, attr))
        sup._started = self.sup._started
        self.sup = sup
        self._picks = 0
        self.get_logger().info("control settings changed and applied")

    def _publish_phase(self, phase: str) -> None:
        if phase != self._phase:
            self._phase = Phase(phase)
            self.pub_phase.publish(String(data=self._phase.value))
            self.get_logger().info(f"phase: {phase}")

    def _publish_latched(self, out: ctl.ControlOutput) -> None:
        """The supervisor's reel-in scale and scheduled reel-in speed, each when it changes
        (the rules: kite_gu.ros.latched; the reeling node applies them)."""
        if self._scale.offer(out.reel_in_scale):
            self.pub_scale.publish(Float64(data=float(out.reel_in_scale)))
        if self._speed.offer(out.reel_in_speed):
            self.pub_speed.publish(Float64(data=float(out.reel_in_speed)))

    def _on_estimate(self, data: bytes) -> None:
        self.fed(itf.ESTIMATE)
        self._pending = fastmsg.read_stamp(data)  # answered neutral if the step fails
        r = codecs.ESTIMATE_READER.read(data)
        if r is None:
            return self._on_estimate_slow(data)
        sec, nsec, _, p, v, a = r
        self._control(sec, nsec, codecs.estimate_from_arrays(sec + nsec * 1e-9, p, v, a))

    def _on_estimate_slow(self, data: bytes) -> None:
        """Anything the fast reader does not take: the full decoder and the checks."""
        try:
            msg = deserialize_message(data, JointState)
        except Exception:  # noqa: BLE001 - whatever the decoder refuses is malformed
            msg = None
        est = codecs.estimate_from_message(msg) if msg is not None else None
        if est is None:
            self.count("rejected_estimates")
            self.diag_message = "rejected a malformed estimate"
            if msg is not None:
                self._send(msg.header.stamp.sec, msg.header.stamp.nanosec, 0.0)
            else:
                stamp = fastmsg.read_stamp(data)
                if stamp is not None:
                    self._send(*stamp, 0.0)
            return
        self._control(msg.header.stamp.sec, msg.header.stamp.nanosec, est)

    def _control(self, sec: int, nsec: int, est: Estimate) -> None:
        """One control step: the command stamped ``sec, nsec`` (the estimate's), the state."""
        ns = sec * 1_000_000_000 + nsec
        if ns <= self._last_ns:
            # repeated or going backwards: the supervisor's time never runs back
            self.count("rejected_estimates_not_newer")
            self.diag_message = "rejected an estimate whose stamp is not newer than the last"
            return self._send(sec, nsec, 0.0)
        used = (est.theta, est.phi, est.r, est.theta_dot, est.phi_dot, est.gamma, est.phi_w)
        if any(x in _INFS for x in used) or est.gamma_r in _INFS:
            # an infinite value is never an estimate (NaN means "not known": the supervisor
            # answers it with neutral steering)
            self.count("rejected_estimates_infinite")
            self.diag_message = "rejected an estimate with an infinite value"
            return self._send(sec, nsec, 0.0)
        if any(x != x for x in used):
            # taken (the supervisor answers "not known" with neutral steering), but reported
            self.count("rejected_estimates_unknown_values")
        self._last_ns = ns
        out = self.sup.update(est.t, est)
        self.last = out
        if self.schedule is not None:
            for t, w in self.sup.schedule_log[self._picks :]:
                self.get_logger().info(self.schedule.describe(t, w))
            self._picks = len(self.sup.schedule_log)
        self._last_stamp = (sec, nsec)
        # phase and reel-in scale before the command: the reeling uses them for the next drum
        # sample, which the ground unit publishes only once this command has arrived
        self._publish_phase(out.phase)
        self._publish_latched(out)
        self._send(sec, nsec, out.delta_ref)
        values = codecs.controller_state_values(out)
        self.pub_state.publish(self._state_wire.encode(*fastmsg.split_stamp(est.t), values))
        self.count("commands")
        if out.phase == Phase.SAFE:
            self.diag_level, self.diag_message = WARN, "safe: estimate invalid"
        elif self.diag_level != ERROR:
            self.diag_level, self.diag_message = OK, "ok"

    def _send(self, sec: int, nsec: int, delta_ref: float) -> None:
        if not math.isfinite(delta_ref):
            delta_ref = 0.0
        self.pub_cmd.publish(self._cmd_wire.encode(sec, nsec, (float(delta_ref),)))

    def destroy_node(self) -> None:
        if self._polled_clock is not None:
            self._polled_clock.destroy()
            self._polled_clock = None
        super().destroy_node()

    def diagnostic_values(self) -> dict:
        o = self.last
        if o is None:
            return {"phase": self.sup.phase}
        return {
            "phase": o.phase,
            "mode": o.mode,
            "cycle": o.cycle,
            "delta_ref": o.delta_ref,
            "k1": o.k1,
            "k2": o.k2,
            "reel_in_speed": o.reel_in_speed,
            "reel_in_speed_requested": -self.params.control.reeling.retraction_speed,
        }


def main(args: list[str] | None = None) -> int:
    return run_node(ControllerNode, args)


if __name__ == "__main__":
    sys.exit(main())
