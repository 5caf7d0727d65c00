"""Reeling laws of the main drum (``ssec:Retr_Reeling``).

Sign: the motor torque ``T_m > 0`` pulls the line in (brakes reel-out); reel-out speed
``l_dot > 0`` pays line out.

* :class:`SpeedControl` holds a reel-out speed with the measured line force as feed-forward and
  a proportional speed loop: ``T_m = r_d F + k_v r_d (l_dot - l_dot_ref)``.
* :class:`Reeling` is the torque reeling of a power cycle: in traction ``T_m = 4 Ccal r_d
  l_dot^2`` (``eqn:T_mot_opt``, reel-out near a third of the radial wind, Loyd) bounded to
  ``[torque_min, torque_max]``; in the transition speed control from ``transition_speed`` (the
  line held by default) towards the retraction speed as the wing nears the border (the
  supervisor's ``reel_in_scale``); in retraction a constant torque or speed control to the set
  reel-in speed; in ``safe`` the line is held. The speed reference moves at most
  ``acceleration`` and the torque command at most ``torque_rate``, so a phase change never jerks
  the drum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .control import DONE, RETRACTION, SAFE, TRACTION, TRANSITION
from .ground_view import ground_view
from .params import SystemParams
from .records import builder


@dataclass
class SpeedControl:
    """Speed controller of the main drum.

    Parameters
    ----------
    drum_radius : float
        ``r_d`` [m]
    gain : float
        speed feedback gain ``k_v`` [N s/m]: line-force equivalent per m/s of speed error.
    """

    drum_radius: float
    gain: float = 400.0

    def __post_init__(self) -> None:
        if not self.drum_radius > 0.0:
            raise ValueError(f"drum_radius must be > 0 m, got {self.drum_radius!r}")
        if not self.gain > 0.0:
            raise ValueError(f"gain must be > 0 N s/m, got {self.gain!r}")

    def torque(self, speed: float, speed_ref: float, force: float) -> float:
        """Motor torque [N m] (``> 0`` pulls in) for the measured reel-out ``speed`` [m/s] and
        line ``force`` [N]."""
        return self.drum_radius * (max(force, 0.0) + self.gain * (speed - speed_ref))


def optimal_torque(ccal: float, drum_radius: float, speed: float) -> float:
    """``T_m = 4 Ccal r_d l_dot^2`` (``eqn:T_mot_opt``) for reel-out ``speed`` [m/s]; zero when
    reeling in [N m]."""
    return 4.0 * ccal * drum_radius * speed * speed if speed > 0.0 else 0.0


@dataclass(frozen=True, slots=True)
class ReelingOutput:
    """Torque command and what it came from."""

    t: float
    torque: float
    mode: str
    speed_ref: float
    torque_unlimited: float


_make_output = builder(ReelingOutput)  # ReelingOutput(...), faster (see records)


class Reeling:
    """Torque reeling of the power cycle; see the module docstring."""

    def __init__(self, params: SystemParams):
        params = ground_view(params)  # no oracle: the simulated world stays hidden
        self.params = params
        self.rp = params.control.reeling
        self.r_d = params.main_drum.radius
        ccal = self.rp.traction_coefficient
        self.ccal = ccal if ccal > 0.0 else params.estimator.traction_coefficient()
        self.speed = SpeedControl(self.r_d, self.rp.speed_gain)
        self.reset()

    def reset(self) -> None:
        self.torque = math.nan  # last command (NaN: none yet)
        self.speed_ref = math.nan
        self.t = math.nan
        self.last: ReelingOutput | None = None

    def update(
        self,
        t: float,
        phase: str,
        speed: float,
        force: float,
        reel_in_scale: float = 1.0,
        reel_in_speed: float = math.nan,
        reel_out_factor: float = math.nan,
    ) -> ReelingOutput:
        """Torque command at time ``t`` [s] for the ``phase`` and the measured reel-out
        ``speed`` [m/s] and line ``force`` [N]. ``reel_in_speed`` [m/s, > 0] is the retraction's
        reel-in speed the supervisor scheduled from the wind
        (:attr:`~kite_gu.core.control.ControlOutput.reel_in_speed`; NaN: the requested
        ``retraction_speed``); ``reel_in_scale`` (0-1, from the supervisor) scales it in
        retraction (overfly protection; the slow-down is released in proportion as the line
        force falls below ``overfly_release_force``) and, in the transition, moves the speed
        reference from ``transition_speed`` (0) to it (1). Non-finite measurements hold the
        last command (the drum is never handed a NaN). ``reel_out_factor`` is the traction
        torque factor a settings schedule set for the cycle
        (:attr:`~kite_gu.core.control.ControlOutput.reel_out_factor`; NaN: the parameter
        ``traction_torque_factor``)."""
        rp = self.rp
        v_in = rp.retraction_speed if not reel_in_speed > 0.0 else -reel_in_speed
        dt = 0.0 if self.t != self.t else max(0.0, t - self.t)
        self.t = t
        if not (math.isfinite(speed) and math.isfinite(force)):
            held = 0.0 if self.torque != self.torque else self.torque
            return self._out(t, held, "hold_last", self.speed_ref, held)
        if self.speed_ref != self.speed_ref:
            self.speed_ref = speed
        if phase == TRACTION:
            mode = "optimal"
            self.speed_ref = speed
            factor = reel_out_factor if reel_out_factor > 0.0 else rp.traction_torque_factor
            raw = factor * optimal_torque(self.ccal, self.r_d, speed)
            raw = min(max(raw, rp.torque_min), rp.torque_max)
        elif phase == RETRACTION and rp.retraction_mode == "torque":
            mode = "constant_torque"
            self.speed_ref = speed
            raw = rp.retraction_torque
        else:
            scale = min(1.0, max(0.0, reel_in_scale)) if reel_in_scale == reel_in_scale else 1.0
            if phase == RETRACTION:
                # The overfly slow-down gives way as the line slackens: reeling in slower takes
                # the outward apparent wind from a wing upwind of the GU, which then falls
                # towards the GU faster than the line comes in.
                f_rel = rp.overfly_release_force
                if scale < 1.0 and f_rel > 0.0:
                    scale += (1.0 - scale) * (1.0 - min(1.0, max(force, 0.0) / f_rel))
                mode, target = "reel_in_speed", v_in * scale
            elif phase == TRANSITION:
                mode = "transition_speed"
                target = rp.transition_speed + (v_in - rp.transition_speed) * scale
            else:  # safe, done: hold the line
                mode, target = ("hold" if phase in (SAFE, DONE) else phase), 0.0
            step = rp.acceleration * dt
            self.speed_ref += min(max(target - self.speed_ref, -step), step)
            raw = self.speed.torque(speed, self.speed_ref, force)
            raw = min(max(raw, 0.0), rp.torque_max)
        if self.torque == self.torque:
            step = rp.torque_rate * dt
            cmd = self.torque + min(max(raw - self.torque, -step), step)
        else:
            cmd = raw
        return self._out(t, cmd, mode, self.speed_ref, raw)

    def _out(self, t: float, torque: float, mode: str, speed_ref: float, raw: float):
        self.torque = torque
        out = _make_output(t, torque, mode, speed_ref, raw)
        self.last = out
        return out
