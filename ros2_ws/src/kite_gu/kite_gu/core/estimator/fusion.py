"""The estimator itself: :class:`Estimator` (input validation, the filters' updates, the
anemometer and load-cell low-passes, the choice of wind source, the velocity angles
``eqn:Gamma`` and ``eqn:Gamma_reg``) and its output :class:`Estimate`. The data flow is described
in :mod:`kite_gu.core.estimator`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..params import EstimatorParams
from ..records import builder
from ..sensors import Measurements
from .filters import CAFilter
from .traction_wind import TractionWindFit

_TWO_PI = 2.0 * math.pi
_EPS_T = 1e-9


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
    """Ground-unit state estimator; see :mod:`kite_gu.core.estimator` for the data flow.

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
