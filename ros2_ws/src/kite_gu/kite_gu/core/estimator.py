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

from .params import EstimatorParams
from .sensors import Measurements

T = TypeVar("T")

_TWO_PI = 2.0 * math.pi
_G = 9.81
_EPS_T = 1e-9


# --------------------------------------------------------------------------------------------
# Settings
# --------------------------------------------------------------------------------------------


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
    )

    def __init__(
        self, jerk_psd: float, rate_init_std: float, accel_init_std: float, angular: bool = False
    ):
        self.q = jerk_psd
        self.v0 = rate_init_std**2
        self.a0 = accel_init_std**2
        self.angular = angular
        self.t = math.nan  # time of the state; NaN: not started

    @property
    def started(self) -> bool:
        return self.t == self.t

    def start(self, t: float, x: float, var: float) -> None:
        """Start at a measured value ``x`` with variance ``var``, rate and acceleration zero."""
        self.t, self.x, self.v, self.a = t, x, 0.0, 0.0
        self.p00, self.p01, self.p02 = var, 0.0, 0.0
        self.p11, self.p12, self.p22 = self.v0, 0.0, self.a0

    def predict(self, t: float) -> None:
        """Propagate state and covariance to time ``t`` (``t >= self.t``)."""
        dt = t - self.t
        if dt <= 0.0:
            return
        h = 0.5 * dt * dt
        self.x += dt * self.v + h * self.a
        self.v += dt * self.a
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
        self.t = t

    def update_value(self, z: float, var: float) -> None:
        """Measurement update with ``z = x + noise``, noise variance ``var``."""
        p00, p01, p02 = self.p00, self.p01, self.p02
        s = p00 + var
        k0, k1, k2 = p00 / s, p01 / s, p02 / s
        y = z - self.x
        if self.angular:
            y = math.remainder(y, _TWO_PI)
        self.x += k0 * y
        self.v += k1 * y
        self.a += k2 * y
        self.p00 = p00 - k0 * p00
        self.p01 = p01 - k0 * p01
        self.p02 = p02 - k0 * p02
        self.p11 -= k1 * p01
        self.p12 -= k1 * p02
        self.p22 -= k2 * p02
        if self.angular and not -math.pi < self.x <= math.pi:
            self.x = math.remainder(self.x, _TWO_PI)

    def update_rate(self, z: float, var: float) -> None:
        """Measurement update with ``z = x_dot + noise``, noise variance ``var``."""
        p01, p11, p12 = self.p01, self.p11, self.p12
        s = p11 + var
        k0, k1, k2 = p01 / s, p11 / s, p12 / s
        y = z - self.v
        self.x += k0 * y
        self.v += k1 * y
        self.a += k2 * y
        self.p00 -= k0 * p01
        self.p01 -= k0 * p11
        self.p02 -= k0 * p12
        self.p11 = p11 - k1 * p11
        self.p12 = p12 - k1 * p12
        self.p22 -= k2 * p12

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
        p = self.params
        st, ct = math.sin(theta), math.cos(theta)
        cp, sp = math.cos(phi), math.sin(phi)
        y = math.sqrt(max(force + p.gravity_mass * _G * st, 0.0) / self.ccal) + r_dot
        x1, x2 = ct * cp, ct * sp
        s = self._sums
        s[0] += x1 * x1
        s[1] += x1 * x2
        s[2] += x2 * x2
        s[3] += x1 * y
        s[4] += x2 * y
        s[5] += cp
        s[6] += sp
        buf = self._buf
        buf.append((t, x1, x2, y, cp, sp))
        t_old = t - p.traction_window
        while buf[0][0] < t_old:
            _, o1, o2, oy, oc, os_ = buf.popleft()
            s[0] -= o1 * o1
            s[1] -= o1 * o2
            s[2] -= o2 * o2
            s[3] -= o1 * oy
            s[4] -= o2 * oy
            s[5] -= oc
            s[6] -= os_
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
        if n < self.params.traction_min_samples:
            return
        s = self._sums
        resultant = math.hypot(s[5], s[6]) / n
        # Circular standard deviation of phi: handles the wrap at +-pi.
        self.spread = math.sqrt(-2.0 * math.log(min(max(resultant, 1e-300), 1.0)))
        det = s[0] * s[2] - s[1] * s[1]
        if self.spread < self.params.traction_min_phi_spread or not det > 0.0:
            return
        pw = (s[2] * s[3] - s[1] * s[4]) / det
        qw = (s[0] * s[4] - s[1] * s[3]) / det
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
    traction_valid: bool
    angles_ok: bool
    drums_ok: bool
    load_cell_ok: bool
    anemometer_ok: bool
    rejected: tuple[str, ...]
    valid: bool


_NAN = math.nan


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
        self._t = -math.inf
        self.last: Estimate | None = None
        self.rejections = {"angles": 0, "drums": 0, "load_cell": 0, "anemometer": 0, "t": 0}

    # ----------------------------------------------------------------------------------------
    def _accept(self, key: str, name: str, stamp: float, t: float, rejected: list[str]) -> bool:
        """Stamp check of one sample: finite, not before the previous one, not after ``t``."""
        if stamp == stamp and self._stamp[key] < stamp <= t + _EPS_T and stamp != math.inf:
            return True
        rejected.append(name)
        self.rejections[name] += 1
        return False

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
        p = self.params
        rejected: list[str] = []
        st = self._stamp

        # --- line angles ------------------------------------------------------------------
        la = measurements.line_angles
        if la is not None and self._accept("angles", "angles", la.stamp, t, rejected):
            ph, th = la.phi, la.theta
            if math.isfinite(ph) and -0.5 * math.pi <= th <= 0.5 * math.pi:
                if la.stamp - st["angles"] > p.line_angle_timeout:
                    self.phi_f.start(la.stamp, math.remainder(ph, _TWO_PI), self._var_angle)
                    self.theta_f.start(la.stamp, th, self._var_angle)
                else:
                    self.phi_f.predict(la.stamp)
                    self.phi_f.update_value(ph, self._var_angle)
                    self.theta_f.predict(la.stamp)
                    self.theta_f.update_value(th, self._var_angle)
                st["angles"] = la.stamp
            else:
                self._reject("angles", rejected)

        # --- main drum ----------------------------------------------------------------------
        dr = measurements.drums
        if dr is not None and self._accept("drums", "drums", dr.stamp, t, rejected):
            length, speed = dr.lengths[0], dr.speeds[0]
            if math.isfinite(length) and math.isfinite(speed) and length >= 0.0:
                if dr.stamp - st["drums"] > p.drum_timeout:
                    self.r_f.start(dr.stamp, length, self._var_len)
                    self.r_f.update_rate(speed, self._var_speed)
                else:
                    self.r_f.predict(dr.stamp)
                    self.r_f.update_value(length, self._var_len)
                    self.r_f.update_rate(speed, self._var_speed)
                st["drums"] = dr.stamp
            else:
                self._reject("drums", rejected)

        angles_ok = t - st["angles"] <= p.line_angle_timeout
        drums_ok = t - st["drums"] <= p.drum_timeout

        # --- load cell -> traction fit ------------------------------------------------------
        lc = measurements.load_cell
        if lc is not None and self._accept("load", "load_cell", lc.stamp, t, rejected):
            if math.isfinite(lc.force):
                st["load"] = lc.stamp
                if phase_is_traction and angles_ok and drums_ok:
                    phi, theta = (
                        self.phi_f.value_at(lc.stamp)[0],
                        self.theta_f.value_at(lc.stamp)[0],
                    )
                    r_dot = self.r_f.value_at(lc.stamp)[1]
                    self.traction.add(lc.stamp, phi, theta, r_dot, lc.force)
            else:
                self._reject("load_cell", rejected)
        load_ok = t - st["load"] <= p.load_cell_timeout

        # --- anemometer ---------------------------------------------------------------------
        an = measurements.anemometer
        if an is not None:
            last = st["anem"]
            if self._accept("anem", "anemometer", an.stamp, t, rejected):
                if math.isfinite(an.direction) and math.isfinite(an.speed) and an.speed >= 0.0:
                    u = an.speed * math.cos(an.direction)
                    v = an.speed * math.sin(an.direction)
                    if an.stamp - last > p.anemometer_timeout:
                        self._wu, self._wv, self._ws = u, v, an.speed
                    else:
                        k = 1.0 - math.exp(-(an.stamp - last) / p.anemometer_time_constant)
                        self._wu += k * (u - self._wu)
                        self._wv += k * (v - self._wv)
                        self._ws += k * (an.speed - self._ws)
                    st["anem"] = an.stamp
                else:
                    self._reject("anemometer", rejected)
        anem_ok = t - st["anem"] <= p.anemometer_timeout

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
            phi, phi_dot, phi_ddot = pf.value_at(t_ang)
            theta, theta_dot, theta_ddot = tf.value_at(t_ang)
        else:
            phi = phi_dot = phi_ddot = theta = theta_dot = theta_ddot = _NAN
        if rf.started:
            r, r_dot, r_ddot = rf.value_at(t if drums_ok else rf.t)
        else:
            r = r_dot = r_ddot = _NAN

        # Wind from the anemometer (eqn:L_W with a power shear law).
        if self._ws == self._ws:
            phi_w_an = math.atan2(self._wv, self._wu)
            z = max(r * math.sin(theta), p.min_height) if r == r and theta == theta else _NAN
            w_an = self._ws * (z / p.anemometer_height) ** p.shear_exponent
        else:
            phi_w_an = w_an = _NAN
        tr = self.traction
        tr_valid = tr.valid(t)
        if self._use_traction:
            phi_w, dir_ok, w_sel, w_ok = tr.phi_w, tr_valid, tr.speed, tr_valid
        else:
            phi_w, dir_ok, w_sel, w_ok = phi_w_an, anem_ok, w_an, anem_ok
        if not dir_ok and tr_valid:
            phi_w = tr.phi_w  # fall back to the other source; `valid` still says it is missing
        elif not dir_ok and phi_w_an == phi_w_an:
            phi_w = phi_w_an

        # eqn:Gamma_reg: c fixed, or W / r from the selected source.
        if p.c_fixed > 0.0:
            c, c_ok = p.c_fixed, True
        elif w_ok and w_sel == w_sel and r == r:
            c, c_ok = w_sel / max(r, 1.0), True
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
        est = Estimate(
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
            tr_valid,
            angles_ok,
            drums_ok,
            load_ok,
            anem_ok,
            tuple(rejected),
            valid,
        )
        self.last = est
        return est
