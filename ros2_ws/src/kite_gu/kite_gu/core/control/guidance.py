"""Steering geometry of the laws: angles wrapped to ``(-pi, pi]``, the bearing to a target point
(FaZg13), the sign of a side (mirror convention), and the traction's two target points
switched with memory (:class:`TargetGuidance`).
"""

from __future__ import annotations

import math

from ..errors import ConfigError

_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi


def wrap(a: float) -> float:
    """Angle wrapped to ``(-pi, pi]``."""
    return a - _TWO_PI * math.floor((a + math.pi) / _TWO_PI) if not -math.pi < a <= math.pi else a


def bearing(theta: float, phi: float, theta_t: float, phi_t: float) -> float:
    """Velocity angle that points from ``(theta, phi)`` at the target ``(theta_t, phi_t)``
    (FaZg13): ``atan2((phi_t - phi) cos(theta), theta_t - theta)`` [rad]."""
    return math.atan2(wrap(phi_t - phi) * math.cos(theta), theta_t - theta)


def side_sign(side: str) -> float:
    if side == "left":
        return 1.0
    if side == "right":
        return -1.0
    raise ConfigError(f"side must be 'left' or 'right', got {side!r}")


class TargetGuidance:
    """Bearing to one of two targets about the wind direction, switched with memory (FaZg13).

    ``target`` is ``+1`` for ``P2 = (phi_W + dphi, theta_t)`` and ``-1`` for ``P1``. A switch
    starts a turn whose sign is that of the new target (``+1``: ``gamma`` increasing through 0,
    i.e. upwards when coming from ``gamma < 0``); the error keeps that sign until the heading is
    within 90 deg of the reference.
    """

    def __init__(self) -> None:
        self.target = 1.0
        self.turn = 0.0

    def reset(self, phi_rel: float, gamma: float) -> None:
        """Start towards the target the wing is not already past, turning upwards."""
        self.target = -1.0 if phi_rel > 0.0 else 1.0
        self.turn = 0.0

    def update(self, phi_rel: float, dphi: float) -> bool:
        """Switch if the wing passed the active target's azimuth; True on a switch."""
        if self.target > 0.0 and phi_rel > dphi:
            self.target, self.turn = -1.0, -1.0
            return True
        if self.target < 0.0 and phi_rel < -dphi:
            self.target, self.turn = 1.0, 1.0
            return True
        return False

    def error(self, gamma_ref: float, gamma: float) -> float:
        """``gamma_ref - gamma``: wrapped, but with the sign of a turn in progress."""
        e = wrap(gamma_ref - gamma)
        if self.turn != 0.0:
            if e * self.turn < 0.0:
                e += self.turn * _TWO_PI
            if abs(e) < _HALF_PI:
                self.turn = 0.0
        return e
