"""estimator_node: the ground-unit state estimator (core/estimator/) on the ROS graph.

Subscribes the ground unit's sensor topics and the controller's state; publishes
``/estimator/estimate`` and ``/estimator/wind`` (docs/interfaces.md). One estimator update per
stamp: when the line angles and the drums of the same stamp have both arrived (lockstep
delivers both every period), or, if one stream runs ahead, as soon as a newer stamp shows the
other will not come. The traction-wind fit runs while the controller's phase of the step before
is traction, taken from its stamped ``/controller/state`` (kite_gu.ros.previous_step; before
the first state: traction); in lockstep (parameter ``lockstep``, default ``use_sim_time``) a
stamp waits up to ``estimator.controller_wait_wall`` for that state, so a run is the same run
twice; a controller that stopped answering costs one such wait, then the newest state received
(and the latched ``/controller/phase`` if it came later) is used.
Anemometer samples are queued and fused by the first update at or after their stamp. The
load-cell force travels as ``effort[0]`` of ``/gu/drums`` and enters the update of its stamp
together with the drum encoders.

Malformed messages (wrong joint names or array lengths) are refused, counted and reported on
``/diagnostics``; non-finite values reach the core, which rejects and flags them (the
estimate's ``valid`` and ``*_ok`` flags say so).

Speed (kite_gu.ros.fastmsg, the layouts in kite_gu.ros.codecs): ``/gu/line_angles`` and
``/gu/drums`` are read from their raw bytes when they have the layout sim_node (and any
standard publisher of the same content) sends; anything else is decoded in full and checked by
``interface.check_joint_state`` as before. Both outputs are serialized templates with the stamp
and values patched in place (frame ``gu``), published as bytes: they decode
to the messages ``codecs.estimate_message`` and ``codecs.wind_message`` build.

Start-up in lockstep: the sensor topics are subscribed once
``/estimator/estimate`` is matched to the controller (a subscriber that publishes
``/gu/steering_cmd``), at most 10 s after start (``connect.when_connected``): sim_node waits
for these subscriptions, so the first estimates cannot be lost to discovery.
"""

from __future__ import annotations

import math
import sys
import time

from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from kite_gu.core.estimator import Estimate, Estimator
from kite_gu.core.sensors import (
    AnemometerSample,
    DrumSample,
    LineAngleSample,
    LoadCellSample,
    Measurements,
)
from kite_gu.ros import codecs, connect, fastmsg
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, run_node
from kite_gu.ros.vocab import OK, WARN, Phase

#: stamps waiting for their partner before an incomplete one is estimated anyway
MAX_PENDING = 5

_ANGLES = codecs.LINE_ANGLES_READER
_DRUMS = codecs.DRUMS_READER


class EstimatorNode(KiteNode):
    def __init__(self) -> None:
        super().__init__("estimator_node", itf.PARAM_SECTIONS["estimator_node"])
        self.declare_lockstep()
        self.est = Estimator(self.params.estimator)
        self.phase = Phase.TRACTION
        wait = self.params.estimator.controller_wait_wall if self.lockstep else 0.0
        self.follow = self.follow_controller(wait, lambda: self._pending and self._drain())
        self._pending: dict[int, dict] = {}
        self._pending_wall: dict[int, float] = {}  # wall time the first sample of a stamp came
        self._dropped: set[str] = set()  # streams given up on until their next sample
        self._sync_timer = self.create_timer(
            0.005, self.guarded(self._flush_stale), clock=self.steady
        )
        for topic in (itf.LINE_ANGLES, itf.DRUMS):
            self.watch_input(topic, self.params.estimator.input_timeout_wall)
        self._wind: list[AnemometerSample] = []
        self._last_ns = -1
        self.pub_est = self.create_publisher(JointState, itf.relative(itf.ESTIMATE), itf.STREAM_QOS)
        self.pub_wind = self.create_publisher(
            Vector3Stamped, itf.relative(itf.ESTIMATED_WIND), itf.STREAM_QOS
        )
        self._est_wire = codecs.estimate_wire()  # frame gu, the rejected inputs as bits
        self._wind_wire = codecs.vector_wire("gu")
        self.last: Estimate | None = None
        # in lockstep, the sensor inputs once the estimate reaches the controller
        self._start_timer = connect.when_connected(
            self, self.pub_est, itf.relative(itf.STEERING_CMD), self._subscribe_inputs
        )

    def _subscribe_inputs(self) -> None:
        q, o = itf.STREAM_QOS, itf.SENSOR_QOS_OVERRIDES
        self.create_subscription(
            JointState,
            itf.relative(itf.LINE_ANGLES),
            self.guarded(self._on_angles),
            q,
            raw=True,
            qos_overriding_options=o,
        )
        self.create_subscription(
            JointState,
            itf.relative(itf.DRUMS),
            self.guarded(self._on_drums),
            q,
            raw=True,
            qos_overriding_options=o,
        )
        self.create_subscription(
            Vector3Stamped,
            itf.relative(itf.WIND),
            self.guarded(self._on_wind),
            q,
            qos_overriding_options=o,
        )

    def on_params_changed(self, old, new) -> None:
        if new.estimator != old.estimator:
            self.est = Estimator(new.estimator)  # settings changed: start the filters again
            self.get_logger().info("estimator settings changed: filters restarted")

    # ------------------------------------------------------------------------- inputs
    def _reject(self, topic: str, why: str) -> None:
        self.count(f"rejected_{topic.rsplit('/', 1)[-1]}")  # rejected_line_angles, _drums
        self.diag_message = f"rejected {topic}: {why}"
        self.get_logger().warning(f"rejected {topic}: {why}", throttle_duration_sec=5.0)

    def _decode(self, data: bytes, topic: str) -> JointState | None:
        try:
            return deserialize_message(data, JointState)
        except Exception as exc:  # noqa: BLE001 - whatever the decoder refuses
            self._reject(topic, f"cannot decode: {exc!r}")
            return None

    def _on_wind(self, msg: Vector3Stamped) -> None:
        self._wind.append(codecs.anemometer_sample(msg))
        self.count("wind")

    def _on_angles(self, data: bytes) -> None:
        self.fed(itf.LINE_ANGLES)
        r = _ANGLES.read(data)
        if r is None:
            msg = self._decode(data, itf.LINE_ANGLES)
            if msg is not None:
                self._on_angles_msg(msg)
            return
        sec, nsec, _, p, _, _ = r
        self.count("line_angles")
        t = sec + nsec * 1e-9
        self._add(sec * 1_000_000_000 + nsec, {"angles": LineAngleSample(t, p[0], p[1])})

    def _on_angles_msg(self, msg: JointState) -> None:
        c = itf.check_joint_state(msg, itf.LINE_ANGLE_NAMES, need_position=True)
        if not c.ok:
            return self._reject(itf.LINE_ANGLES, c.error)
        self.count("line_angles")
        ns = itf.stamp_ns(msg.header.stamp)
        self._add(ns, {"angles": LineAngleSample(c.t, c.position[0], c.position[1])})

    def _on_drums(self, data: bytes) -> None:
        self.fed(itf.DRUMS)
        r = _DRUMS.read(data)
        if r is None:
            msg = self._decode(data, itf.DRUMS)
            if msg is not None:
                self._on_drums_msg(msg)
            return
        sec, nsec, _, p, v, e = r
        self.count("drums")
        t = sec + nsec * 1e-9
        entry = {"drums": DrumSample(t, p, v), "load": LoadCellSample(t, e[0])}
        self._add(sec * 1_000_000_000 + nsec, entry)

    def _on_drums_msg(self, msg: JointState) -> None:
        c = itf.check_joint_state(msg, itf.DRUM_NAMES, need_position=True, need_velocity=True)
        if not c.ok:
            return self._reject(itf.DRUMS, c.error)
        self.count("drums")
        ns = itf.stamp_ns(msg.header.stamp)
        entry = {"drums": DrumSample(c.t, tuple(c.position), tuple(c.velocity))}
        if c.effort:  # the main line's load cell; a NaN is refused and flagged by the core
            entry["load"] = LoadCellSample(c.t, c.effort[0])
        self._add(ns, entry)

    # ------------------------------------------------------------------------- updates
    def _add(self, ns: int, samples: dict) -> None:
        """Queue the samples of one message (all of one stamp) and run the due updates."""
        # a stream that was given up on (a dropout) is back with this sample (even a late one:
        # its next samples are waited for again)
        for stream in ("angles", "drums"):
            if stream in samples:
                self._dropped.discard(stream)
        if ns <= self._last_ns:
            self.count("late_samples", len(samples))  # a stamp already estimated: too late
            return
        entry = self._pending.get(ns)
        if entry is None:
            self._pending[ns] = samples
            self._pending_wall[ns] = time.monotonic()
        else:
            entry.update(samples)
        self._drain()

    def _drain(self) -> None:
        """Run the due updates, oldest stamp first.

        An entry is estimated once it has both line angles and drums. Topics are delivered
        independently, so one stream may run a few stamps ahead. An incomplete entry waits for
        its other stream (see _flush_stale), except while that stream is known to have dropped
        out, and at most until MAX_PENDING newer stamps wait behind it. A complete entry waits
        for the controller's step before it (kite_gu.ros.previous_step), in lockstep only.
        """
        while self._pending:
            oldest = min(self._pending)
            entry = self._pending[oldest]
            missing = {"angles", "drums"}.difference(entry)
            crowded = len(self._pending) > MAX_PENDING
            if not (not missing or missing <= self._dropped or crowded):
                break
            step = self.follow.choose(
                oldest, self._last_ns, self._pending_wall[oldest], time.monotonic(), crowded
            )
            if step is None:
                break
            del self._pending[oldest]
            del self._pending_wall[oldest]
            if missing:
                self.count("incomplete_stamps")
            self._update(oldest, entry, step.phase)

    def _flush_stale(self) -> None:
        """Wall timer: a stamp that waited ``estimator.sync_timeout_wall`` for its other
        stream is estimated with what it has, and that stream counts as dropped out: later
        stamps are estimated as soon as their present stream arrives, until it is back."""
        if not self._pending:
            return
        self._drain()  # a wait for the controller's step may have run out
        now = time.monotonic()
        limit = now - self.params.estimator.sync_timeout_wall
        while self._pending:
            oldest = min(self._pending)
            if self._pending_wall[oldest] > limit:
                break
            entry = self._pending.pop(oldest)
            del self._pending_wall[oldest]
            self._dropped.update({"angles", "drums"}.difference(entry))
            self.count("incomplete_stamps")
            step = self.follow.choose(oldest, self._last_ns, -math.inf, now, force=True)
            self._update(oldest, entry, step.phase)

    def _update(self, ns: int, entry: dict, phase: Phase) -> None:
        self.phase = phase
        t = ns * 1e-9
        wind = None
        while self._wind and self._wind[0].stamp <= t + 1e-9:
            wind = self._wind.pop(0)  # the newest due sample; older ones are superseded
        meas = Measurements(entry.get("angles"), entry.get("drums"), entry.get("load"), wind)
        e = self.est.update(t, meas, self.phase == Phase.TRACTION)
        self._last_ns = max(self._last_ns, ns)
        self.last = e
        sec, nsec = fastmsg.split_stamp(e.t)
        self.pub_est.publish(self._est_wire.encode(sec, nsec, *codecs.estimate_arrays(e)))
        sec, nsec = fastmsg.split_stamp(t)
        self.pub_wind.publish(self._wind_wire.encode(sec, nsec, codecs.estimated_wind(e)))
        self.count("updates")
        if not e.valid:
            self.count("invalid_estimates")

    def diagnostic_values(self) -> dict:
        e = self.last
        if e is None:
            return {"estimate": "none yet"}
        self.diag_level = OK if e.valid else WARN
        if e.valid:
            self.diag_message = "ok"
        else:
            self.diag_message = "estimate invalid: " + ", ".join(
                k
                for k, ok in (
                    ("angles", e.angles_ok),
                    ("drums", e.drums_ok),
                    ("load cell", e.load_cell_ok),
                    ("anemometer", e.anemometer_ok),
                )
                if not ok
            )
        lost = self.input_lost()
        if lost:
            self.diag_level = WARN
            self.diag_message = "no input for input_timeout_wall: " + ", ".join(lost)
        return {
            "inputs_lost": ", ".join(lost) or "none",
            "t": e.t,
            "valid": e.valid,
            "phi_w": e.phi_w,
            "c": e.c,
            "traction_valid": e.traction_valid,
            "phase": self.phase.value,
            "controller_waits_timed_out": self.follow.timeouts,
            **{f"core_rejected_{k}": v for k, v in self.est.rejections.items()},
        }


def main(args: list[str] | None = None) -> int:
    return run_node(EstimatorNode, args)


if __name__ == "__main__":
    sys.exit(main())
