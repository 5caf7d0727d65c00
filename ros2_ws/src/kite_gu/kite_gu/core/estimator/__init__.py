"""State estimator of the ground unit: filtered angles, line length, their rates, velocity
angles and the wind at the wing, from the ground sensors only.

Data flow (one :meth:`Estimator.update` per control step, time stamps as arguments, no clock):

1. Input validation: a sample is used only if all its numbers are finite, its stamp is not
   older than the previous sample of the same input and not later than the update time ``t``.
   Rejected samples never reach a filter; they are listed in :attr:`Estimate.rejected`. An input
   whose last good sample is older than its timeout is *stale*: its health flag is ``False``,
   its outputs are held (not extrapolated) and, if the configuration needs it, ``valid`` is
   ``False``. When samples return after a stale gap, that input's filter restarts from them.
2. Kinematic filters that need no wing parameters (in the spirit of FHBK12): one Kalman filter on
   a constant-acceleration model (white jerk) for each of ``phi``, ``theta`` and ``r``. The line
   length filter fuses the main-drum encoder's length and reel-out speed.
3. Velocity angle ``gamma`` (``eqn:Gamma``) and regularized velocity angle ``gamma_r``
   (``eqn:Gamma_reg``) from the filtered states and the current wind direction estimate.
4. Wind direction and speed at the wing, two ways: from the anemometer (vector low-pass, power
   shear law to the wing height), and from traction-phase line force and position, by a
   sliding-window least-squares fit of the traction force model ``eqn:CWTFmodel``.

Why constant acceleration and not constant velocity: in crosswind figure-eights the angular rates
change sign every few seconds (accelerations of order 0.5 rad/s^2). A constant-velocity filter
tracks a ramp in the rate only with a lag ``~ a / omega_f`` (its bandwidth ``omega_f``), which is
a bias in ``gamma`` exactly in the turns; the constant-acceleration model follows a constant
acceleration without lag, and its white-jerk noise lets the acceleration itself wander. The
price is one more state, which is cheap in closed form (plain floats, no numpy).

References
----------
Zgraggen, Fagiano, Morari, "Automatic Retraction and Full Cycle Operation for a Class of
Airborne Wind Energy Generators", IEEE TCST 2016 (``eqn:Gamma``, ``eqn:Gamma_reg``,
``eqn:CWTFmodel``, ``ssec:Velocity_Angle_Based_Retraction``).
Fagiano, Huynh, Bamieh, Khammash, "On sensor fusion for airborne wind energy systems",
IEEE TCST 2014 (FHBK12): kinematic filters without wing parameters.
Bar-Shalom, Li, Kirubarajan, "Estimation with Applications to Tracking and Navigation", 2001,
sec. 6.2.3: discretized continuous white-noise jerk model.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass
from typing import TypeVar

from ..params import EstimatorParams
from ..records import builder
from ..sensors import Measurements

T = TypeVar("T")

_TWO_PI = 2.0 * math.pi
_G = 9.81
_EPS_T = 1e-9


def _same_float(a: float, b: float) -> bool:
    """``a`` and ``b`` are the same number, bit for bit (``0.0`` is not ``-0.0``)."""
    return a == b and (a != 0.0 or math.copysign(1.0, a) == math.copysign(1.0, b))


# --------------------------------------------------------------------------------------------
# Kinematic filter
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Wind from the traction force
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Estimator
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Estimate:
    """Output of :meth:`Estimator.update` at time ``t`` (SI units, radians).

    Quantities never estimated yet are NaN. Stale inputs hold their last values.

    Attributes
    ----------
    t : float
        time of the estimate [s]
    phi, theta, r : float
        azimuth [rad] in ``(-pi, pi]``, elevation [rad], line length [m]
    phi_dot, theta_dot, r_dot : float
        their rates [rad/s, rad/s, m/s]
    phi_ddot, theta_ddot, r_ddot : float
        their accelerations [rad/s^2, rad/s^2, m/s^2]
    gamma : float
        velocity angle ``eqn:Gamma`` [rad]
    gamma_r : float
        regularized velocity angle ``eqn:Gamma_reg`` with ``phi_w`` and ``c`` [rad]
    c : float
        regularization constant used [1/s]
    phi_w : float
        wind direction (towards) of the selected source [rad]
    phi_w_anemometer, phi_w_traction : float
        wind direction of each method [rad]
    wind_speed_anemometer : float
        anemometer speed extrapolated to the wing height ``r sin(theta)`` [m/s]
    wind_speed_traction : float
        horizontal wind speed at the wing from the traction force model [m/s]
    wind_speed : float
        the wind speed at the wing the ground unit goes by (``wind_speed_source``): the
        traction fit's while it is valid, else the anemometer's [m/s]
    line_force : float
        load-cell force, low-passed with ``force_time_constant`` [N]
    traction_valid : bool
        the traction estimates rest on enough traction data spread over ``phi``
    angles_ok, drums_ok, load_cell_ok, anemometer_ok : bool
        the input delivered a good sample within its timeout
    rejected : tuple of str
        inputs whose sample in this update was rejected (non-finite, out of range, stamp
        backwards or ahead of ``t``); ``"t"`` if the update time itself went backwards
    valid : bool
        angles and drums fresh and the selected wind direction available (plus the anemometer
        when it feeds the automatic ``c``, and the load cell when traction data is expected)
    """

    t: float
    phi: float
    theta: float
    r: float
    phi_dot: float
    theta_dot: float
    r_dot: float
    phi_ddot: float
    theta_ddot: float
    r_ddot: float
    gamma: float
    gamma_r: float
    c: float
    phi_w: float
    phi_w_anemometer: float
    phi_w_traction: float
    wind_speed_anemometer: float
    wind_speed_traction: float
    wind_speed: float
    line_force: float
    traction_valid: bool
    angles_ok: bool
    drums_ok: bool
    load_cell_ok: bool
    anemometer_ok: bool
    rejected: tuple[str, ...]
    valid: bool


_NAN = math.nan
_INF = math.inf
_HALF_PI = 0.5 * math.pi
_make_estimate = builder(Estimate)


class Estimator:
    """Ground-unit state estimator; see the module docstring for the data flow.

    Parameters
    ----------
    params : EstimatorParams, optional

    Examples
    --------
    >>> est = Estimator()
    >>> e = est.update(0.01, measurements, phase_is_traction=True)  # doctest: +SKIP
    """

    def __init__(self, params: EstimatorParams | None = None):
        self.params = params or EstimatorParams()
        p = self.params
        self._var_angle = p.angle_noise_std**2
        self._var_len = p.length_noise_std**2
        self._var_speed = p.speed_noise_std**2
        self._use_traction = p.direction_source == "traction"
        self._auto_direction = p.direction_source == "auto"
        self._speed_source = p.wind_speed_source
        # Settings of update() and _output(), looked up once (the params are frozen).
        self._timeouts = (
            p.line_angle_timeout,
            p.drum_timeout,
            p.load_cell_timeout,
            p.anemometer_timeout,
        )
        self._wind_height = (p.min_height, p.anemometer_height, p.shear_exponent)
        self.reset()

    def reset(self) -> None:
        """Forget all data: filters, wind estimates, stamps, rejection counters."""
        p = self.params
        self.phi_f = CAFilter(p.angle_jerk_psd, p.angle_rate_init_std, p.angle_accel_init_std, True)
        self.theta_f = CAFilter(p.angle_jerk_psd, p.angle_rate_init_std, p.angle_accel_init_std)
        self.r_f = CAFilter(p.length_jerk_psd, p.length_rate_init_std, p.length_accel_init_std)
        self.traction = TractionWindFit(p)
        # last accepted stamp per input (-inf: none yet)
        self._stamp = {
            "angles": -math.inf,
            "drums": -math.inf,
            "load": -math.inf,
            "anem": -math.inf,
        }
        self._wu = self._wv = self._ws = _NAN  # anemometer low-pass: wind vector, speed
        self._force = _NAN  # load-cell low-pass
        self._t = -math.inf
        self.last: Estimate | None = None
        self.rejections = {"angles": 0, "drums": 0, "load_cell": 0, "anemometer": 0, "t": 0}

    # ----------------------------------------------------------------------------------------
    def _reject(self, name: str, rejected: list[str]) -> None:
        rejected.append(name)
        self.rejections[name] += 1

    def update(
        self, t: float, measurements: Measurements, phase_is_traction: bool = False
    ) -> Estimate:
        """Fuse the new samples and return the estimate at time ``t``.

        Parameters
        ----------
        t : float
            time of this update [s], same clock as the sample stamps; must not go backwards
            (an update with an earlier ``t`` is rejected and returns the previous estimate).
        measurements : Measurements
            samples that arrived since the last update (``None`` where none).
        phase_is_traction : bool
            the wing flies traction-phase crosswind figure-eights: load cell samples feed the
            traction wind fit (``eqn:CWTFmodel``).

        Returns
        -------
        Estimate
        """
        if not math.isfinite(t):
            raise ValueError(f"update time t must be finite [s], got {t!r}")
        if t < self._t:
            self.rejections["t"] += 1
            if self.last is not None:
                return dataclasses.replace(self.last, rejected=("t",), valid=False)
            t = self._t
        self._t = t
        rejected: list[str] = []
        st = self._stamp
        te = t + _EPS_T
        angle_timeout, drum_timeout, load_timeout, anem_timeout = self._timeouts
        # Each input: the stamp check (finite, not before the previous sample of that input,
        # not after t), then the content check; a failure of either rejects the sample.

        # --- line angles ------------------------------------------------------------------
        la = measurements.line_angles
        if la is not None:
            stamp = la.stamp
            last = st["angles"]
            if stamp == stamp and last < stamp <= te and stamp != _INF:
                ph, th = la.phi, la.theta
                if math.isfinite(ph) and -_HALF_PI <= th <= _HALF_PI:
                    var = self._var_angle
                    if stamp - last > angle_timeout:
                        self.phi_f.start(stamp, math.remainder(ph, _TWO_PI), var)
                        self.theta_f.start(stamp, th, var)
                    else:
                        self.phi_f.predict_update(stamp, ph, var)
                        self.theta_f.predict_update(stamp, th, var)
                    st["angles"] = stamp
                else:
                    self._reject("angles", rejected)
            else:
                self._reject("angles", rejected)

        # --- main drum ----------------------------------------------------------------------
        dr = measurements.drums
        if dr is not None:
            stamp = dr.stamp
            last = st["drums"]
            if stamp == stamp and last < stamp <= te and stamp != _INF:
                length, speed = dr.lengths[0], dr.speeds[0]
                if math.isfinite(length) and math.isfinite(speed) and length >= 0.0:
                    rf = self.r_f
                    if stamp - last > drum_timeout:
                        rf.start(stamp, length, self._var_len)
                        rf.update_rate(speed, self._var_speed)
                    else:
                        rf.predict_update_rate(stamp, length, self._var_len, speed, self._var_speed)
                    st["drums"] = stamp
                else:
                    self._reject("drums", rejected)
            else:
                self._reject("drums", rejected)

        angles_ok = t - st["angles"] <= angle_timeout
        drums_ok = t - st["drums"] <= drum_timeout

        # --- load cell -> traction fit ------------------------------------------------------
        lc = measurements.load_cell
        if lc is not None:
            stamp = lc.stamp
            if stamp == stamp and st["load"] < stamp <= te and stamp != _INF:
                if math.isfinite(lc.force):
                    if stamp - st["load"] > load_timeout or self._force != self._force:
                        self._force = lc.force
                    else:
                        k = 1.0 - math.exp(-(stamp - st["load"]) / self.params.force_time_constant)
                        self._force += k * (lc.force - self._force)
                    st["load"] = stamp
                    if phase_is_traction and angles_ok and drums_ok:
                        phi, theta = (
                            self.phi_f.value_at(stamp)[0],
                            self.theta_f.value_at(stamp)[0],
                        )
                        r_dot = self.r_f.value_at(stamp)[1]
                        self.traction.add(stamp, phi, theta, r_dot, lc.force)
                else:
                    self._reject("load_cell", rejected)
            else:
                self._reject("load_cell", rejected)
        load_ok = t - st["load"] <= load_timeout

        # --- anemometer ---------------------------------------------------------------------
        an = measurements.anemometer
        if an is not None:
            stamp = an.stamp
            last = st["anem"]
            if stamp == stamp and last < stamp <= te and stamp != _INF:
                if math.isfinite(an.direction) and math.isfinite(an.speed) and an.speed >= 0.0:
                    u = an.speed * math.cos(an.direction)
                    v = an.speed * math.sin(an.direction)
                    if stamp - last > anem_timeout:
                        self._wu, self._wv, self._ws = u, v, an.speed
                    else:
                        k = 1.0 - math.exp(-(stamp - last) / self.params.anemometer_time_constant)
                        self._wu += k * (u - self._wu)
                        self._wv += k * (v - self._wv)
                        self._ws += k * (an.speed - self._ws)
                    st["anem"] = stamp
                else:
                    self._reject("anemometer", rejected)
            else:
                self._reject("anemometer", rejected)
        anem_ok = t - st["anem"] <= anem_timeout

        return self._output(t, phase_is_traction, angles_ok, drums_ok, load_ok, anem_ok, rejected)

    # ----------------------------------------------------------------------------------------
    def _output(
        self,
        t: float,
        traction_phase: bool,
        angles_ok: bool,
        drums_ok: bool,
        load_ok: bool,
        anem_ok: bool,
        rejected: list[str],
    ) -> Estimate:
        p = self.params
        pf, tf, rf = self.phi_f, self.theta_f, self.r_f
        if pf.started:
            # Stale: hold the last state rather than extrapolate a constant acceleration.
            t_ang = t if angles_ok else pf.t
            # value_at() inline where the filter is already at t_ang (the usual case)
            if t_ang - pf.t <= 0.0:
                phi, phi_dot, phi_ddot = pf.x, pf.v, pf.a
            else:
                phi, phi_dot, phi_ddot = pf.value_at(t_ang)
            if t_ang - tf.t <= 0.0:
                theta, theta_dot, theta_ddot = tf.x, tf.v, tf.a
            else:
                theta, theta_dot, theta_ddot = tf.value_at(t_ang)
        else:
            phi = phi_dot = phi_ddot = theta = theta_dot = theta_ddot = _NAN
        if rf.started:
            t_r = t if drums_ok else rf.t
            if t_r - rf.t <= 0.0:
                r, r_dot, r_ddot = rf.x, rf.v, rf.a
            else:
                r, r_dot, r_ddot = rf.value_at(t_r)
        else:
            r = r_dot = r_ddot = _NAN

        # Wind from the anemometer (eqn:L_W with a power shear law).
        ws = self._ws
        if ws == ws:
            min_height, anem_height, shear = self._wind_height
            phi_w_an = math.atan2(self._wv, self._wu)
            z = max(r * math.sin(theta), min_height) if r == r and theta == theta else _NAN
            w_an = ws * (z / anem_height) ** shear
        else:
            phi_w_an = w_an = _NAN
        tr = self.traction
        tr_valid = t - tr.fit_t <= tr.params.traction_hold  # tr.valid(t)
        # A stale anemometer's low-passed wind is held for wind_hold (it changes slowly):
        # anemometer_ok says it is stale, the estimate stays usable meanwhile.
        an_held = anem_ok or (ws == ws and t - self._stamp["anem"] <= p.wind_hold)
        if self._use_traction or (self._auto_direction and tr_valid):
            phi_w, dir_ok = tr.phi_w, tr_valid
        else:
            phi_w, dir_ok = phi_w_an, an_held
        # The wind speed at the wing: the traction fit measures it where the wing flies (the
        # anemometer under-reads a sheared wind), the anemometer is there from the start.
        src = self._speed_source
        if src == "traction" or (src == "auto" and tr_valid):
            w_sel, w_ok = tr.speed, tr_valid
        else:
            w_sel, w_ok = w_an, an_held
        if not dir_ok and tr_valid:
            phi_w = tr.phi_w  # fall back to the other source; `valid` still says it is missing
        elif not dir_ok and phi_w_an == phi_w_an:
            phi_w = phi_w_an

        # eqn:Gamma_reg: c fixed, or W / r from the selected source.
        if p.c_fixed > 0.0:
            c, c_ok = p.c_fixed, True
        elif w_ok and w_sel == w_sel and r == r:
            c, c_ok = p.c_scale * w_sel / max(r, 1.0), True
        else:
            c, c_ok = p.c_fallback, False

        ct = math.cos(theta)
        gamma = math.atan2(ct * phi_dot, theta_dot)  # eqn:Gamma
        d = phi - phi_w
        gamma_r = math.atan2(
            ct * phi_dot + c * math.sin(d), theta_dot + c * math.sin(theta) * math.cos(d)
        )  # eqn:Gamma_reg

        valid = (
            angles_ok
            and drums_ok
            and dir_ok
            and c_ok
            and (load_ok or not (traction_phase and self._use_traction))
        )
        # Positional, in field order; _make_estimate is Estimate(...) without the cost of a
        # frozen dataclass's __init__ (kite_gu.core.records).
        est = _make_estimate(
            t,
            phi,
            theta,
            r,
            phi_dot,
            theta_dot,
            r_dot,
            phi_ddot,
            theta_ddot,
            r_ddot,
            gamma,
            gamma_r,
            c,
            phi_w,
            phi_w_an,
            tr.phi_w,
            w_an,
            tr.speed,
            w_sel if w_ok else _NAN,
            self._force,
            tr_valid,
            angles_ok,
            drums_ok,
            load_ok,
            anem_ok,
            tuple(rejected) if rejected else (),
            valid,
        )
        self.last = est
        return est
