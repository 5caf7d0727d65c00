"""Kinematic filter of the estimator: a Kalman filter on a constant-acceleration model with white
jerk (:class:`CAFilter`), one each for ``phi``, ``theta`` and ``r`` (in the spirit of FHBK12: no
wing parameters). Why constant acceleration: see :mod:`kite_gu.core.estimator`.
"""

from __future__ import annotations

import math

_TWO_PI = 2.0 * math.pi


def _same_float(a: float, b: float) -> bool:
    """``a`` and ``b`` are the same number, bit for bit (``0.0`` is not ``-0.0``)."""
    return a == b and (a != 0.0 or math.copysign(1.0, a) == math.copysign(1.0, b))


class CAFilter:
    """Kalman filter on a constant-acceleration model ``[x, x_dot, x_ddot]`` with white jerk.

    The process noise is the exact discretization of a continuous white jerk of spectral density
    ``q`` over the step ``dt`` (Bar-Shalom et al., sec. 6.2.3)::

        Q = q [[dt^5/20, dt^4/8, dt^3/6], [dt^4/8, dt^3/3, dt^2/2], [dt^3/6, dt^2/2, dt]]

    so any (variable) sample interval is handled. Plain floats: the 3x3 algebra in closed form
    is several times faster than numpy for one filter.

    The covariance and the gains do not depend on the data. With a constant sample interval
    and noise the covariance settles, within a few hundred samples, on a fixed point *in floating
    point*: a cycle (prediction and update) returns it bit for bit. :meth:`predict_update` and
    :meth:`predict_update_rate` notice that and then reuse the gains of that cycle (``_memo``)
    as long as the interval and the noise variances stay the same; the state is updated with
    exactly the numbers the full computation would give. Every other method that changes the
    covariance drops the memo.

    Parameters
    ----------
    jerk_psd : float
        ``q`` [unit^2/s^5]
    rate_init_std, accel_init_std : float
        initial std of rate and acceleration when the filter starts from a measurement.
    angular : bool
        The state is an angle: innovations and the state are wrapped to ``(-pi, pi]``.
    """

    __slots__ = (
        "q",
        "v0",
        "a0",
        "angular",
        "t",
        "x",
        "v",
        "a",
        "p00",
        "p01",
        "p02",
        "p11",
        "p12",
        "p22",
        "_memo",
    )

    def __init__(
        self, jerk_psd: float, rate_init_std: float, accel_init_std: float, angular: bool = False
    ):
        self.q = jerk_psd
        self.v0 = rate_init_std**2
        self.a0 = accel_init_std**2
        self.angular = angular
        self.t = math.nan  # time of the state; NaN: not started
        self._memo: tuple | None = None

    @property
    def started(self) -> bool:
        return self.t == self.t

    def start(self, t: float, x: float, var: float) -> None:
        """Start at a measured value ``x`` with variance ``var``, rate and acceleration zero."""
        self.t, self.x, self.v, self.a = t, x, 0.0, 0.0
        self.p00, self.p01, self.p02 = var, 0.0, 0.0
        self.p11, self.p12, self.p22 = self.v0, 0.0, self.a0
        self._memo = None

    # --- covariance: P <- F P F^T + Q, and the gain of each kind of measurement --------------
    def _cov(self) -> tuple[float, float, float, float, float, float]:
        return self.p00, self.p01, self.p02, self.p11, self.p12, self.p22

    def _predict_cov(self, dt: float, h: float) -> None:
        p00, p01, p02 = self.p00, self.p01, self.p02
        p11, p12, p22 = self.p11, self.p12, self.p22
        # F P F^T with F = [[1, dt, h], [0, 1, dt], [0, 0, 1]], row by row.
        r00 = p00 + dt * p01 + h * p02
        r01 = p01 + dt * p11 + h * p12
        r02 = p02 + dt * p12 + h * p22
        r11 = p11 + dt * p12
        r12 = p12 + dt * p22
        q = self.q
        dt2 = dt * dt
        dt3 = dt2 * dt
        self.p00 = r00 + dt * r01 + h * r02 + q * dt3 * dt2 / 20.0
        self.p01 = r01 + dt * r02 + q * dt2 * dt2 / 8.0
        self.p02 = r02 + q * dt3 / 6.0
        self.p11 = r11 + dt * r12 + q * dt3 / 3.0
        self.p12 = r12 + q * h
        self.p22 = p22 + q * dt

    def _value_gain(self, var: float) -> tuple[float, float, float]:
        """Gain of ``z = x + noise`` (variance ``var``); updates the covariance."""
        p00, p01, p02 = self.p00, self.p01, self.p02
        s = p00 + var
        k0, k1, k2 = p00 / s, p01 / s, p02 / s
        self.p00 = p00 - k0 * p00
        self.p01 = p01 - k0 * p01
        self.p02 = p02 - k0 * p02
        self.p11 -= k1 * p01
        self.p12 -= k1 * p02
        self.p22 -= k2 * p02
        return k0, k1, k2

    def _rate_gain(self, var: float) -> tuple[float, float, float]:
        """Gain of ``z = x_dot + noise`` (variance ``var``); updates the covariance."""
        p01, p11, p12 = self.p01, self.p11, self.p12
        s = p11 + var
        k0, k1, k2 = p01 / s, p11 / s, p12 / s
        self.p00 -= k0 * p01
        self.p01 -= k0 * p11
        self.p02 -= k0 * p12
        self.p11 = p11 - k1 * p11
        self.p12 = p12 - k1 * p12
        self.p22 -= k2 * p12
        return k0, k1, k2

    # --- state ---------------------------------------------------------------------------------
    def _correct_value(self, z: float, k0: float, k1: float, k2: float) -> None:
        y = z - self.x
        if self.angular:
            y = math.remainder(y, _TWO_PI)
        self.x += k0 * y
        self.v += k1 * y
        self.a += k2 * y
        if self.angular and not -math.pi < self.x <= math.pi:
            self.x = math.remainder(self.x, _TWO_PI)

    def _correct_rate(self, z: float, k0: float, k1: float, k2: float) -> None:
        y = z - self.v
        self.x += k0 * y
        self.v += k1 * y
        self.a += k2 * y

    def predict(self, t: float) -> None:
        """Propagate state and covariance to time ``t`` (``t >= self.t``)."""
        dt = t - self.t
        if dt <= 0.0:
            return
        self._memo = None
        h = 0.5 * dt * dt
        self.x += dt * self.v + h * self.a
        self.v += dt * self.a
        self._predict_cov(dt, h)
        self.t = t

    def update_value(self, z: float, var: float) -> None:
        """Measurement update with ``z = x + noise``, noise variance ``var``."""
        self._memo = None
        self._correct_value(z, *self._value_gain(var))

    def update_rate(self, z: float, var: float) -> None:
        """Measurement update with ``z = x_dot + noise``, noise variance ``var``."""
        self._memo = None
        self._correct_rate(z, *self._rate_gain(var))

    # --- one sample: prediction and update(s), with the memo ---------------------------------
    def _cycle(self, dt: float, var: float, var_rate: float | None) -> tuple:
        """Covariance part of one sample: ``(h, value gain[, rate gain])``; notes a fixed
        point in ``_memo``."""
        before = self._cov()
        h = 0.5 * dt * dt
        if not dt <= 0.0:  # as predict(): NaN goes through
            self._predict_cov(dt, h)
        gains = (h, *self._value_gain(var))
        if var_rate is not None:
            gains += self._rate_gain(var_rate)
        # Positive dt and variances: equal (==) later ones are the same numbers bit for bit.
        fixed = (
            dt > 0.0
            and var > 0.0
            and (var_rate is None or var_rate > 0.0)
            and all(map(_same_float, before, self._cov()))
        )
        self._memo = (dt, var, var_rate, gains) if fixed else None
        return gains

    def predict_update(self, t: float, z: float, var: float) -> None:
        """:meth:`predict` to ``t``, then :meth:`update_value` with ``z``, ``var``."""
        dt = t - self.t
        memo = self._memo
        if memo is not None and memo[0] == dt and memo[1] == var and memo[2] is None:
            h, k0, k1, k2 = memo[3]
        else:
            h, k0, k1, k2 = self._cycle(dt, var, None)
        # The state part of predict() and update_value(), inline (this runs every sample).
        x, v, a = self.x, self.v, self.a
        if not dt <= 0.0:
            x += dt * v + h * a
            v += dt * a
            self.t = t
        y = z - x
        if self.angular:
            y = math.remainder(y, _TWO_PI)
            x += k0 * y
            if not -math.pi < x <= math.pi:
                x = math.remainder(x, _TWO_PI)
        else:
            x += k0 * y
        self.x = x
        self.v = v + k1 * y
        self.a = a + k2 * y

    def predict_update_rate(
        self, t: float, z: float, var: float, z_rate: float, var_rate: float
    ) -> None:
        """:meth:`predict` to ``t``, :meth:`update_value` with ``z``, ``var``, then
        :meth:`update_rate` with ``z_rate``, ``var_rate``."""
        dt = t - self.t
        memo = self._memo
        if memo is not None and memo[0] == dt and memo[1] == var and memo[2] == var_rate:
            h, k0, k1, k2, j0, j1, j2 = memo[3]
        else:
            h, k0, k1, k2, j0, j1, j2 = self._cycle(dt, var, var_rate)
        x, v, a = self.x, self.v, self.a
        if not dt <= 0.0:
            x += dt * v + h * a
            v += dt * a
            self.t = t
        y = z - x
        if self.angular:
            y = math.remainder(y, _TWO_PI)
            x += k0 * y
            if not -math.pi < x <= math.pi:
                x = math.remainder(x, _TWO_PI)
        else:
            x += k0 * y
        v += k1 * y
        a += k2 * y
        y = z_rate - v
        self.x = x + j0 * y
        self.v = v + j1 * y
        self.a = a + j2 * y

    def value_at(self, t: float) -> tuple[float, float, float]:
        """``(x, x_dot, x_ddot)`` extrapolated to ``t`` without changing the filter."""
        dt = t - self.t
        if dt <= 0.0:
            return self.x, self.v, self.a
        x = self.x + dt * self.v + 0.5 * dt * dt * self.a
        if self.angular:
            x = math.remainder(x, _TWO_PI)
        return x, self.v + dt * self.a, self.a
