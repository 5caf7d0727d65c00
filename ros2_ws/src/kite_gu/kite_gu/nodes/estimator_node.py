"""estimator_node: the ground-unit state estimator (core/estimator.py) on the ROS graph.

Subscribes the ground unit's sensor topics and the phase; publishes ``/estimator/estimate``
and ``/estimator/wind`` (docs/interfaces.md). One estimator update per stamp: when the line
angles and the drums of the same stamp have both arrived (lockstep delivers both every
period), or, if one stream runs ahead, as soon as a newer stamp shows the other will not come.
Anemometer samples are queued and fused by the first update at or after their stamp. The
load-cell force travels as ``effort[0]`` of ``/gu/drums``.

Malformed messages (wrong joint names or array lengths) are refused, counted and reported on
``/diagnostics``; non-finite values reach the core, which rejects and flags them (the
estimate's ``valid`` and ``*_ok`` flags say so).
"""

from __future__ import annotations

import math
import sys

from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from kite_gu.core.estimator import Estimate, Estimator
from kite_gu.core.sensors import (
    AnemometerSample,
    DrumSample,
    LineAngleSample,
    LoadCellSample,
    Measurements,
)
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, run_node


def estimate_message(e: Estimate) -> JointState:
    """``/estimator/estimate`` of an :class:`Estimate` (names ``interface.ESTIMATE_NAMES``)."""
    nan = math.nan
    flags = (e.valid, e.traction_valid, e.angles_ok, e.drums_ok, e.load_cell_ok, e.anemometer_ok)
    position = [
        e.phi,
        e.theta,
        e.r,
        e.gamma,
        e.gamma_r,
        e.c,
        e.phi_w,
        e.phi_w_anemometer,
        e.phi_w_traction,
        e.wind_speed_anemometer,
        e.wind_speed_traction,
        *(1.0 if f else 0.0 for f in flags),
    ]
    n = len(itf.ESTIMATE_NAMES)
    velocity = [e.phi_dot, e.theta_dot, e.r_dot] + [nan] * (n - 3)
    effort = [e.phi_ddot, e.theta_ddot, e.r_ddot] + [nan] * (n - 3)
    msg = itf.joint_state(e.t, itf.ESTIMATE_NAMES, position, velocity, effort)
    msg.header.frame_id = ",".join(e.rejected)
    return msg


def estimate_from_message(msg: JointState) -> Estimate | None:
    """Inverse of :func:`estimate_message`; ``None`` if the message is malformed."""
    c = itf.check_joint_state(
        msg, itf.ESTIMATE_NAMES, need_position=True, need_velocity=True, need_effort=True
    )
    if not c.ok:
        return None
    p, v, a = c.position, c.velocity, c.effort
    rejected = tuple(x for x in msg.header.frame_id.split(",") if x)
    return Estimate(
        c.t,
        p[0],
        p[1],
        p[2],
        v[0],
        v[1],
        v[2],
        a[0],
        a[1],
        a[2],
        p[3],
        p[4],
        p[5],
        p[6],
        p[7],
        p[8],
        p[9],
        p[10],
        p[12] > 0.5,
        p[13] > 0.5,
        p[14] > 0.5,
        p[15] > 0.5,
        p[16] > 0.5,
        rejected,
        p[11] > 0.5,
    )


#: stamps waiting for their partner before an incomplete one is estimated anyway
MAX_PENDING = 5


class EstimatorNode(KiteNode):
    def __init__(self) -> None:
        super().__init__("estimator_node", ("estimator",))
        self.est = Estimator(self.params.estimator)
        self.phase = "traction"
        self._pending: dict[int, dict] = {}
        self._wind: list[AnemometerSample] = []
        self._last_ns = -1
        self.pub_est = self.create_publisher(JointState, itf.ESTIMATE, itf.STREAM_QOS)
        self.pub_wind = self.create_publisher(Vector3Stamped, itf.ESTIMATED_WIND, itf.STREAM_QOS)
        q = itf.STREAM_QOS
        self.create_subscription(JointState, itf.LINE_ANGLES, self.guarded(self._on_angles), q)
        self.create_subscription(JointState, itf.DRUMS, self.guarded(self._on_drums), q)
        self.create_subscription(Vector3Stamped, itf.WIND, self.guarded(self._on_wind), q)
        self.create_subscription(String, itf.PHASE, self.guarded(self._on_phase), itf.LATCHED_QOS)
        self.last: Estimate | None = None

    def on_params_changed(self, old, new) -> None:
        if new.estimator != old.estimator:
            self.est = Estimator(new.estimator)  # settings changed: start the filters again
            self.get_logger().info("estimator settings changed: filters restarted")

    # ------------------------------------------------------------------------- inputs
    def _reject(self, topic: str, why: str) -> None:
        self.count(f"rejected {topic}")
        self.diag_message = f"rejected {topic}: {why}"
        self.get_logger().warning(f"rejected {topic}: {why}", throttle_duration_sec=5.0)

    def _on_phase(self, msg: String) -> None:
        self.phase = msg.data

    def _on_wind(self, msg: Vector3Stamped) -> None:
        t = itf.from_time(msg.header.stamp)
        u, v = msg.vector.x, msg.vector.y
        self._wind.append(AnemometerSample(t, math.hypot(u, v), math.atan2(v, u)))
        self.count("wind")

    def _on_angles(self, msg: JointState) -> None:
        c = itf.check_joint_state(msg, itf.LINE_ANGLE_NAMES, need_position=True)
        if not c.ok:
            return self._reject(itf.LINE_ANGLES, c.error)
        self.count("line_angles")
        ns = itf.stamp_ns(msg.header.stamp)
        self._add(ns, "angles", LineAngleSample(c.t, c.position[0], c.position[1]))

    def _on_drums(self, msg: JointState) -> None:
        c = itf.check_joint_state(msg, itf.DRUM_NAMES, need_position=True, need_velocity=True)
        if not c.ok:
            return self._reject(itf.DRUMS, c.error)
        self.count("drums")
        ns = itf.stamp_ns(msg.header.stamp)
        entry = {"drums": DrumSample(c.t, tuple(c.position), tuple(c.velocity))}
        if c.effort:  # the main line's load cell; a NaN is refused and flagged by the core
            entry["load"] = LoadCellSample(c.t, c.effort[0])
        for k, v in entry.items():
            self._add(ns, k, v)

    # ------------------------------------------------------------------------- updates
    def _add(self, ns: int, key: str, sample) -> None:
        if ns <= self._last_ns:
            self.count("late_samples")  # a stamp already estimated: too late to use
            return
        self._pending.setdefault(ns, {})[key] = sample
        # An entry is estimated once it has both line angles and drums. Topics are delivered
        # independently, so one stream may run a few stamps ahead; an incomplete entry is
        # flushed only when MAX_PENDING newer stamps wait behind it (a stream has dropped out).
        while self._pending:
            oldest = min(self._pending)
            entry = self._pending[oldest]
            if ("angles" in entry and "drums" in entry) or len(self._pending) > MAX_PENDING:
                del self._pending[oldest]
                self._update(oldest, entry)
            else:
                break

    def _update(self, ns: int, entry: dict) -> None:
        t = ns * 1e-9
        wind = None
        while self._wind and self._wind[0].stamp <= t + 1e-9:
            wind = self._wind.pop(0)  # the newest due sample; older ones are superseded
        meas = Measurements(entry.get("angles"), entry.get("drums"), entry.get("load"), wind)
        e = self.est.update(t, meas, self.phase == "traction")
        self._last_ns = max(self._last_ns, ns)
        self.last = e
        self.pub_est.publish(estimate_message(e))
        w = Vector3Stamped()
        w.header.stamp = itf.to_time(t)
        w.header.frame_id = "gu"
        speed = e.wind_speed_traction if e.phi_w == e.phi_w_traction else e.wind_speed_anemometer
        w.vector.x = speed * math.cos(e.phi_w)
        w.vector.y = speed * math.sin(e.phi_w)
        self.pub_wind.publish(w)
        self.count("updates")
        if not e.valid:
            self.count("invalid_estimates")

    def diagnostic_values(self) -> dict:
        e = self.last
        if e is None:
            return {"estimate": "none yet"}
        self.diag_level = 0 if e.valid else 1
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
        return {
            "t": e.t,
            "valid": e.valid,
            "phi_w": e.phi_w,
            "c": e.c,
            "traction_valid": e.traction_valid,
            **{f"core rejected {k}": v for k, v in self.est.rejections.items()},
        }


def main(args: list[str] | None = None) -> int:
    return run_node(EstimatorNode, args)


if __name__ == "__main__":
    sys.exit(main())
