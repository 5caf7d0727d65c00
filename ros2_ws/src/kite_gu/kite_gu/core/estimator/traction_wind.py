"""Wind direction and speed at the wing from traction-phase line force and position: a
sliding-window least-squares fit of the traction force model ``eqn:CWTFmodel``
(:class:`TractionWindFit`).
"""

from __future__ import annotations

import math
from collections import deque

from ..params import EstimatorParams

_G = 9.81


class TractionWindFit:
    """Wind direction and speed at the wing from traction-phase line force and position.

    Model (``eqn:CWTFmodel`` with ``W^r = W cos(theta) cos(phi - phi_W)``, horizontal wind):
    ``sqrt((F + m_g g sin(theta)) / Ccal) + r_dot = p cos(theta) cos(phi) + q cos(theta) sin(phi)``
    with ``p = W cos(phi_W)``, ``q = W sin(phi_W)``. That is linear in ``(p, q)``: least squares
    over a sliding time window gives ``phi_W = atan2(q, p)`` and ``W = hypot(p, q)`` (the
    reference group's approach: sliding-window least squares on ``|W_a^r|``). The weight
    ``m_g g sin(theta)`` is the radial share of gravity that the line carries in addition to the
    aerodynamic traction.

    Assumptions: crosswind flight at a roughly constant efficiency (traction phase only; the
    model overestimates the force in the turns and is wrong in retraction), horizontal wind
    uniform over the window, and motion across the wind: the two regressors are separable only
    if ``phi`` spreads around ``phi_W``. With ``r_dot`` small the direction does not depend on
    ``Ccal`` (it scales ``p`` and ``q`` alike); the speed scales with ``1/sqrt(Ccal)``.

    Running sums make each sample O(1); they are recomputed from the window now and then so that
    rounding does not accumulate.
    """

    def __init__(self, params: EstimatorParams):
        self.params = params
        self.ccal = params.traction_coefficient()
        self._weight = params.gravity_mass * _G  # m_g g
        self._window = params.traction_window
        self._min_samples = params.traction_min_samples
        self._min_spread = params.traction_min_phi_spread
        self.reset()

    def reset(self) -> None:
        self._buf: deque[tuple[float, float, float, float, float, float]] = deque()
        self._sums = [0.0] * 7  # s11, s12, s22, s1y, s2y, sum cos(phi), sum sin(phi)
        self._pushes = 0
        self.phi_w = math.nan
        self.speed = math.nan
        self.fit_t = math.nan  # time of the last traction sample of a valid fit
        self.spread = 0.0

    def add(self, t: float, phi: float, theta: float, r_dot: float, force: float) -> None:
        """Add one traction-phase sample (filtered states at the load cell's stamp)."""
        st, ct = math.sin(theta), math.cos(theta)
        cp, sp = math.cos(phi), math.sin(phi)
        y = math.sqrt(max(force + self._weight * st, 0.0) / self.ccal) + r_dot
        x1, x2 = ct * cp, ct * sp
        s11, s12, s22, s1y, s2y, sc, ss = self._sums
        s11 += x1 * x1
        s12 += x1 * x2
        s22 += x2 * x2
        s1y += x1 * y
        s2y += x2 * y
        sc += cp
        ss += sp
        buf = self._buf
        buf.append((t, x1, x2, y, cp, sp))
        t_old = t - self._window
        while buf[0][0] < t_old:
            _, o1, o2, oy, oc, os_ = buf.popleft()
            s11 -= o1 * o1
            s12 -= o1 * o2
            s22 -= o2 * o2
            s1y -= o1 * oy
            s2y -= o2 * oy
            sc -= oc
            ss -= os_
        self._sums = [s11, s12, s22, s1y, s2y, sc, ss]
        self._pushes += 1
        if self._pushes >= 4096:
            self._resum()
        self._solve(t)

    def _resum(self) -> None:
        s = [0.0] * 7
        for _, x1, x2, y, cp, sp in self._buf:
            s[0] += x1 * x1
            s[1] += x1 * x2
            s[2] += x2 * x2
            s[3] += x1 * y
            s[4] += x2 * y
            s[5] += cp
            s[6] += sp
        self._sums = s
        self._pushes = 0

    def _solve(self, t: float) -> None:
        n = len(self._buf)
        if n < self._min_samples:
            return
        s11, s12, s22, s1y, s2y, sc, ss = self._sums
        resultant = math.hypot(sc, ss) / n
        # Circular standard deviation of phi: handles the wrap at +-pi.
        self.spread = math.sqrt(-2.0 * math.log(min(max(resultant, 1e-300), 1.0)))
        det = s11 * s22 - s12 * s12
        if self.spread < self._min_spread or not det > 0.0:
            return
        pw = (s22 * s1y - s12 * s2y) / det
        qw = (s11 * s2y - s12 * s1y) / det
        self.phi_w = math.atan2(qw, pw)
        self.speed = math.hypot(pw, qw)
        self.fit_t = t

    def valid(self, t: float) -> bool:
        """A fit exists and its last traction data is at most ``traction_hold`` old."""
        return t - self.fit_t <= self.params.traction_hold
