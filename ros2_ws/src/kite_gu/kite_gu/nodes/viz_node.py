"""viz_node: the live 3D view of the ground unit as ``visualization_msgs/MarkerArray``.

Subscribes ``/estimator/estimate`` (line angles, length, rates, wind direction and speed),
``/controller/state`` (the active target, theta_ref) and ``/controller/phase``; publishes
``/viz/markers`` in frame ``gu`` (the ground frame G, z up) at most ``rate`` times per second
of the estimate's stamps, each array stamped with the estimate it shows:

- ``tether``: the line from the ground unit to the wing (LINE_STRIP);
- ``wing``: the wing (SPHERE) and ``heading``: its direction of flight (ARROW);
- ``wind``: the estimated wind, ending at the ground unit (ARROW);
- ``window_border``: the border of the wind window at the line length (LINE_STRIP);
- ``target``: the controller's active target point (SPHERE; deleted while there is none);
- ``theta_ref``: the retraction's reference elevation across the window (LINE_STRIP);
- ``phase``: the phase and the cycle as text above the ground unit (TEXT_VIEW_FACING).

Only what the ground unit knows is drawn (:mod:`kite_gu.core.view`), so the node serves a
hardware ground unit as it serves the simulator.

Parameters (read at start): ``rate`` [Hz of stamp time] (default 10), ``wind_arrow_scale``
[m per m/s] (default 2), ``line_width`` [m] (default 0.3).
"""

from __future__ import annotations

import math
import sys

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, String
from visualization_msgs.msg import Marker, MarkerArray

from kite_gu.core import view
from kite_gu.ros import interface as itf
from kite_gu.ros.node_base import KiteNode, declare, read_only_guard, run_node

NAME = "viz_node"
FRAME = "gu"
"""the ground frame G: x at azimuth 0, y at azimuth pi/2, z up, origin at the ground unit"""

_EST = {n: i for i, n in enumerate(itf.ESTIMATE_NAMES)}
_CTL = {n: i for i, n in enumerate(itf.CONTROLLER_NAMES)}
_COLORS = {
    "tether": (0.9, 0.9, 0.9, 1.0),
    "wing": (1.0, 0.45, 0.1, 1.0),
    "heading": (1.0, 0.8, 0.2, 1.0),
    "wind": (0.3, 0.6, 1.0, 1.0),
    "window_border": (0.5, 0.5, 0.5, 0.8),
    "target": (0.2, 0.9, 0.3, 1.0),
    "theta_ref": (0.9, 0.2, 0.9, 0.8),
    "phase": (1.0, 1.0, 1.0, 1.0),
}


class VizNode(KiteNode):
    def __init__(self):
        super().__init__(NAME, sections=())
        rate = declare(self, "rate", 10.0, "marker arrays per second of estimate stamps [Hz]")
        self.arrow = declare(self, "wind_arrow_scale", 2.0, "wind arrow length per m/s [m s]")
        self.width = declare(self, "line_width", 0.3, "width of the lines [m]")
        self.add_on_set_parameters_callback(
            read_only_guard({"rate", "wind_arrow_scale", "line_width"})
        )
        for name, value in (("rate", rate), ("wind_arrow_scale", self.arrow)):
            if not (math.isfinite(value) and value > 0):
                raise SystemExit(self._fatal(f"{name} must be > 0, got {value}"))
        if not (math.isfinite(self.width) and self.width > 0):
            raise SystemExit(self._fatal(f"line_width must be > 0 m, got {self.width}"))
        self.period = 1.0 / rate
        self.last_t = -math.inf
        self.state: list[float] | None = None
        self.phase = "unknown"
        self.published = 0
        self.pub = self.create_publisher(MarkerArray, itf.relative(itf.VIZ_MARKERS), itf.VIZ_QOS)
        self.create_subscription(
            JointState, itf.relative(itf.ESTIMATE), self._on_estimate, itf.STREAM_QOS
        )
        self.create_subscription(
            JointState, itf.relative(itf.CONTROLLER_STATE), self._on_state, itf.STREAM_QOS
        )
        self.create_subscription(String, itf.relative(itf.PHASE), self._on_phase, itf.LATCHED_QOS)

    def _on_state(self, msg: JointState) -> None:
        if len(msg.position) == len(itf.CONTROLLER_NAMES):
            self.state = list(msg.position)

    def _on_phase(self, msg: String) -> None:
        self.phase = msg.data

    def _on_estimate(self, msg: JointState) -> None:
        n = len(itf.ESTIMATE_NAMES)
        if len(msg.position) != n or len(msg.velocity) != n:
            return
        t = itf.from_time(msg.header.stamp)
        if self.last_t <= t < self.last_t + self.period - 1e-9:
            return  # (stamps going back, e.g. a replay started again, draw at once)
        pos, vel = msg.position, msg.velocity
        theta, phi, r = pos[_EST["elevation"]], pos[_EST["azimuth"]], pos[_EST["length"]]
        if not all(math.isfinite(x) for x in (theta, phi, r)) or r <= 0:
            return
        self.last_t = t
        rates = tuple(
            v if math.isfinite(v) else 0.0
            for v in (vel[_EST["elevation"]], vel[_EST["azimuth"]], vel[_EST["length"]])
        )
        phi_w = pos[_EST["wind_direction"]]
        phi_w = phi_w if math.isfinite(phi_w) else 0.0
        target = theta_ref = None
        cycle = ""
        if self.state is not None:
            s = self.state
            target = (s[_CTL["target_azimuth"]], s[_CTL["target_elevation"]])
            theta_ref = s[_CTL["theta_ref"]] if self.phase == "retraction" else None
            cycle = f"  cycle {int(s[_CTL['cycle']]) + 1}"
        sc = view.scene(
            theta, phi, r, rates, phi_w, pos[_EST["wind_speed_anemometer"]],
            target, theta_ref, self.arrow,
        )  # fmt: skip
        self.pub.publish(self._markers(msg.header.stamp, sc, f"{self.phase}{cycle}", r))
        self.published += 1

    def _markers(self, stamp, sc: view.Scene, text: str, r: float) -> MarkerArray:
        w = self.width
        out = [
            self._marker(stamp, "tether", Marker.LINE_STRIP, [(0.0, 0.0, 0.0), sc.wing], (w,) * 3),
            self._marker(stamp, "wing", Marker.SPHERE, None, (2.0, 2.0, 2.0), at=sc.wing),
            self._marker(
                stamp,
                "heading",
                Marker.ARROW,
                [sc.wing, sc.wing + 6.0 * sc.heading],
                (2 * w, 4 * w, 4 * w),
            ),
            self._marker(
                stamp, "wind", Marker.ARROW, [sc.wind_from, sc.wind_to], (4 * w, 8 * w, 8 * w)
            ),
            self._marker(stamp, "window_border", Marker.LINE_STRIP, sc.border, (w,) * 3),
            self._marker(
                stamp,
                "phase",
                Marker.TEXT_VIEW_FACING,
                None,
                (1, 1, 4.0),
                at=(0.0, 0.0, 0.15 * r + 5.0),
                text=text,
            ),  # fmt: skip
        ]
        if sc.target is not None:
            out.append(self._marker(stamp, "target", Marker.SPHERE, None, (3,) * 3, at=sc.target))
        else:
            out.append(self._marker(stamp, "target", None, None, (1,) * 3))
        if sc.theta_ref is not None:
            out.append(self._marker(stamp, "theta_ref", Marker.LINE_STRIP, sc.theta_ref, (w,) * 3))
        else:
            out.append(self._marker(stamp, "theta_ref", None, None, (1,) * 3))
        return MarkerArray(markers=out)

    def _marker(self, stamp, ns, kind, points, scale, at=(0.0, 0.0, 0.0), text=""):
        """One marker of namespace ``ns`` (id 0); ``kind`` None: DELETE it."""
        m = Marker()
        m.header.stamp = stamp
        m.header.frame_id = FRAME
        m.ns = ns
        m.id = 0
        if kind is None:
            m.action = Marker.DELETE
            return m
        m.type = kind
        m.action = Marker.ADD
        m.pose.position = Point(x=float(at[0]), y=float(at[1]), z=float(at[2]))
        m.pose.orientation.w = 1.0
        m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
        m.color = ColorRGBA(**dict(zip("rgba", _COLORS[ns], strict=True)))
        m.lifetime = Duration(sec=0, nanosec=0)
        if points is not None:
            m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points]
        m.text = text
        return m

    def diagnostic_values(self) -> dict:
        return {"published": self.published, "phase": self.phase, "last_stamp": self.last_t}


def main(args: list[str] | None = None) -> int:
    return run_node(VizNode, args)


if __name__ == "__main__":
    sys.exit(main())
