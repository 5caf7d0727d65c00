"""The ground unit's control: the supervisor's phase machine, the main drum's reeling and
:class:`ControlParams`, which holds them with the flight phases' controllers.
"""

from __future__ import annotations

import math

from ..errors import ConfigError
from .phases import RetractionParams, TractionParams, TransitionParams
from .schema import choice, cross_rule, param, record, sub
from .sources import PAPER_CTRL
from .sources import TUNED as _TUNED


@record
class SupervisorParams:
    """The phase machine traction -> transition -> retraction -> traction."""

    max_length: float = param(
        150.0, "m", "traction ends at this line length", 1.0, source="paper, sec:results"
    )
    min_length: float = param(
        50.0, "m", "retraction ends at this line length", 1.0, source="paper, sec:results"
    )
    cycles: int = param(3, "-", "power cycles to fly (0: until stopped)", 0)
    min_elevation: float = param(
        0.15,
        "rad",
        "below this elevation the wing is steered upwards (recovery) until min_elevation + "
        "recovery_margin",
        0.0,
        1.0,
        source=_TUNED,
    )
    recovery_margin: float = param(0.1, "rad", "hysteresis of the low-elevation recovery", 0.0)
    max_elevation: float = param(
        1.35,
        "rad",
        "above this elevation the wing is steered down (towards the wind direction)",
        0.5,
        math.pi / 2,
        source=_TUNED,
    )
    overfly_azimuth: float = param(
        2.2,
        "rad",
        "in retraction, beyond this angle from the wind (the wing upwind of the GU) the reel-in "
        "slows down",
        math.pi / 2,
        math.pi,
        source=_TUNED,
    )
    overfly_stop_azimuth: float = param(
        2.5,
        "rad",
        "... and stops at this angle (reeling in faster than the wind allows, docs/control.md)",
        math.pi / 2,
        math.pi,
        source=_TUNED,
    )
    safe_elevation: float = param(
        1.1,
        "rad",
        "in 'safe' with the line angles still good (a drum or load-cell dropout), the wing is "
        "steered towards this elevation downwind, where the line force is low (0: neutral "
        "steering, as without the angles)",
        0.0,
        1.4,
        source=_TUNED,
    )
    estimate_timeout: float = param(
        0.5,
        "s",
        "an invalid estimate for longer than this puts the supervisor in 'safe'",
        0.0,
    )
    input_timeout_wall: float = param(
        1.0,
        "s",
        "wall time without any input after which a node reports it stale and its safe reaction "
        "begins (controller: phase 'safe', neutral steering), even when sim time stands still",
        0.05,
        source="chosen: above the worst scheduling stall seen on a loaded 2-core machine "
        "(0.37 s), at the sim's lockstep deadline",
    )


@cross_rule(SupervisorParams)
def _supervisor_rules(c: SupervisorParams, path: str) -> None:
    if not c.overfly_azimuth < c.overfly_stop_azimuth:
        raise ConfigError(
            f"{path}overfly_azimuth: {c.overfly_azimuth} rad must be below overfly_stop_azimuth "
            f"{c.overfly_stop_azimuth} rad"
        )
    if not c.min_length < c.max_length:
        raise ConfigError(
            f"{path}min_length: {c.min_length} m must be below max_length {c.max_length} m"
        )
    if not c.min_elevation + c.recovery_margin < c.max_elevation:
        raise ConfigError(
            f"{path}min_elevation: {c.min_elevation} + recovery_margin {c.recovery_margin} rad "
            f"must be below max_elevation {c.max_elevation} rad"
        )


@record
class ReelingParams:
    """Torque reeling of the main drum (``ssec:Retr_Reeling``)."""

    traction_coefficient: float = param(
        0.0,
        "kg/m",
        "Ccal of eqn:T_mot_opt; 0 = from the estimator's C_L, E_eq, A and rho (eqn:CWTFmodel)",
        0.0,
    )
    traction_torque_factor: float = param(
        1.0,
        "-",
        "factor on the traction torque of eqn:T_mot_opt (1: the law, reel-out near a third of "
        "the radial wind; above 1 the drum brakes harder and reels out slower): a decision "
        "variable of the power-cycle optimization (docs/optimization.md)",
        0.05,
        10.0,
        source="paper's law at 1",
    )
    torque_min: float = param(
        20.0,
        "N m",
        "lower torque bound in traction (keeps the lines taut, lets the drum start)",
        0.0,
        source=_TUNED,
    )
    torque_max: float = param(
        400.0,
        "N m",
        "upper torque bound (overload); at most main_drum.torque_max",
        0.0,
        lo_open=True,
        source="below main_drum.torque_max (480 N m)",
    )
    retraction_mode: str = choice(
        "speed",
        ("speed", "torque"),
        "retraction by speed control to retraction_speed, or by constant retraction_torque",
    )
    retraction_speed: float = param(
        -2.5,
        "m/s",
        "requested reel-out speed in retraction (< 0: reel-in); flown as it is, or slower where "
        "the wind estimate allows no static position at theta_ref (reel_in_schedule)",
        -20.0,
        0.0,
        hi_open=True,
        source="paper, sec:results (2.5 m/s)",
    )
    reel_in_schedule: str = choice(
        "wind",
        ("wind", "fixed"),
        "wind: the retraction reel-in speed is the requested one, at most reel_in_margin times "
        "the largest speed with a static position at theta_ref for the estimated wind at the "
        "wing and the line length (equilibrium solver, kite_gu.core.reel_limit); fixed: the "
        "requested speed",
        source="docs/control.md (maximum reel-in speed, docs/model.md)",
    )
    reel_in_margin: float = param(
        0.8,
        "-",
        "fraction of the maximum reel-in speed the schedule flies at most",
        0.0,
        1.0,
        lo_open=True,
        source=_TUNED,
    )
    max_static_azimuth: float = param(
        1.9,
        "rad",
        "... and at most the speed whose static wing at theta_ref sits this far from the wind "
        "(past pi/2 it is upwind of the GU; control.supervisor.overfly_azimuth slows the reel-in "
        "beyond 2.2 rad)",
        math.pi / 2,
        math.pi,
        source=_TUNED,
    )
    min_reel_in_speed: float = param(
        0.5,
        "m/s",
        "the schedule never reels in slower than this (unless the requested speed is slower)",
        0.0,
        source=_TUNED,
    )
    transition_speed: float = param(
        0.0,
        "m/s",
        "reel-out speed reference in the transition while the wing is inside "
        "control.transition.reel_in_start_azimuth (0: hold the line, < 0: reel in)",
        -20.0,
        0.0,
        source=_TUNED,
    )
    controller_wait_wall: float = param(
        0.5,
        "s",
        "reeling_node in lockstep: wall time the drums of a step wait for the controller's "
        "state of the step before (phase, reel-in scale and speed) before the newest one "
        "received is taken; waited once when the controller stops answering "
        "(kite_gu.ros.previous_step)",
        0.0,
        source="chosen: as estimator.sync_timeout_wall, above the scheduling stalls of a loaded "
        "machine, so lockstep runs are the same run twice",
    )
    overfly_release_force: float = param(
        60.0,
        "N",
        "in retraction, the overfly protection's slow-down of the reel-in is released in "
        "proportion as the line force falls below this (at 0 N the set speed again; 0: never): "
        "reeling in slower takes the outward apparent wind from a wing upwind of the GU, which "
        "then falls towards the GU and slackens the line (docs/control.md)",
        0.0,
        source=_TUNED,
    )
    retraction_torque: float = param(
        30.0, "N m", "constant torque in retraction (torque mode)", 0.0, lo_open=True
    )
    speed_gain: float = param(
        400.0,
        "N s/m",
        "speed loop gain k_v: T_m = r_d (F + k_v (l_dot - l_dot_ref))",
        0.0,
        lo_open=True,
        source=_TUNED,
    )
    acceleration: float = param(
        1.0,
        "m/s^2",
        "ramp of the reel speed reference at phase changes",
        0.0,
        lo_open=True,
        source=_TUNED,
    )
    torque_rate: float = param(
        400.0,
        "N m/s",
        "slew-rate limit of the torque command (rate-limited hand-over)",
        0.0,
        lo_open=True,
        source=_TUNED,
    )


@cross_rule(ReelingParams)
def _reeling_rules(c: ReelingParams, path: str) -> None:
    if not c.torque_min < c.torque_max:
        raise ConfigError(
            f"{path}torque_min: {c.torque_min} N m must be below torque_max {c.torque_max} N m"
        )


@record
class ControlParams:
    """Controllers, supervisor and reeling (``sec:Automatic_Retraction``,
    ``tab:control_params_Ctrl``)."""

    rate: float = param(
        100.0,
        "Hz",
        "control rate (estimator, controllers, reeling)",
        1.0,
        1000.0,
        source="reference group's public simulator (10 ms)",
    )
    theta_ref: float = param(
        1.0,
        "rad",
        "elevation reference in retraction",
        0.0,
        math.pi / 2,
        lo_open=True,
        hi_open=True,
        source=PAPER_CTRL,
    )
    traction: TractionParams = sub(TractionParams)
    transition: TransitionParams = sub(TransitionParams)
    retraction: RetractionParams = sub(RetractionParams)
    supervisor: SupervisorParams = sub(SupervisorParams)
    reeling: ReelingParams = sub(ReelingParams)
