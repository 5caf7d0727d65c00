"""sim_node: the simulated ground unit and kite (core/simulator.py) on the ROS graph.

Publishes ``/clock``, the ground-unit samples ``/gu/line_angles``, ``/gu/drums``, ``/gu/wind``
and the truth ``/sim/kite_odom``, ``/sim/wind`` (at ``sim.viewer_rate``), ``/sim/state``;
takes ``/gu/steering_cmd`` and ``/gu/main_drum_cmd`` (docs/interfaces.md). The step period is
``dt = 1 / control.rate`` (read from the parameter file, not a ROS parameter of this node).

Time
    sim_node owns ``/clock`` and never uses sim time itself: start-up waits and deadlines are
    wall-clock (steady) times. Step ``k`` is stamped ``t_k = k * dt`` in whole nanoseconds
    (``k * round(1e9 dt)``), so ``/clock`` advances by exactly the same number of nanoseconds
    each step. Samples fall due only at step ends, so every sample carries the stamp of its
    step.

Start-up
    Both modes first wait (wall, at most ``sim.startup_timeout``) until each command topic has
    a publisher, ``/gu/line_angles`` and ``/gu/drums`` each have a matched subscriber, and every
    subscriber the graph shows on a topic of this node is matched by its publisher (so the
    first samples are not lost to discovery). After the timeout it starts anyway, with a
    warning.

Commands and stepping
    The acceptance of the commands (source, freshness, latency) and the lockstep state
    machine below are :mod:`kite_gu.ros.lockstep` (plain Python, wall times as arguments);
    this node decodes the commands of both topics in one callback, hands them over, steps the
    simulator and publishes.

Lockstep (``sim.mode: lockstep``)
    At start it publishes ``/clock = 0`` and the truth at ``t = 0``, then integrates the first
    period at once with the commands the in-process runner starts with (``delta_ref = 0``,
    torque ``control.reeling.torque_min``): there are no samples at ``t = 0`` for anyone to
    answer (the sensors' first samples fall at ``t = dt``). From ``k = 1`` on each step
    publishes ``/clock = t_k``, the samples due at ``t_k`` and the truth, then waits for
    ``/gu/steering_cmd`` **and** ``/gu/main_drum_cmd`` stamped ``t_k`` (integer nanoseconds);
    a step without a ``/gu/drums`` sample does not wait for ``/gu/main_drum_cmd`` (nothing to
    answer), one without drums and line angles waits for neither.
    The second of them steps the simulator at once, inside its callback, and publishes step
    ``k + 1``; no sleeping in the loop. A wall timer checks the deadline: when
    ``sim.lockstep_deadline`` has passed since step ``k`` was published, the step goes on with
    the last valid command received on each topic that did not answer (any stamp), counting
    ``missed_deadlines`` and ``missed_<topic>``. Commands with other stamps do not count for
    the handshake (``late_commands``) but become the last commands received, if they are
    newer than the last applied command of their topic and not after the last published
    step; a command stamped at or before the last applied one (repeated, going backwards) or
    after the last step is dropped (``stale_<topic>``, ``future_commands``).

Real time (``sim.mode: realtime``)
    A wall timer with period ``dt / sim.realtime_factor`` steps the simulator with the latest
    valid commands; it never waits. A step's truth topics (``/sim/state`` and the viewer
    topics) go out at the start of the next period, before it is integrated, not right after
    the samples: while the estimator, controller and reeling answer, the ground unit's
    process keeps off the two cores (control latency p50 about 0.3 ms lower,
    docs/benchmarks.md). Their stamps are the step's, so a bag reads the same; the truth of
    the last step is published when the run ends, not if the process is stopped first.

A malformed command (wrong joint names or array lengths, a non-finite value) is rejected,
counted (``rejected_commands``, ``rejected_<topic>``) and never applied. Stepping stops when
``sim.duration > 0`` is reached (after publishing the step at ``t = duration``) or when the
simulator ends the run (crash: an error is logged, ``/diagnostics`` goes to ERROR with the
reason at once); the node stays up. Same seed and parameters give the same truth stream in
lockstep, as the commands of each step are the ones computed for that step.

Speed: building rclpy messages costs more than a physics step, so the outgoing messages are
CDR templates with the stamp and the float64 fields patched in place (published as bytes),
and the commands are read straight from their CDR bytes; anything the fast parser does not
take goes through the full decoder and ``interface.check_joint_state``, which also words the
reason for a rejection (both in kite_gu.ros.codecs).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from kite_gu.core.errors import ConfigError, SimulationEnded
from kite_gu.core.faults import FaultInjector
from kite_gu.core.params import SystemParams
from kite_gu.core.sensors import Measurements
from kite_gu.core.simulator import Commands, Simulator, Truth
from kite_gu.ros import codecs, lockstep
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, run_node
from kite_gu.ros.vocab import ERROR, OK, WARN

SECTIONS = itf.PARAM_SECTIONS["sim_node"]
#: Parameters that may change while the node runs; everything else is read at start.
RUNTIME_PARAMS = ("lockstep_deadline", "realtime_factor", "duration", "viewer_rate")
_POLL = 0.05  # [s] wall period of the start-up / deadline checks (at most)
_NAN = math.nan


@dataclass(frozen=True)
class _CommandTopic:
    """A command topic: its name, its key in kite_gu.ros.lockstep and the diagnostics, its
    joint names, and which array holds the value (0 position, 2 effort)."""

    topic: str
    key: str
    names: tuple[str, ...]
    which: int


COMMANDS = (
    _CommandTopic(itf.STEERING_CMD, lockstep.STEERING, itf.STEERING_NAMES, 0),
    _CommandTopic(itf.MAIN_DRUM_CMD, lockstep.MAIN_DRUM, itf.MAIN_DRUM_NAMES, 2),
)


class SimNode(KiteNode):
    """The simulator as a node (see the module docstring for the protocol)."""

    def __init__(self) -> None:
        super().__init__("sim_node", SECTIONS)
        p = self.params
        self.mode = p.sim.mode
        self.dt = 1.0 / p.control.rate
        self.dt_ns = int(round(self.dt * 1e9))
        self.viewer_every = _viewer_every(p)
        self.r_drum = p.main_drum.radius
        self.sim = Simulator(p)
        # injected faults (sim.faults, docs/faults.md): the samples the controllers get and the
        # commands the actuators act on; the truth topics stay true
        self.faults = FaultInjector(p.sim.faults, p.actuator.delta_max)
        self.faults_active: list[str] = []
        self.wall = Clock(clock_type=ClockType.STEADY_TIME)

        # --- publishers
        q = itf.STREAM_QOS
        self.pub_clock = self.create_publisher(ClockMsg, itf.CLOCK, itf.CLOCK_QOS)
        self.pub_angles = self.create_publisher(JointState, itf.relative(itf.LINE_ANGLES), q)
        self.pub_drums = self.create_publisher(JointState, itf.relative(itf.DRUMS), q)
        self.pub_wind = self.create_publisher(Vector3Stamped, itf.relative(itf.WIND), q)
        self.pub_odom = self.create_publisher(Odometry, itf.relative(itf.SIM_ODOM), q)
        self.pub_sim_wind = self.create_publisher(Vector3Stamped, itf.relative(itf.SIM_WIND), q)
        self.pub_state = self.create_publisher(JointState, itf.relative(itf.SIM_STATE), q)
        # CDR templates patched in place (kite_gu.ros.codecs): building messages costs more
        # than the physics of a step
        self.w_clock = codecs.clock_wire()
        self.w_angles = codecs.line_angles_wire()
        self.w_drums = codecs.drums_wire()
        self.w_wind = codecs.vector_wire("gu")
        self.w_odom = codecs.odom_wire()
        self.w_sim_wind = codecs.vector_wire("gu")
        self.w_state = codecs.sim_state_wire()
        self.force = _NAN  # last load-cell sample [N]

        # --- commands and stepping: the protocol is kite_gu.ros.lockstep's, without ROS
        self.lock = lockstep.Lockstep(
            self.mode,
            self.dt_ns,
            0.0,
            float(p.control.reeling.torque_min),
            p.sim.command_source_timeout,
            self.count,
        )
        for spec in COMMANDS:
            self.create_subscription(
                JointState,
                itf.relative(spec.topic),
                self.guarded(self._command_callback(spec)),
                itf.STREAM_QOS,
                raw=True,
            )
        self.t_wall_start = time.monotonic()
        self.startup_warning = ""
        self.command_publishers_warning = ""
        self.step_timer = None
        self._deferred: tuple | None = None  # real time: the truth of the last step, unsent
        self.check_timer = self.create_timer(
            self._check_period(p), self.guarded(self._on_check), clock=self.wall
        )
        self.get_logger().info(
            f"{self.mode} at {p.control.rate:g} Hz (dt {self.dt:g} s), seed {p.sim.seed}; "
            f"waiting up to {p.sim.startup_timeout:g} s for the command publishers"
        )

    # ---------------------------------------------------------------------------- params
    @staticmethod
    def _check_period(p: SystemParams) -> float:
        return min(_POLL, max(1e-3, 0.2 * p.sim.lockstep_deadline))

    def on_params_changed(self, old: SystemParams, new: SystemParams) -> None:
        for section in SECTIONS:
            a, b = getattr(old, section), getattr(new, section)
            if a == b:
                continue
            if section != "sim":
                raise ConfigError(f"sim_node: {section}.* is read at start only")
            for f in a.__dataclass_fields__:
                if getattr(a, f) != getattr(b, f) and f not in RUNTIME_PARAMS:
                    raise ConfigError(f"sim_node: sim.{f} is read at start only")
        if new.sim.lockstep_deadline != old.sim.lockstep_deadline:
            self.check_timer.timer_period_ns = int(self._check_period(new) * 1e9)
        if new.sim.realtime_factor != old.sim.realtime_factor and self.step_timer is not None:
            self.step_timer.timer_period_ns = int(self.dt / new.sim.realtime_factor * 1e9)
        self.viewer_every = _viewer_every(new)

    # -------------------------------------------------------------------------- commands
    def _reject(self, topic: str, why: str) -> None:
        self.count("rejected_commands")
        self.count(f"rejected_{topic}")
        self.diag_message = f"rejected {topic}: {why}"
        self.get_logger().warning(f"rejected {topic}: {why}", throttle_duration_sec=1.0)

    def _command_callback(self, spec: _CommandTopic):
        def on_command(data: bytes) -> None:
            self._on_command(spec, data)

        on_command.__name__ = f"_on_command[{spec.key}]"
        return on_command

    def _on_command(self, spec: _CommandTopic, data: bytes) -> None:
        """A command on either topic: decoded (a malformed one is rejected), accepted or not
        by the lockstep logic; the second answer of a lockstep step steps at once."""
        cmd = codecs.decode_command(data, spec.names, spec.which)
        if isinstance(cmd, str):
            return self._reject(spec.key, cmd)
        v = self.lock.command(spec.key, cmd.ns, cmd.value, cmd.source, time.monotonic())
        if v.log:
            if v.log_throttled:
                self.get_logger().warning(v.log, throttle_duration_sec=1.0)
            else:
                self.get_logger().warning(v.log)
        if v.message:
            self.diag_message = v.message
        if v.step_complete:
            self._lockstep_advance()

    # ------------------------------------------------------------------------------ loop
    def _ready(self) -> tuple[bool, str]:
        """Whether the graph is ready to start, else what is missing."""
        missing = [
            t
            for t in (itf.STEERING_CMD, itf.MAIN_DRUM_CMD)
            if self.count_publishers(itf.relative(t)) < 1
        ]
        if missing:
            return False, "no publisher on " + ", ".join(missing)
        for pub in (self.pub_angles, self.pub_drums):
            if pub.get_subscription_count() < 1:
                return False, f"no subscriber on {pub.topic_name}"
        clocks = self.params.sim.startup_clock_subscribers  # e.g. monitor, controller
        if self.pub_clock.get_subscription_count() < clocks:
            return False, f"fewer than {clocks} matched subscribers on {self.pub_clock.topic_name}"
        want = self.params.sim.startup_subscribers  # e.g. estimator, reeling and recorder
        if self.pub_drums.get_subscription_count() < want:
            return False, f"fewer than {want} subscribers on {self.pub_drums.topic_name}"
        pubs = (
            self.pub_clock,
            self.pub_angles,
            self.pub_drums,
            self.pub_wind,
            self.pub_odom,
            self.pub_sim_wind,
            self.pub_state,
        )
        for pub in pubs:
            if pub.get_subscription_count() < self.count_subscribers(pub.topic_name):
                return False, f"subscribers on {pub.topic_name} not matched yet"
            # A recorder is expected (startup_subscribers counts it): it subscribes to every
            # topic, so none may start without a subscriber or its first samples are lost.
            if want > 0 and pub.get_subscription_count() < 1:
                return False, f"no subscriber on {pub.topic_name} yet"
        return True, ""

    def _on_check(self) -> None:
        """Wall timer: start-up, and the lockstep deadline."""
        now = time.monotonic()
        if self.lock.state == lockstep.WAITING:
            ok, why = self._ready()
            if not ok:
                if now - self.t_wall_start < self.params.sim.startup_timeout:
                    return
                self.startup_warning = why
                self.get_logger().warning(
                    f"starting after sim.startup_timeout = {self.params.sim.startup_timeout:g} s:"
                    f" {why}"
                )
            self._start()
        elif self.lock.deadline_passed(now):
            self._lockstep_advance()

    def _start(self) -> None:
        self.lock.start(time.monotonic())
        self.get_logger().info("starting")
        self._publish(self.sim.truth, None)  # t = 0: /clock and the truth
        if self.mode == lockstep.LOCKSTEP:
            self._lockstep_advance()  # the first period with the default commands
        else:
            period = self.dt / self.params.sim.realtime_factor
            self.step_timer = self.create_timer(
                period, self.guarded(self._realtime_step), clock=self.wall
            )

    def _lockstep_advance(self) -> None:
        self.lock.advance(self._step, time.monotonic, self.params.sim.lockstep_deadline)

    def _realtime_step(self) -> None:
        self._publish_deferred_truth()
        commands = self.lock.realtime_commands()
        if commands is not None:
            self._step(*commands)

    def _step(self, delta_ref: float, torque: float) -> bool:
        """Integrate one period and publish step ``k + 1``; whether to go on."""
        if self.faults.faults:
            t = self.lock.t_k_ns * 1e-9
            delta_ref, torque = self.faults.commands(t, delta_ref, torque)
            self._report_faults(t + self.dt)
        try:
            truth, meas = self.sim.step(Commands(delta_ref, torque), self.dt)
        except SimulationEnded as exc:
            self._end(exc.reason, crashed=True)
            return False
        if self.faults.faults:
            meas = self.faults.measurements(meas)
        # only samples that are published can be answered (kite_gu.ros.lockstep)
        self.lock.stepped(meas.line_angles is not None, meas.drums is not None)
        self._publish(truth, meas)
        if self.lock.duration_reached(self.params.sim.duration):
            self._end("duration", crashed=False)
            return False
        return True

    def _report_faults(self, t: float) -> None:
        """Log each injected fault as it begins and ends."""
        now = self.faults.active(t)
        if now == self.faults_active:
            return
        for f in now:
            if f not in self.faults_active:
                self.get_logger().warning(f"injected fault begins at t = {t:.2f} s: {f}")
        for f in self.faults_active:
            if f not in now:
                self.get_logger().info(f"injected fault ends at t = {t:.2f} s: {f}")
        self.faults_active = now

    def _end(self, reason: str, crashed: bool) -> None:
        self._publish_deferred_truth()
        self.lock.end(reason, crashed, time.monotonic())
        if self.step_timer is not None:
            self.step_timer.cancel()
        t, k = self.lock.t_k_ns * 1e-9, self.lock.k
        if crashed:
            self.diag_level = ERROR
            self.diag_message = f"simulation ended: {reason}"
            self.get_logger().error(
                f"simulation ended after t = {t:.3f} s (step {k}): {reason}; not stepping"
            )
        else:
            self.diag_message = f"done: sim.duration = {t:g} s reached"
            self.get_logger().info(f"sim.duration reached at t = {t:.3f} s (step {k})")
        self._publish_diagnostics()

    # --------------------------------------------------------------------------- publish
    def _publish(self, tr: Truth, meas: Measurements | None) -> None:
        """``/clock``, the samples due and the truth of step ``k``."""
        sec, nsec = divmod(self.lock.t_k_ns, 1_000_000_000)
        self.pub_clock.publish(self.w_clock.encode(sec, nsec))
        if meas is not None:  # in the order of interface.SENSOR_ORDER
            if meas.load_cell is not None:
                self.force = meas.load_cell.force
            s = meas.line_angles
            if s is not None:
                self.pub_angles.publish(self.w_angles.encode(sec, nsec, (s.phi, s.theta)))
            s = meas.anemometer
            if s is not None:
                self.pub_wind.publish(self.w_wind.encode(sec, nsec, s.velocity()))
            s = meas.drums
            if s is not None:
                effort = (self.force, _NAN, _NAN)
                self.pub_drums.publish(self.w_drums.encode(sec, nsec, s.lengths, s.speeds, effort))
            self.lock.samples_sent(time.monotonic())
        if self.step_timer is not None and meas is not None:
            self._deferred = (tr, sec, nsec, self.lock.k)  # real time: the next period's
        else:
            self._publish_truth(tr, sec, nsec, self.lock.k)

    def _publish_truth(self, tr: Truth, sec: int, nsec: int, k: int) -> None:
        """``/sim/state`` and the viewer topics (at ``sim.viewer_rate``) of step ``k``."""
        if k % self.viewer_every == 0:
            self.pub_odom.publish(self.w_odom.encode(sec, nsec, tr.position, tr.velocity))
            self.pub_sim_wind.publish(self.w_sim_wind.encode(sec, nsec, tr.wind_at_kite))
        position, rates = codecs.sim_state_values(tr, self.r_drum)
        self.pub_state.publish(self.w_state.encode(sec, nsec, position, rates))

    def _publish_deferred_truth(self) -> None:
        if self._deferred is not None:
            deferred, self._deferred = self._deferred, None
            self._publish_truth(*deferred)

    # ------------------------------------------------------------------------ diagnostics
    def _check_command_publishers(self) -> None:
        """More than one publisher on a command topic: say which, by node name and the
        writer's GID as the graph gives them (WARN). The commands themselves are told apart by
        their source tag: rclpy's message info carries no publisher GID."""
        for topic in (itf.STEERING_CMD, itf.MAIN_DRUM_CMD):
            infos = self.get_publishers_info_by_topic(itf.relative(topic))
            if len(infos) > 1:
                nodes = sorted(
                    f"{i.node_namespace.rstrip('/')}/{i.node_name} (gid "
                    f"{bytes(i.endpoint_gid).hex('.')})"
                    for i in infos
                )
                name = self.resolve_topic_name(itf.relative(topic))
                self.command_publishers_warning = (
                    f"{len(infos)} publishers on {name}: {', '.join(nodes)}"
                )
                return
        self.command_publishers_warning = ""

    def _publish_diagnostics(self) -> None:
        self._check_command_publishers()
        if self.command_publishers_warning:
            self.get_logger().warning(self.command_publishers_warning, throttle_duration_sec=5.0)
        if self.lock.state == lockstep.ENDED and self.lock.crashed:
            self.diag_level = ERROR
        elif (
            self.startup_warning
            or self.command_publishers_warning
            or self.counters.keys() & {"missed_deadlines", "rejected_commands", "callback_errors"}
        ):
            self.diag_level = WARN
            if self.diag_message == "ok" and self.command_publishers_warning:
                self.diag_message = self.command_publishers_warning
            if self.diag_message == "ok" and self.startup_warning:
                self.diag_message = f"started without: {self.startup_warning}"
        else:
            self.diag_level = OK
        super()._publish_diagnostics()

    def real_time_factor(self) -> float:
        """Sim seconds per wall second since stepping began (NaN before)."""
        return self.lock.real_time_factor(time.monotonic())

    def diagnostic_values(self) -> dict:
        lock = self.lock
        values = {
            "mode": self.mode,
            "state": lock.state,
            "steps": lock.k,
            "sim_time": lock.t_k_ns * 1e-9,
            "real_time_factor": self.real_time_factor(),
            "ended": lock.ended,
            "faults_active": ", ".join(self.faults_active) or "none",
            "faults_configured": len(self.faults.faults),
            "command_sources": lock.command_sources(),
            "command_publishers": self.command_publishers_warning or "one per topic",
        }
        for key in ("missed_deadlines", "rejected_commands"):
            values.setdefault(key, self.counters.get(key, 0))
        for topic in lockstep.TOPICS:
            tracker = lock.gates[topic].latency
            lat = tracker.summary()
            values[f"latency_{topic}_p50_ms"] = lat["p50_ms"]
            values[f"latency_{topic}_p99_ms"] = lat["p99_ms"]
            values[f"latency_{topic}_max_ms"] = lat["max_ms"]
            values[f"latency_{topic}_samples"] = tracker.count
        return values


def _viewer_every(p) -> int:
    """Publish the viewer topics every this many steps (``sim.viewer_rate``)."""
    if p.sim.viewer_rate <= 0.0:
        return 1
    return max(1, round(p.control.rate / p.sim.viewer_rate))


def main(args: list[str] | None = None) -> int:
    return run_node(SimNode, args)


if __name__ == "__main__":
    sys.exit(main())
