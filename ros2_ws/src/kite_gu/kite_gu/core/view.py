"""What the live view draws, in the ground frame G (frame ``gu``: x at azimuth 0, y at azimuth
pi/2, z up; ``eqn:WingPos``), from what the ground unit knows: the estimate (line angles and
length, their rates, the wind direction and speed) and the controller's state (the active
target, theta_ref, the phase). Never from the simulator's state, so the same view serves a
hardware ground unit. Plain numbers; :mod:`kite_gu.nodes.viz_node` makes markers of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .frames import wing_position


@dataclass(frozen=True)
class Scene:
    """The geometry of one view update [m, in G]."""

    wing: np.ndarray
    """wing position (3,)"""
    heading: np.ndarray
    """unit vector of the wing's velocity in G (3,); zero when it is not moving"""
    wind_from: np.ndarray
    """start of the wind arrow (3,), on the ground upwind of the ground unit"""
    wind_to: np.ndarray
    """end of the wind arrow (3,): at the ground unit, pointing where the wind blows"""
    border: np.ndarray
    """(n, 3) the border of the wind window at the line length: the half circle of points at
    90 degrees from the wind direction, from the ground on one side over the zenith to the
    other"""
    target: np.ndarray | None
    """the active target point at the line length (3,), None if there is none"""
    theta_ref: np.ndarray | None
    """(n, 3) the retraction's reference elevation at the line length across the window,
    None if no reference is set"""


def wing_velocity(theta: float, phi: float, r: float, theta_dot, phi_dot, r_dot) -> np.ndarray:
    """The wing's velocity in G [m/s] from the line angles, the length and their rates:
    ``r_dot e_r + r theta_dot e_theta + r cos(theta) phi_dot e_phi``."""
    ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(phi), math.sin(phi)
    e_r = np.array([cp * ct, sp * ct, st])
    e_theta = np.array([-cp * st, -sp * st, ct])
    e_phi = np.array([-sp, cp, 0.0])
    return r_dot * e_r + r * theta_dot * e_theta + r * ct * phi_dot * e_phi


def border(phi_w: float, r: float, n: int = 37) -> np.ndarray:
    """``n`` points of the wind window's border at radius ``r`` [m] for the wind towards
    ``phi_w`` [rad]: the unit vectors perpendicular to the wind, above the ground."""
    side = np.array([math.cos(phi_w + 0.5 * math.pi), math.sin(phi_w + 0.5 * math.pi), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    s = np.linspace(0.0, math.pi, n)
    return r * (np.outer(np.cos(s), side) + np.outer(np.sin(s), up))


def elevation_arc(theta: float, phi_w: float, r: float, n: int = 37) -> np.ndarray:
    """``n`` points at elevation ``theta`` and radius ``r`` across the wind window,
    from ``phi_w - pi/2`` to ``phi_w + pi/2``."""
    return np.array(
        [wing_position(theta, p, r) for p in np.linspace(-0.5, 0.5, n) * math.pi + phi_w]
    )


def scene(
    theta: float,
    phi: float,
    r: float,
    rates: tuple[float, float, float],
    phi_w: float,
    wind_speed: float,
    target: tuple[float, float] | None = None,
    theta_ref: float | None = None,
    arrow_per_wind: float = 2.0,
) -> Scene:
    """The scene of one update: line angles ``theta``, ``phi`` [rad] and length ``r`` [m],
    ``rates`` = (theta_dot, phi_dot, r_dot), the estimated wind direction ``phi_w`` [rad] and
    speed [m/s] (a NaN speed draws a unit arrow), the active target (azimuth, elevation)
    [rad] and theta_ref [rad] if set (NaN or None: none). The wind arrow is
    ``arrow_per_wind`` metres per m/s long."""
    p = wing_position(theta, phi, r)
    v = wing_velocity(theta, phi, r, *rates)
    speed = float(np.linalg.norm(v))
    heading = v / speed if speed > 1e-9 else np.zeros(3)
    w = wind_speed if math.isfinite(wind_speed) and wind_speed > 0 else 1.0 / arrow_per_wind
    direction = np.array([math.cos(phi_w), math.sin(phi_w), 0.0])
    wind_to = np.zeros(3)
    wind_from = wind_to - arrow_per_wind * w * direction
    tgt = None
    if target is not None and all(math.isfinite(x) for x in target):
        tgt = wing_position(target[1], target[0], r)
    ref = None
    if theta_ref is not None and math.isfinite(theta_ref):
        ref = elevation_arc(theta_ref, phi_w, r)
    return Scene(p, heading, wind_from, wind_to, border(phi_w, r), tgt, ref)
