"""Traction, transition and retraction controllers and the phase supervisor.

Pure functions of the estimate and time (no clock, no ROS). One :class:`Supervisor.update` per
control period returns the steering reference, the phase and the controller internals that a
bag needs to explain every decision (:class:`ControlOutput`).

Controllers (``sec:Automatic_Retraction``, ``tab:control_params_Ctrl``):

* **Traction** (FaZg13 as used in ``sec:results``): two target points symmetric about the
  estimated wind direction, switched with memory when the wing passes them; the reference is
  the bearing to the active target and ``delta_ref = K_c (gamma_ref - gamma)``, saturated. After
  a switch the wing must turn *upwards* (through ``gamma = 0``): the error keeps the sign of the
  turn until the wing heads within 90 deg of the new target, which flies the up-loop
  figure-eights of ``fig:GeneralSystem``. Outside turns the error is wrapped to ``(-pi, pi]``.
* **Transition**: the same law with one target at the border of the wind window, fed back on
  the regularized velocity angle (the wing slows down there); the supervisor ramps the reel-in
  up with the wing's angle from the wind (``reel_in_scale``), so the wing stays near a static
  position on its way out, and hands over at the border (docs/control.md).
* **Retraction, velocity angle** (``eqn:GA_Ref_Retract``, ``eqn:VelocityAngleCtrlLaw``):
  ``gamma_r_ref = sat(K_theta (theta_ref - theta) + pi/2)``, ``delta_ref = K_c (gamma_r_ref -
  gamma_r)``; mirrored on the right side.
* **Retraction, elevation** (``eqn:K_statefeedback``): ``delta_ref = delta_eq - K x'`` with
  ``x' = [theta_ref - theta, -theta_dot]`` and ``K > 0`` in this model's sign (docs/control.md);
  ``delta_eq`` from the equilibrium solver, scheduled over the line length.

Mirror convention: on the right side (``s = -1``) azimuths, velocity angles and steering change
sign, so one law serves both sides.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from . import robust
from .equilibrium import NoEquilibrium, steering_for_elevation
from .errors import ConfigError
from .estimator import Estimate
from .params import ControlParams, RetractionParams, SystemParams
from .records import builder

_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi

# Phases (also the text published on /controller/phase).
TRACTION = "traction"
TRANSITION = "transition"
RETRACTION = "retraction"
SAFE = "safe"
DONE = "done"
PHASES = (TRACTION, TRANSITION, RETRACTION, SAFE, DONE)

# Modes within a phase (what the steering law is doing).
MODE_FIGURE_EIGHT = "figure_eight"
MODE_LAUNCH = "launch"
MODE_BORDER = "border_target"
MODE_VELOCITY_ANGLE = "velocity_angle"
MODE_ELEVATION = "elevation"
MODE_RECOVER_LOW = "recover_low"
MODE_RECOVER_HIGH = "recover_high"
MODE_NEUTRAL = "neutral"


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


# --------------------------------------------------------------------------------------------
# Traction: target points with switching memory
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Elevation controller design: gains and scheduled delta_eq
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ElevationDesign:
    """Gains ``K > 0`` (``delta_ref = delta_eq - K x'``, left side) and the feed-forward
    ``delta_eq(r)`` (left side) of the elevation controller."""

    k: tuple[float, float]
    lengths: tuple[float, ...]
    delta_eq: tuple[float, ...]
    c_theta: float
    note: str
    op_lengths: tuple[float, ...] = ()
    op_azimuths: tuple[float, ...] = ()
    """where the transition hands over: azimuth from the wind ``phi - phi_W`` [rad] of the
    static wing at ``theta_ref`` (left side) at the design wind and the transition's final
    reel-in speed (the retraction's design speed, at least ``transition.final_speed``), at
    the line lengths ``op_lengths`` [m]; empty if no static position exists there"""

    def feedforward(self, r: float) -> float:
        """``delta_eq`` at line length ``r`` [m], linear between the design lengths and held
        beyond them (plain Python: this runs every control period)."""
        return _interp(self.lengths, self.delta_eq, r, 0.0)

    def operating_azimuth(self, r: float) -> float:
        """Azimuth from the wind [rad] of the retraction operating point at line length ``r``
        [m] (left side; interpolated as :meth:`feedforward`), NaN if there is none."""
        return _interp(self.op_lengths, self.op_azimuths, r, math.nan)


def _interp(xs: tuple[float, ...], ys: tuple[float, ...], x: float, empty: float) -> float:
    """``ys(x)`` linear between the points, held beyond them; ``empty`` without points."""
    if not xs:
        return empty
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect.bisect_right(xs, x)
    x0, x1 = xs[i - 1], xs[i]
    return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)


def design_elevation(params: SystemParams) -> ElevationDesign:
    """Gains and feed-forward of the elevation controller from the configuration.

    ``gain_source = "lq"``: LQ with identity weights on ``eqn:UncertainLinSystem`` at
    ``(design_length, design_reel_speed, theta_ref)``, with the steering gain ``C`` measured
    on the model at that equilibrium (finite difference of ``theta_ddot`` over ``delta``).
    ``feedforward = "equilibrium"``: the steering that holds ``theta_ref`` at the left border at
    the design wind and reel speed, at five line lengths between the supervisor's minimum and
    maximum (reeling in) and interpolated linearly in ``r``.
    """
    c = params.control
    rp = c.retraction
    sup = c.supervisor
    sign = -1.0 if rp.k_sf_convention == "printed" else 1.0
    c_theta = math.nan
    note = ""
    lengths: tuple[float, ...] = ()
    deltas: tuple[float, ...] = ()
    elevation = rp.controller == "elevation"
    need_ff = (elevation and rp.feedforward == "equilibrium") or (
        not elevation and rp.velocity_angle_feedforward == "equilibrium"
    )
    grid = np.linspace(sup.min_length, sup.max_length, 5)
    op_lengths: tuple[float, ...] = ()
    op_azimuths: tuple[float, ...] = ()
    if c.transition.operating_point == "equilibrium":
        op_speed = -max(abs(rp.design_reel_speed), c.transition.final_speed)
        ls, az = [], []
        for r in grid:
            try:
                eq = steering_for_elevation(
                    params, c.theta_ref, float(r), op_speed, rp.design_wind_speed
                )
            except NoEquilibrium:
                continue
            ls.append(float(r))
            az.append(float(wrap(eq.phi - params.wind.direction)))
        op_lengths, op_azimuths = tuple(ls), tuple(az)
    if need_ff or (elevation and rp.gain_source == "lq"):
        ls, ds = [], []
        for r in grid:
            try:
                eq = steering_for_elevation(
                    params, c.theta_ref, float(r), rp.design_reel_speed, rp.design_wind_speed
                )
            except NoEquilibrium as exc:
                note += f"no equilibrium at r={r:.0f} m ({exc}); "
                continue
            ls.append(float(r))
            ds.append(eq.delta)
        if need_ff:
            if not ls:
                raise ConfigError(
                    "control.retraction.feedforward: no static position holds theta_ref="
                    f"{c.theta_ref} rad at W0={rp.design_wind_speed} m/s, reel speed "
                    f"{rp.design_reel_speed} m/s (docs/model.md: maximum reel-in speed); use "
                    "feedforward: none or a slower design_reel_speed"
                )
            lengths, deltas = tuple(ls), tuple(ds)
    if elevation and rp.gain_source == "lq":
        c_theta = _measured_c_theta(params)
        k = robust.lq_design_at(c.theta_ref, rp.design_length, rp.design_reel_speed, c_theta)
        k1, k2 = float(k[0]), float(k[1])
        note += f"LQ at r={rp.design_length} m, r_dot={rp.design_reel_speed} m/s, C={c_theta:.4f}"
    else:
        k1, k2 = sign * rp.k_sf[0], sign * rp.k_sf[1]
    return ElevationDesign((k1, k2), lengths, deltas, c_theta, note, op_lengths, op_azimuths)


def _measured_c_theta(params: SystemParams) -> float:
    """``C`` of ``eqn:C_gain`` as the model has it at the design point: ``-d theta_ddot / d
    delta`` at the border equilibrium (left side)."""
    from .equilibrium import _Problem

    c = params.control
    rp = c.retraction
    eq = steering_for_elevation(
        params, c.theta_ref, rp.design_length, rp.design_reel_speed, rp.design_wind_speed
    )
    pb = _Problem(params, rp.design_length, rp.design_reel_speed, rp.design_wind_speed)
    h = 1e-3
    up = pb.accel(eq.theta, eq.phi, eq.delta + h)[0]
    dn = pb.accel(eq.theta, eq.phi, eq.delta - h)[0]
    return -(up - dn) / (2.0 * h)


# --------------------------------------------------------------------------------------------
# Supervisor
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """What the controller decided at time ``t`` and why (SI units, radians).

    ``gamma_ref`` is the reference of the active velocity-angle loop (``gamma`` in traction and
    transition, ``gamma_r`` in velocity-angle retraction), NaN in elevation retraction.
    ``error`` is the fed-back error (velocity angle error [rad], or ``theta_ref - theta``).
    ``target_phi``/``target_theta`` locate the active target point (NaN if none).
    """

    t: float
    phase: str
    mode: str
    delta_ref: float
    gamma_ref: float
    error: float
    theta_ref: float
    target_phi: float
    target_theta: float
    side: float
    cycle: int
    feedforward: float
    reel_in_scale: float = 1.0
    """reel-in speed setting for the reeling, 0-1: in retraction the fraction of the set reel-in
    speed it may use (< 1 while the wing overflies); in the transition how far the speed
    reference has moved from ``reeling.transition_speed`` (0) to ``reeling.retraction_speed``
    (1) as the wing approaches the border"""


_make_output = builder(ControlOutput)  # ControlOutput(...), all fields, faster (see records)


class Supervisor:
    """Phase machine and steering controllers; see the module docstring.

    Phases: ``traction`` (figure-eights, line reeled out) until ``r >= max_length``, then
    ``transition`` (target at the border, reel-in ramped up with the azimuth) until
    ``side (phi - phi_W) > done_azimuth`` with ``theta`` near ``theta_ref`` and the wing slow,
    or the timeout, then ``retraction`` (the configured controller, line reeled in) until
    ``r <= min_length``, then ``traction`` again; ``done`` after ``cycles`` cycles (the
    retraction controller keeps holding the wing). ``safe`` while the estimate has been invalid
    for longer than ``estimate_timeout``: neutral steering, and the reeling holds the line; the
    phase before it resumes when the estimate is valid again.

    Within a phase, two recoveries override the steering (the phase is kept): below
    ``min_elevation`` the wing is steered upwards (``gamma_ref = 0``) until it is
    ``recovery_margin`` higher; above ``max_elevation`` it is steered towards the wind direction
    below it.
    """

    def __init__(self, params: SystemParams, design: ElevationDesign | None = None):
        self.params = params
        self.c: ControlParams = params.control
        self.rp: RetractionParams = self.c.retraction
        self.design = design if design is not None else design_elevation(params)
        self.guidance = TargetGuidance()
        self.reset()

    def reset(self, phase: str = TRACTION) -> None:
        self.phase = phase
        self.cycle = 0  # completed cycles
        self.side = 1.0
        self.phase_start = 0.0
        self.launch = False
        self.recover = 0  # +1 low, -1 high, 0 none
        self._invalid_since = math.nan
        self._reel_in_scale = 1.0
        self._resume = phase
        self._started = False
        self.last: ControlOutput | None = None

    # ----------------------------------------------------------------------------------------
    def _enter(self, phase: str, t: float) -> None:
        self.phase = phase
        self.phase_start = t

    def update(self, t: float, est: Estimate) -> ControlOutput:
        """One control step at time ``t`` [s] with the estimate ``est``."""
        c, sup = self.c, self.c.supervisor
        # --- estimate health -> safe --------------------------------------------------------
        if not est.valid:
            if self._invalid_since != self._invalid_since:
                self._invalid_since = t
            if self.phase != SAFE and t - self._invalid_since >= sup.estimate_timeout:
                self._resume = self.phase
                self._enter(SAFE, t)
        else:
            self._invalid_since = math.nan
            if self.phase == SAFE:
                self._enter(self._resume, t)
                if self._resume == TRACTION:
                    self.guidance.reset(wrap(est.phi - est.phi_w), est.gamma)
        finite = (
            est.theta == est.theta
            and est.phi == est.phi
            and est.phi_w == est.phi_w
            and est.r == est.r
            and est.gamma == est.gamma
            and est.gamma_r == est.gamma_r
            and est.theta_dot == est.theta_dot
        )
        if self.phase == SAFE or not finite:  # nothing to steer by: neutral
            return self._out(t, MODE_NEUTRAL, 0.0, math.nan, math.nan, math.nan, math.nan, 0.0)

        phi_rel = wrap(est.phi - est.phi_w)
        if not self._started:
            self._started = True
            self.phase_start = t
            if self.phase == TRACTION:
                self.guidance.reset(phi_rel, est.gamma)

        # --- phase switches ----------------------------------------------------------------
        if self.phase == TRACTION and est.r >= sup.max_length:
            side = self.rp.side
            if side == "nearest":
                self.side = 1.0 if phi_rel >= 0.0 else -1.0
            else:
                self.side = side_sign(side)
            self._enter(TRANSITION, t)
        elif self.phase == TRANSITION and (
            (
                self.side * phi_rel > self._border(est.r)[3]
                and abs(est.theta - c.theta_ref) < c.transition.done_elevation_error
                and est.r * math.hypot(est.theta_dot, math.cos(est.theta) * est.phi_dot)
                < c.transition.done_speed
            )
            or t - self.phase_start > c.transition.timeout
        ):
            self._enter(RETRACTION, t)
        elif self.phase == RETRACTION and est.r <= sup.min_length:
            self.cycle += 1
            if sup.cycles and self.cycle >= sup.cycles:
                self._enter(DONE, t)
            else:
                self._enter(TRACTION, t)
                self.launch = True
                self.guidance.reset(phi_rel, est.gamma)

        self._reel_in_scale = self._reel_in(phi_rel, est.r)

        # --- elevation recoveries -------------------------------------------------------------
        if self.recover == 0:
            if est.theta < sup.min_elevation:
                self.recover = 1
            elif est.theta > sup.max_elevation:
                self.recover = -1
        elif self.recover > 0 and est.theta > sup.min_elevation + sup.recovery_margin:
            self.recover = 0
        elif self.recover < 0 and est.theta < sup.max_elevation - sup.recovery_margin:
            self.recover = 0
        if self.recover and self.phase in (TRACTION, TRANSITION):
            return self._recovery(t, est, phi_rel)

        if self.phase == TRACTION:
            return self._traction(t, est, phi_rel)
        if self.phase == TRANSITION:
            return self._transition(t, est, phi_rel)
        # retraction and done: hold the wing at the border
        if self.rp.controller == "velocity_angle":
            return self._velocity_angle(t, est, phi_rel)
        return self._elevation(t, est)

    def _border(self, r: float) -> tuple[float, float, float, float]:
        """Angles from the wind [rad] that shape the transition at line length ``r``: the
        target, the start and the end of the reel-in ramp and the hand-over
        (``control.transition``), each moved in to the retraction operating point
        (:meth:`ElevationDesign.operating_azimuth`) where that lies nearer the wind."""
        tr = self.c.transition
        target, a0, a1, done = (
            tr.target_azimuth,
            tr.reel_in_start_azimuth,
            tr.reel_in_full_azimuth,
            tr.done_azimuth,
        )
        op = self.design.operating_azimuth(r) if tr.operating_point == "equilibrium" else math.nan
        if op == op:
            target, a1 = min(target, op), min(a1, op)
            done = min(done, op - tr.done_margin)
            a0 = min(a0, 0.5 * a1)
        return target, a0, a1, done

    def _reel_in(self, phi_rel: float, r: float) -> float:
        """Where the reel-in speed stands, from the wing's angle from the wind on its side,
        ``past = side (phi - phi_W)`` (0-1, see :attr:`ControlOutput.reel_in_scale`).

        Transition: 0 up to ``reel_in_start_azimuth``, rising linearly to 1 at
        ``reel_in_full_azimuth``. A static wing at ``theta_ref`` sits further out the faster the
        line is reeled in (docs/control.md), so reeling in only as fast as the azimuth reached
        allows keeps the wing near a static position instead of flying it crosswind.
        Retraction (overfly protection): reeling in faster than the wind allows pushes the wing
        upwind past the GU; beyond ``overfly_azimuth`` the reel-in slows, down to zero at
        ``overfly_stop_azimuth``.
        """
        past = self.side * phi_rel
        if self.phase == TRANSITION:
            _, a0, a1, _ = self._border(r)
            return min(1.0, max(0.0, (past - a0) / (a1 - a0)))
        sup = self.c.supervisor
        a0, a1 = sup.overfly_azimuth, sup.overfly_stop_azimuth
        return min(1.0, max(0.0, (a1 - past) / (a1 - a0)))

    # ----------------------------------------------------------------------------------------
    def _out(self, t, mode, delta, gamma_ref, error, target_phi, target_theta, ff):
        out = _make_output(
            t,
            self.phase,
            mode,
            delta,
            gamma_ref,
            error,
            self.c.theta_ref,
            target_phi,
            target_theta,
            self.side,
            self.cycle,
            ff,
            self._reel_in_scale,
        )
        self.last = out
        return out

    @staticmethod
    def _sat(x: float, limit: float) -> float:
        return limit if x > limit else (-limit if x < -limit else x)

    def _traction(self, t: float, est: Estimate, phi_rel: float) -> ControlOutput:
        tp = self.c.traction
        self.guidance.update(phi_rel, tp.target_azimuth)
        theta_t = tp.target_elevation + tp.target_elevation_slope * max(
            0.0, est.r - tp.target_reference_length
        )
        phi_t = est.phi_w + self.guidance.target * tp.target_azimuth
        g_ref = bearing(est.theta, est.phi, theta_t, phi_t)
        e = self.guidance.error(g_ref, est.gamma)
        if self.launch and abs(phi_rel) < tp.target_azimuth:
            self.launch = False
        gain = tp.launch_gain if self.launch else tp.gain
        delta = self._sat(gain * e, tp.delta_max)
        mode = MODE_LAUNCH if self.launch else MODE_FIGURE_EIGHT
        return self._out(t, mode, delta, g_ref, e, phi_t, theta_t, 0.0)

    def _transition(self, t: float, est: Estimate, phi_rel: float) -> ControlOutput:
        tr = self.c.transition
        theta_t = self.c.theta_ref
        # a target point at most target_lead ahead of the wing: it climbs to theta_ref first
        # (less radial wind up there, a smaller line force), then moves out along theta_ref
        target = self._border(est.r)[0]
        if tr.target_lead > 0.0:
            target = min(target, self.side * phi_rel + tr.target_lead)
        phi_t = est.phi_w + self.side * target
        g_ref = bearing(est.theta, est.phi, theta_t, phi_t)
        g = est.gamma_r if tr.feedback == "gamma_r" else est.gamma
        e = wrap(g_ref - g)
        delta = self._sat(tr.gain * e, self.c.traction.delta_max)
        return self._out(t, MODE_BORDER, delta, g_ref, e, phi_t, theta_t, 0.0)

    def _recovery(self, t: float, est: Estimate, phi_rel: float) -> ControlOutput:
        tp = self.c.traction
        if self.recover > 0:
            g_ref, mode = 0.0, MODE_RECOVER_LOW  # straight up
        else:
            # down towards the wind direction: bearing to the centre of the window at low theta
            g_ref = bearing(est.theta, est.phi, self.c.supervisor.min_elevation, est.phi_w)
            mode = MODE_RECOVER_HIGH
        e = wrap(g_ref - est.gamma)
        delta = self._sat(tp.launch_gain * e, tp.delta_max)
        return self._out(t, mode, delta, g_ref, e, math.nan, math.nan, 0.0)

    def _velocity_angle(self, t: float, est: Estimate, phi_rel: float) -> ControlOutput:
        rp, s = self.rp, self.side
        # eqn:GA_Ref_Retract (left side; mirrored by s)
        ref = rp.k_theta * (self.c.theta_ref - est.theta) + _HALF_PI
        ref = min(max(ref, rp.gamma_min), rp.gamma_max)
        # eqn:VelocityAngleCtrlLaw in mirrored coordinates: gamma' = s gamma_r, delta = s delta'
        e = wrap(ref - s * est.gamma_r)
        ff = self.design.feedforward(est.r) if rp.velocity_angle_feedforward != "none" else 0.0
        delta = self._sat(s * (ff + rp.gain * e), rp.max_steering)
        return self._out(t, MODE_VELOCITY_ANGLE, delta, s * ref, s * e, math.nan, math.nan, s * ff)

    def _elevation(self, t: float, est: Estimate) -> ControlOutput:
        rp, s = self.rp, self.side
        k1, k2 = self.design.k
        ff = self.design.feedforward(est.r) if rp.feedforward == "equilibrium" else 0.0
        x1 = self.c.theta_ref - est.theta
        x2 = -est.theta_dot
        # eqn:K_statefeedback about the equilibrium (left side), mirrored by s
        delta = self._sat(s * (ff - (k1 * x1 + k2 * x2)), rp.max_steering)
        return self._out(t, MODE_ELEVATION, delta, math.nan, x1, math.nan, math.nan, s * ff)
