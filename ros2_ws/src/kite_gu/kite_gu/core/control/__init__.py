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

Modules: :mod:`.guidance` (angle helpers, the bearing to a target and the traction's target
switching), :mod:`.elevation_design` (the elevation controller's setup and the nominal masses);
the phase names, :class:`ControlOutput` and :class:`Supervisor` (the phase machine with its
steering laws) are defined here. Every public name is importable from ``kite_gu.core.control``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .. import laws
from ..errors import ConfigError
from ..estimator import Estimate
from ..ground_view import ground_view
from ..params import ControlParams, RetractionParams, SystemParams
from ..records import builder
from ..reel_limit import ReelInTable, reel_in_table, scheduled_speed
from ..schedule import Schedule
from ..schedule import apply as apply_settings
from .elevation_design import ElevationDesign, NominalMasses, design_elevation
from .guidance import TargetGuidance, bearing, side_sign, wrap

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
MODE_PARK = "park"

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
    """reel-in speed setting for the reeling, 0-1: in retraction the fraction of the scheduled
    reel-in speed it may use (< 1 while the wing overflies); in the transition how far the speed
    reference has moved from ``reeling.transition_speed`` (0) to the scheduled reel-in speed
    (1) as the wing approaches the border"""
    reel_in_speed: float = math.nan
    """the retraction's reel-in speed [m/s, > 0] picked from the wind estimate: the requested
    ``reeling.retraction_speed``, or slower where no static position at ``theta_ref`` exists
    with the margin (:mod:`kite_gu.core.reel_limit`)"""
    k1: float = math.nan
    """elevation gains in use [m/rad] (NaN outside the elevation law)"""
    k2: float = math.nan
    """[m s/rad]"""
    integral: float = 0.0
    """the elevation law's integral term [m] (left side)"""
    reel_out_factor: float = math.nan
    """the traction torque factor the schedule set for this cycle (the reeling applies it;
    NaN: no schedule, the reeling's own ``control.reeling.traction_torque_factor``)"""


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

    def __init__(
        self,
        params: SystemParams,
        design: ElevationDesign | None = None,
        table: ReelInTable | None = None,
        schedule: Schedule | None = None,
    ):
        params = ground_view(params)  # no oracle: the simulated world stays hidden
        self.params = self.base = params
        self.c: ControlParams = params.control
        self.rp: RetractionParams = self.c.retraction
        self.reel = self.c.reeling
        self.design = design if design is not None else design_elevation(params)
        self.masses = NominalMasses(params)
        # the reel-in speed limit per wind (equilibrium solver on the nominal plant, cached)
        if table is None and _needs_table(params):
            table = reel_in_table(params)
        self.table = table
        self.guidance = TargetGuidance()
        self.schedule = schedule
        self.schedule_log: list[tuple[float, float]] = []  # (t, wind) of each application
        # a schedule's settings at each of its points, with their reel-in tables, made once
        # (a table takes seconds to solve: none is solved in flight, see _apply_schedule)
        self._points = schedule_points(params, schedule) if schedule is not None else []
        self.reset()

    def reset(self, phase: str = TRACTION) -> None:
        self.phase = phase
        self.cycle = 0  # completed cycles
        self.side = 1.0
        self.phase_start = 0.0
        # a traction phase begins with the launch gain until the wing is downwind, the first
        # one too (the wing may start away from the wind)
        self.launch = phase == TRACTION
        self.recover = 0  # +1 low, -1 high, 0 none
        self._invalid_since = math.nan
        self._reel_in_scale = 1.0
        self._reel_in_speed = math.nan
        self._integral = 0.0
        self._power_raise = 0.0
        self._floor_raise = 0.0
        self._t_last = math.nan
        self._dt = 0.0
        self._settled_since = math.nan
        self._vel_lp = (math.nan, math.nan)
        self._schedule_key = None  # (wind, r, speed) of the last table reading
        self._border_memo = None  # (r, wind, speed, angles) of the last _border
        self._resume = phase
        self._started = False
        self._schedule_due = self.schedule is not None  # settings to pick in this traction
        self._reel_out_factor = math.nan
        self.scheduled_wind = math.nan  # [m/s] the wind the settings in force were picked at
        self.last: ControlOutput | None = None

    # ----------------------------------------------------------------------------------------
    def _enter(self, phase: str, t: float) -> None:
        self.phase = phase
        self.phase_start = t

    def update(self, t: float, est: Estimate) -> ControlOutput:
        """One control step at time ``t`` [s] with the estimate ``est``."""
        c, sup = self.c, self.c.supervisor
        last, self._t_last = self._t_last, t
        self._dt = min(max(t - last, 0.0), 0.1) if last == last else 0.0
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
        if self.phase == SAFE and finite and est.angles_ok and sup.safe_elevation > 0.0:
            return self._park(t, est)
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
            self._vel_lp, self._settled_since = (math.nan, math.nan), math.nan
        elif self.phase == TRANSITION and (
            self._settled(t, est, phi_rel) or t - self.phase_start > c.transition.timeout
        ):
            self._enter(RETRACTION, t)
            self._integral = 0.0
        elif self.phase == RETRACTION and est.r <= sup.min_length:
            self.cycle += 1
            if sup.cycles and self.cycle >= sup.cycles:
                self._enter(DONE, t)
            else:
                self._enter(TRACTION, t)
                self.launch = True
                self.guidance.reset(phi_rel, est.gamma)
                self._schedule_due = self.schedule is not None
        # a schedule's settings: at the start of each traction phase, and at the first
        # estimate with a wind in whatever phase the supervisor starts (a restart)
        if self._schedule_due and (self.phase == TRACTION or not self.schedule_log):
            self._apply_schedule(t, est.wind_speed_anemometer)

        self._reel_in_speed = self._schedule_reel_in(est)
        self._reel_in_scale = self._reel_in(phi_rel, est.r, est.wind_speed)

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

    def _apply_schedule(self, t: float, w: float) -> None:
        """The schedule's settings at the estimated wind ``w`` [m/s] (at the anemometer
        height; NaN: not known yet, tried again next step) for this cycle; logged in
        :attr:`schedule_log` as ``(t, w)``.

        Between two points the settings are interpolated; the reel-in table of the
        interpolated settings is not solved in flight: the tables of the two points are
        blended with the same weight (:class:`BlendedTable`). Settings that are refused as a
        whole (which linear interpolation of valid points does not give for the current
        rules) leave the previous ones in force.
        """
        if not w == w:
            return
        self._schedule_due = False
        i, j, a = self.schedule.weights(w)
        try:
            params = apply_settings(self.base, self.schedule.at(w))
        except ConfigError:
            return
        ti, tj = self._points[i][1], self._points[j][1]
        table = ti if (i == j or ti is None or tj is None) else BlendedTable(ti, tj, a)
        self.params, self.c = params, params.control
        self.rp, self.reel = self.c.retraction, self.c.reeling
        self.design = design_elevation(params)
        self.table = table
        self._schedule_key = self._border_memo = None
        self._reel_out_factor = self.reel.traction_torque_factor
        self.scheduled_wind = w
        self.schedule_log.append((t, w))

    def _settled(self, t: float, est: Estimate, phi_rel: float) -> bool:
        """The transition's hand-over test: the wing has been nearly static near ``theta_ref``
        (``|theta - theta_ref| < done_elevation_error``, tangential speed below
        ``done_speed``) for ``done_dwell`` seconds, out of the power zone
        (``side (phi - phi_W)`` above the hand-over azimuth). Static is what the elevation
        controller needs (Assumption 1 of Proposition 1); the measured speed says it where an
        error of the estimated wind direction would move a test on the azimuth alone."""
        tr = self.c.transition
        # The rate estimates are noisy on a long line (r times the rate noise), and the norm of
        # noisy rates is biased up: the two tangential velocity components are low-passed over
        # the dwell time, then the speed is taken.
        vn, ve = est.r * est.theta_dot, est.r * math.cos(est.theta) * est.phi_dot
        fn, fe = self._vel_lp
        if fn != fn or not (vn == vn and ve == ve):
            fn, fe = vn, ve
        else:
            k = min(1.0, self._dt / max(tr.done_dwell, 0.1))
            fn, fe = fn + k * (vn - fn), fe + k * (ve - fe)
        self._vel_lp = (fn, fe)
        ok = (
            self.side * phi_rel > self._border(est.r, est.wind_speed)[3]
            and abs(est.theta - self.c.theta_ref) < tr.done_elevation_error
            and math.hypot(fn, fe) < tr.done_speed
        )
        if not ok:
            self._settled_since = math.nan
            return False
        if self._settled_since != self._settled_since:
            self._settled_since = t
        return t - self._settled_since >= tr.done_dwell

    def _schedule_reel_in(self, est: Estimate) -> float:
        """The retraction's reel-in speed [m/s, > 0] (``control.reeling.reel_in_schedule``).

        ``wind``: the requested speed, but at most ``reel_in_margin`` times the largest one at
        which a static position at ``theta_ref`` exists for the estimated wind speed at the wing
        and the measured line length (:class:`~kite_gu.core.reel_limit.ReelInTable`), and at
        most the speed whose static wing sits ``max_static_azimuth`` from the wind (reeling in
        faster moves it further upwind of the GU), not below ``min_reel_in_speed`` (nor above
        the requested speed). Without a wind estimate
        the last value holds (the requested speed before the first one). ``fixed``: the
        requested speed."""
        req = -self.reel.retraction_speed
        if self.reel.reel_in_schedule != "wind":
            return req
        # The inputs change slowly (a low-passed wind, the line at a few m/s): the table is
        # read again when they have moved by 1 cm/s or 0.5 m (this runs every period).
        key = self._schedule_key
        w, r = est.wind_speed, est.r
        if key is not None and abs(w - key[0]) < 0.01 and abs(r - key[1]) < 0.5:
            return key[2]
        v = self._schedule_from_table(req, w, r)
        self._schedule_key = (w, r, v) if w == w and r == r else None
        return v

    def _schedule_from_table(self, req: float, w: float, r: float) -> float:
        rl = self.reel
        v = scheduled_speed(
            self.table, req, w, r, rl.reel_in_margin, rl.max_static_azimuth, rl.min_reel_in_speed
        )
        if v != v:
            last = self._reel_in_speed
            return req if last != last else last
        return v

    def _operating_azimuth(self, est_wind: float, r: float) -> float:
        """Azimuth from the wind [rad] of the static wing at ``theta_ref`` reeled in at the
        scheduled speed (reel-in table), NaN if unknown."""
        if self.table is None:
            return math.nan
        return self.table.static_azimuth(est_wind, r, self._reel_in_speed)

    def _border(self, r: float, wind: float = math.nan) -> tuple[float, float, float, float]:
        """Angles from the wind [rad] that shape the transition at line length ``r``: the
        target, the start and the end of the reel-in ramp and the hand-over
        (``control.transition``). With ``operating_point = equilibrium`` the target is the
        retraction's operating point (the static position at the scheduled reel-in speed and
        the estimated wind ``wind``), at most ``reeling.max_static_azimuth``, and the ramp's end
        and the hand-over move in to it where it lies nearer the wind than they do."""
        memo = self._border_memo
        if memo is not None and memo[0] == r and memo[1] == wind and memo[2] == self._reel_in_speed:
            return memo[3]
        tr = self.c.transition
        target, a0, a1, done = (
            tr.target_azimuth,
            tr.reel_in_start_azimuth,
            tr.reel_in_full_azimuth,
            tr.done_azimuth,
        )
        op = self._operating_azimuth(wind, r) if tr.operating_point == "equilibrium" else math.nan
        if op == op:
            # the target is the static position wherever it lies, up to the schedule's azimuth
            # limit: short of the border with a slow reel-in, beyond it with a fast one (held at
            # the border the wing is pushed on by the radial wind and never settles)
            target = min(op, self.reel.max_static_azimuth) if op > target else op
            a1 = min(a1, op)
            done = min(done, op - tr.done_margin)
            a0 = min(a0, 0.5 * a1)
        out = (target, a0, a1, done)
        self._border_memo = (r, wind, self._reel_in_speed, out)
        return out

    def _reel_in(self, phi_rel: float, r: float, wind: float) -> float:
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
            _, a0, a1, _ = self._border(r, wind)
            return min(1.0, max(0.0, (past - a0) / (a1 - a0)))
        sup = self.c.supervisor
        a0, a1 = sup.overfly_azimuth, sup.overfly_stop_azimuth
        return min(1.0, max(0.0, (a1 - past) / (a1 - a0)))

    # ----------------------------------------------------------------------------------------
    def _out(
        self,
        t,
        mode,
        delta,
        gamma_ref,
        error,
        target_phi,
        target_theta,
        ff,
        k1=math.nan,
        k2=math.nan,
    ):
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
            self._reel_in_speed,
            k1,
            k2,
            self._integral,
            self._reel_out_factor,
        )
        self.last = out
        return out

    @staticmethod
    def _sat(x: float, limit: float) -> float:
        return limit if x > limit else (-limit if x < -limit else x)

    def _traction(self, t: float, est: Estimate, phi_rel: float) -> ControlOutput:
        tp = self.c.traction
        self.guidance.update(phi_rel, tp.target_azimuth)
        theta_t = (
            tp.target_elevation
            + tp.target_elevation_slope * max(0.0, est.r - tp.target_reference_length)
            + self._power_raise_update(est)
            + self._floor_raise_update(est)
        )
        phi_t = est.phi_w + self.guidance.target * tp.target_azimuth
        g_ref = bearing(est.theta, est.phi, theta_t, phi_t)
        e = self.guidance.error(g_ref, est.gamma)
        if self.launch and abs(phi_rel) < tp.target_azimuth:
            self.launch = False
        gain = (tp.launch_gain if self.launch else tp.gain) * self._gain_scale(est)
        ff = self._gravity_compensation(est, est.gamma)
        delta = self._sat(gain * e + ff, tp.delta_max)
        mode = MODE_LAUNCH if self.launch else MODE_FIGURE_EIGHT
        return self._out(t, mode, delta, g_ref, e, phi_t, theta_t, ff)

    def _transition(self, t: float, est: Estimate, phi_rel: float) -> ControlOutput:
        tr = self.c.transition
        theta_t = self.c.theta_ref
        # a target point at most target_lead ahead of the wing: it climbs to theta_ref first
        # (less radial wind up there, a smaller line force), then moves out along theta_ref
        target = self._border(est.r, est.wind_speed)[0]
        if tr.target_lead > 0.0:
            target = min(target, self.side * phi_rel + tr.target_lead)
        phi_t = est.phi_w + self.side * target
        g_ref = bearing(est.theta, est.phi, theta_t, phi_t)
        g = est.gamma_r if tr.feedback == "gamma_r" else est.gamma
        e = wrap(g_ref - g)
        ff = self._gravity_compensation(est, g)
        delta = self._sat(tr.gain * e + ff, self.c.traction.delta_max)
        return self._out(t, MODE_BORDER, delta, g_ref, e, phi_t, theta_t, ff)

    def _recovery(self, t: float, est: Estimate, phi_rel: float) -> ControlOutput:
        tp = self.c.traction
        if self.recover > 0:
            g_ref, mode = 0.0, MODE_RECOVER_LOW  # straight up
        else:
            # down towards the wind direction: bearing to the centre of the window at low theta
            g_ref = bearing(est.theta, est.phi, self.c.supervisor.min_elevation, est.phi_w)
            mode = MODE_RECOVER_HIGH
        e = wrap(g_ref - est.gamma)
        ff = self._gravity_compensation(est, est.gamma)
        delta = self._sat(tp.launch_gain * e + ff, tp.delta_max)
        return self._out(t, mode, delta, g_ref, e, math.nan, math.nan, ff)

    def _power_raise_update(self, est: Estimate) -> float:
        """Raise of the figure-eights' target elevation [rad] while the generator runs at its
        power limit (strong wind; ``traction.power_limit_fraction``).

        A drum at its power limit cannot brake the line enough: it reels out fast at a force
        the limit sets low, so the traction force drops towards the retraction's. Flying the
        eights higher lowers the wind along the line, and with it the reel-out speed at the
        force the drum can hold. The raise integrates the measured mechanical power ``F r_dot``
        above the limit (and decays below it) at ``power_raise_rate``, bounded by
        ``max_power_raise``."""
        tp = self.c.traction
        if not tp.max_power_raise > 0.0:
            return 0.0
        p = est.line_force * est.r_dot
        if p == p and self._dt > 0.0:
            lim = tp.power_limit_fraction * self.params.main_drum.power_max
            step = tp.power_raise_rate * (p - lim) / lim * self._dt
            self._power_raise = min(max(self._power_raise + step, 0.0), tp.max_power_raise)
        return self._power_raise

    def _floor_raise_update(self, est: Estimate) -> float:
        """Raise of the figure-eights' target elevation [rad] that keeps their lowest part
        above ``traction.elevation_floor``: in light wind the weight of wing and lines makes
        the eights sag below their targets. While the wing is, or ``floor_lookahead`` seconds
        of its present descent would take it, below the floor the raise grows by
        ``floor_raise_gain`` times the depth per second; otherwise it decays at
        ``floor_raise_decay``; at most ``max_floor_raise``."""
        tp = self.c.traction
        if not tp.max_floor_raise > 0.0 or self._dt <= 0.0:
            return self._floor_raise
        # the elevation a short time ahead: a dive towards the floor raises the targets before
        # the wing gets there
        below = tp.elevation_floor - (est.theta + tp.floor_lookahead * min(est.theta_dot, 0.0))
        if below > 0.0:
            step = tp.floor_raise_gain * below * self._dt
        else:
            step = -tp.floor_raise_decay * self._dt
        self._floor_raise = min(max(self._floor_raise + step, 0.0), tp.max_floor_raise)
        return self._floor_raise

    def _gain_scale(self, est: Estimate) -> float:
        """Factor on the traction gains for light wind: the steering gain ``K`` of
        ``eqn:GammaDotLawCoeffs1`` grows with the apparent wind, ``|W_a| ~ sqrt(F + m_g g
        sin(theta))`` (the measured aerodynamic load), so below ``gain_reference_force`` the
        gain rises as ``sqrt(reference / load)``, at most ``max_gain_scale`` times."""
        tp = self.c.traction
        f = est.line_force
        if not tp.gain_reference_force > 0.0 or f != f:
            return 1.0
        m = self.masses
        load = max(f, 0.0) + m.gravity(est.r) * m.g * math.sin(est.theta)
        if load >= tp.gain_reference_force:
            return 1.0
        return min(math.sqrt(tp.gain_reference_force / max(load, 1.0)), tp.max_gain_scale)

    def _park(self, t: float, est: Estimate) -> ControlOutput:
        """``safe`` with the line angles still good (a drum or load-cell dropout, a stale wind
        estimate): steer towards ``supervisor.safe_elevation`` downwind, high in the wind
        window where the line force is low, with the launch gain, instead of flying blind with
        neutral steering (the reeling holds the line)."""
        theta_t = self.c.supervisor.safe_elevation
        g_ref = bearing(est.theta, est.phi, theta_t, est.phi_w)
        e = wrap(g_ref - est.gamma)
        delta = self._sat(self.c.traction.launch_gain * e, self.c.traction.delta_max)
        return self._out(t, MODE_PARK, delta, g_ref, e, est.phi_w, theta_t, 0.0)

    def _gravity_compensation(self, est: Estimate, gamma: float) -> float:
        """Steering that cancels the turn gravity gives a wing flying at velocity angle
        ``gamma`` (the term ``T`` of ``eqn:GammaDotLaw``), from the measured line force [m]
        (``traction.gravity_compensation``; 0 without a force).

        ``T = g cos(theta) sin(gamma) / |W_a|`` over the steering gain ``K`` of
        ``eqn:GammaDotLawCoeffs1``, with the aerodynamic load ``0.5 rho A C_L |W_a|^2`` taken
        from the measured force as in :func:`kite_gu.core.laws.load_feedforward` (to the
        factors ``1 + 1/E_eq^2`` of the two formulas): ``-d_s m_g g cos(theta) sin(gamma) /
        (F + m_g g sin(theta))``. At the border (``gamma = pi/2``) it is the retraction's
        feed-forward; in light wind it is what lets the wing turn up against its weight and
        that of its lines."""
        f = est.line_force
        if self.c.traction.gravity_compensation != "load" or f != f:
            return 0.0
        m = self.masses
        return laws.load_feedforward(f, est.theta, m.gravity(est.r), m.span, m.g) * math.sin(gamma)

    def _load_feedforward(self, est: Estimate) -> float:
        """Steering that holds the wing at ``theta_ref`` from the measured line force
        (:func:`kite_gu.core.laws.load_feedforward`, left side) [m]; 0 without a force."""
        f = est.line_force
        if f != f:
            return 0.0
        m = self.masses
        return laws.load_feedforward(f, self.c.theta_ref, m.gravity(est.r), m.span, m.g)

    def _velocity_angle(self, t: float, est: Estimate, phi_rel: float) -> ControlOutput:
        """``eqn:GA_Ref_Retract`` and ``eqn:VelocityAngleCtrlLaw`` (left side, mirrored by
        ``s``). The reference is taken about the regularized velocity angle a static wing has
        where the wing is (``retraction.velocity_angle_reference``): ``pi/2`` at the border,
        as in the paper, or in general its orientation ``beta`` (``eqn:beta``) at the wing's
        azimuth from the wind and ``theta_ref``, which is ``pi/2`` at the border and larger
        once reeling in has carried the wing upwind of it; the saturation moves with it."""
        rp, s = self.rp, self.side
        base = _HALF_PI
        if rp.velocity_angle_reference == "static":
            d = s * phi_rel
            base = math.atan2(math.sin(d), math.sin(self.c.theta_ref) * math.cos(d))
        # eqn:GA_Ref_Retract (left side; mirrored by s)
        ref = rp.k_theta * (self.c.theta_ref - est.theta) + base
        ref = min(max(ref, base - _HALF_PI + rp.gamma_min), base - _HALF_PI + rp.gamma_max)
        # eqn:VelocityAngleCtrlLaw in mirrored coordinates: gamma' = s gamma_r, delta = s delta'
        e = wrap(ref - s * est.gamma_r)
        ff = self._load_feedforward(est) if rp.velocity_angle_feedforward == "load" else 0.0
        delta = self._sat(s * (ff + rp.gain * e), rp.max_steering)
        return self._out(t, MODE_VELOCITY_ANGLE, delta, s * ref, s * e, math.nan, math.nan, s * ff)

    def _elevation(self, t: float, est: Estimate) -> ControlOutput:
        """``eqn:K_statefeedback`` about the equilibrium, ``delta = delta_eq + delta_I - K x'``
        with ``x' = [theta_ref - theta, -theta_dot]`` (left side, mirrored by ``s``):
        ``delta_eq`` from the measured line force (Proposition 1, ``retraction.feedforward``),
        ``K`` scheduled on the plant gain ``C_hat`` measured the same way (or fixed), and an
        integral ``delta_I' = -(kappa_i / C_hat)(theta_ref - theta)`` that takes out what the
        feed-forward misses; it stops while the output saturates and is bounded by
        ``integral_limit`` (anti-windup)."""
        rp, s, d = self.rp, self.side, self.design
        dt = self._dt
        m = self.masses
        f = est.line_force
        c_hat = (
            laws.measured_elevation_gain(
                f, est.theta, est.r, m.inertia(est.r), m.gravity(est.r), m.span, m.g
            )
            if f == f
            else math.nan
        )
        if d.schedule == "scheduled" and c_hat == c_hat:
            k1, k2 = d.kappa[0] / c_hat, d.kappa[1] / c_hat
        else:
            k1, k2 = d.k
        ff = self._load_feedforward(est) if rp.feedforward == "load" else 0.0
        x1 = self.c.theta_ref - est.theta
        x2 = -est.theta_dot
        raw = ff + self._integral - (k1 * x1 + k2 * x2)
        lim = rp.max_steering
        if d.kappa_i > 0.0 and c_hat == c_hat and dt > 0.0:
            step = -(d.kappa_i / c_hat) * x1 * dt
            # anti-windup: no integration further into a saturated output
            if not ((raw >= lim and step > 0.0) or (raw <= -lim and step < 0.0)):
                il = rp.integral_limit
                self._integral = min(max(self._integral + step, -il), il)
                raw = ff + self._integral - (k1 * x1 + k2 * x2)
        delta = self._sat(s * raw, lim)
        return self._out(t, MODE_ELEVATION, delta, math.nan, x1, math.nan, math.nan, s * ff, k1, k2)


def schedule_points(
    params: SystemParams, schedule: Schedule
) -> list[tuple[SystemParams, ReelInTable | None]]:
    """The parameters at each of the schedule's points and their reel-in tables (solved once
    and cached on disk, :func:`~kite_gu.core.reel_limit.reel_in_table`: seconds each; a
    launcher calls this before starting the controller, so the node reads them from the
    cache). ``params`` may be a ground view."""
    out = []
    for k in range(len(schedule.wind_speed)):
        pk = apply_settings(params, schedule.point(k))
        out.append((pk, reel_in_table(pk) if _needs_table(pk) else None))
    return out


def solve_table(params: SystemParams) -> ReelInTable | None:
    """The reel-in table a supervisor with these parameters reads (None if it reads none),
    solved now and cached on disk: a sweep solves each setting's table once before its
    seeds fly, instead of in each of them at once."""
    params = ground_view(params)
    return reel_in_table(params) if _needs_table(params) else None


def _needs_table(params: SystemParams) -> bool:
    """Whether the supervisor reads the reel-in table with these settings."""
    c = params.control
    return c.reeling.reel_in_schedule == "wind" or c.transition.operating_point == "equilibrium"


class BlendedTable:
    """The reel-in table between two of a schedule's points: each reading is ``(1 - a)`` times
    the first table's plus ``a`` times the second's (NaN where either has none), the weight of
    the settings' interpolation. An approximation of the table of the interpolated settings,
    which takes seconds to solve."""

    def __init__(self, first: ReelInTable, second: ReelInTable, a: float):
        self.first, self.second, self.a = first, second, a
        self.theta = (1.0 - a) * first.theta + a * second.theta

    def _blend(self, x: float, y: float) -> float:
        return (1.0 - self.a) * x + self.a * y

    def max_reel_in(self, wind_speed: float, r: float) -> float:
        return self._blend(
            self.first.max_reel_in(wind_speed, r), self.second.max_reel_in(wind_speed, r)
        )

    def speed_for_azimuth(self, wind_speed: float, r: float, azimuth: float) -> float:
        return self._blend(
            self.first.speed_for_azimuth(wind_speed, r, azimuth),
            self.second.speed_for_azimuth(wind_speed, r, azimuth),
        )

    def static_azimuth(self, wind_speed: float, r: float, speed: float) -> float:
        return self._blend(
            self.first.static_azimuth(wind_speed, r, speed),
            self.second.static_azimuth(wind_speed, r, speed),
        )
