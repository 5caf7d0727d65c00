"""Typed parameter records with documented defaults, units, ranges and sources.

Every field is declared with :func:`param`, which stores its unit, a one-line description, the
allowed range and where the default comes from. One generic mechanism validates any record and
loads it from a mapping (a YAML file), so a new field needs no new checking code. Errors are
:class:`~kite_gu.core.errors.ConfigError` and name the dotted field, the bad value and what is
allowed.

Defaults are the paper's tables where it gives a value (``tab:system_params``,
``tab:control_params_Ctrl``); the choices the paper leaves open are documented in each field's
``source`` and in ``docs/model.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .. import laws
from ..errors import ConfigError
from .faults import (  # noqa: F401 (re-exported)
    FAULT_KINDS,
    FAULT_TARGETS,
    DirectionChange,
    FaultSpec,
    Gust,
)
from .plant import (  # noqa: F401 (re-exported)
    ActuatorParams,
    EnvironmentParams,
    InitialState,
    MainDrumParams,
    SteeringDrumParams,
    TetherParams,
    WingParams,
)
from .schema import (  # noqa: F401 (re-exported: kite_gu.core.params.validate, ...)
    choice,
    cross_rule,
    from_mapping,
    param,
    record,
    replace_path,
    seq,
    sub,
    to_mapping,
    validate,
)
from .schema import describe as _describe
from .sensors import (  # noqa: F401 (re-exported)
    AnemometerParams,
    EncoderParams,
    LineAngleSensorParams,
    LoadCellParams,
    SensorParams,
)
from .sim import SimParams
from .sources import PAPER_CTRL, PAPER_SYS
from .sources import TUNED as _TUNED
from .wind import WindParams

# --------------------------------------------------------------------------------------------
# Records
# --------------------------------------------------------------------------------------------


@record
class TractionParams:
    """Figure-eight crosswind flight by target points (FaZg13, as the paper's ``sec:results``)."""

    gain: float = param(
        0.224,
        "m/rad",
        "velocity angle feedback gain K_c in traction: delta_ref = K_c (gamma_ref - gamma)",
        0.0,
        5.0,
        lo_open=True,
        source="paper's 0.056 m/rad times the reference simulator's output scale 4 "
        "(docs/control.md: 0.056 does not turn the wing up against gravity here)",
    )
    launch_gain: float = param(
        0.5,
        "m/rad",
        "K_c at the start of a traction phase, until the wing is downwind "
        "(|phi - phi_W| < target_azimuth)",
        0.0,
        5.0,
        lo_open=True,
        source="paper, sec:results (K_c kept higher after the retraction); value chosen",
    )
    delta_max: float = param(
        1.0, "m", "saturation of delta_ref in traction", 0.0, lo_open=True, source=_TUNED
    )
    elevation_floor: float = param(
        0.35,
        "rad",
        "the eights' target elevation is raised while the wing flies below this (in light wind "
        "they sag below their targets)",
        0.0,
        1.0,
        source=_TUNED,
    )
    floor_raise_gain: float = param(
        1.0,
        "1/s",
        "growth of that raise per rad below the floor per second",
        0.0,
        source=_TUNED,
    )
    floor_lookahead: float = param(
        1.0,
        "s",
        "the floor test uses the elevation this far ahead at the present descent rate",
        0.0,
        source=_TUNED,
    )
    floor_raise_decay: float = param(
        0.002,
        "rad/s",
        "decay of the raise while the wing is above the floor",
        0.0,
        source=_TUNED,
    )
    max_floor_raise: float = param(
        0.4, "rad", "largest raise (0: never raised)", 0.0, 1.2, source=_TUNED
    )
    power_limit_fraction: float = param(
        0.9,
        "-",
        "share of the main drum's power limit (main_drum.power_max) above which the eights' "
        "target elevation is raised",
        0.0,
        1.0,
        lo_open=True,
        source=_TUNED,
    )
    power_raise_rate: float = param(
        0.2,
        "rad/s",
        "rate of that raise per unit of relative excess power (and of its decay below)",
        0.0,
        source=_TUNED,
    )
    max_power_raise: float = param(
        0.5,
        "rad",
        "largest raise of the target elevation (0: never raised)",
        0.0,
        1.2,
        source=_TUNED,
    )
    gain_reference_force: float = param(
        600.0,
        "N",
        "below this aerodynamic load (measured line force + m_g g sin(theta)) the traction "
        "gains rise as sqrt(reference / load): the steering gain K of eqn:GammaDotLawCoeffs1 "
        "falls with the apparent wind (0: fixed gains)",
        0.0,
        source=_TUNED,
    )
    max_gain_scale: float = param(2.5, "-", "upper bound of that rise", 1.0, source=_TUNED)
    gravity_compensation: str = choice(
        "none",
        ("load", "none"),
        "in traction, transition and the recoveries, add the steering that cancels the turn "
        "gravity gives the wing (term T of eqn:GammaDotLaw over its gain K), with the "
        "aerodynamic load from the measured line force: -d_s m_g g cos(theta) sin(gamma) / "
        "(F + m_g g sin(theta)); none: the bearing law alone",
        source="chosen: in light wind the weight of wing and lines makes the eights sag "
        "(docs/control.md)",
    )
    target_azimuth: float = param(
        0.3,
        "rad",
        "targets at phi_W -+ this azimuth (switching when the wing passes them)",
        0.0,
        1.5,
        lo_open=True,
        source="reference group's public simulator (0.3 rad)",
    )
    target_elevation: float = param(
        0.5,
        "rad",
        "target elevation at target_reference_length of line",
        0.0,
        1.4,
        source="chosen; the public simulator's 0.3 rad at 50 m flies eights at 0.2-0.3 rad here",
    )
    target_reference_length: float = param(
        50.0, "m", "line length at which the targets sit at target_elevation", 1.0
    )
    target_elevation_slope: float = param(
        0.002,
        "rad/m",
        "target elevation rise per metre of line beyond target_reference_length",
        0.0,
        0.05,
        source=_TUNED,
    )


@record
class TransitionParams:
    """From figure-eights to the border of the wind window by a target point there."""

    gain: float = param(
        0.8,
        "m/rad",
        "K_c while flying to the border target",
        0.0,
        5.0,
        lo_open=True,
        source=_TUNED,
    )
    target_azimuth: float = param(
        math.pi / 2,
        "rad",
        "target at phi_W + side * this azimuth and theta_ref: the border of the wind window, "
        "as in the paper's experiments",
        0.5,
        2.5,
        source="paper, sec:results (a new target point at the border of the wind window)",
    )
    target_lead: float = param(
        0.3,
        "rad",
        "the target sits at most this far ahead of the wing's own angle from the wind (never "
        "beyond target_azimuth): the wing climbs to theta_ref first, where the wind has a "
        "smaller radial part and the line force is lower, then moves out along theta_ref "
        "(0: the fixed target)",
        0.0,
        2.5,
        source=_TUNED,
    )
    feedback: str = choice(
        "gamma_r",
        ("gamma_r", "gamma"),
        "velocity angle the bearing law feeds back: the regularized one (eqn:Gamma_reg), which "
        "stays defined as the wing slows down at the border, or gamma (eqn:Gamma)",
        source="paper, fig:GAvsGAreg_PwrCycle_SKPdata (gamma is undefined at the border)",
    )
    reel_in_start_azimuth: float = param(
        0.3,
        "rad",
        "the line is reeled in at reeling.transition_speed while side * (phi - phi_W) is below "
        "this, then ever faster ...",
        0.0,
        2.5,
        source=_TUNED,
    )
    reel_in_full_azimuth: float = param(
        1.4,
        "rad",
        "... up to reeling.retraction_speed at this angle from the wind (the reel-in speed "
        "that holds a static wing moves it outwards, docs/control.md)",
        0.0,
        2.5,
        source=_TUNED,
    )
    done_azimuth: float = param(
        1.0,
        "rad",
        "the retraction controller takes over once the wing is static near theta_ref (below) "
        "and side * (phi - phi_W) exceeds this (out of the power zone; low, so that an error of "
        "the estimated wind direction does not keep a static wing from being handed over)",
        0.3,
        2.5,
        source=_TUNED,
    )
    done_dwell: float = param(
        1.0,
        "s",
        "... for this long without a break (a slow moment of a turn is not a static wing); "
        "also the time constant of the low-pass on the estimated tangential speed",
        0.0,
        source=_TUNED,
    )
    operating_point: str = choice(
        "equilibrium",
        ("equilibrium", "none"),
        "equilibrium: where the static wing at theta_ref sits for the estimated wind and the "
        "scheduled reel-in speed (reel-in table, kite_gu.core.reel_limit) is nearer the wind "
        "than the border (slow reel-in, strong wind), the target, the end of the ramp and the "
        "hand-over move there (done_margin short of it); none: the angles above as given",
        source=_TUNED,
    )
    done_margin: float = param(
        0.1,
        "rad",
        "with operating_point equilibrium: the hand-over comes this far short of the static "
        "position's azimuth at the latest",
        0.0,
        1.0,
        source=_TUNED,
    )
    done_elevation_error: float = param(
        0.2,
        "rad",
        "... and |theta - theta_ref| is below this",
        0.0,
        lo_open=True,
        source=_TUNED,
    )
    done_speed: float = param(
        3.0,
        "m/s",
        "... and the wing's tangential speed r sqrt(theta_dot^2 + cos^2(theta) phi_dot^2) is "
        "below this (the elevation controller expects a nearly static wing)",
        0.0,
        lo_open=True,
        source=_TUNED,
    )
    timeout: float = param(
        45.0,
        "s",
        "the retraction controller takes over after this long anyway",
        0.0,
        lo_open=True,
    )


@record
class RetractionParams:
    """Both retraction controllers of ``sec:Automatic_Retraction``."""

    controller: str = choice(
        "elevation",
        ("elevation", "velocity_angle"),
        "retraction controller: elevation dynamics (eqn:K_statefeedback) or regularized "
        "velocity angle (eqn:GA_Ref_Retract, eqn:VelocityAngleCtrlLaw)",
    )
    side: str = choice(
        "left",
        ("left", "right", "nearest"),
        "border of the wind window: left (phi - phi_W = +pi/2), right, or the one the wing "
        "is nearer when the traction phase ends",
    )
    gain: float = param(
        0.6,
        "m/rad",
        "gamma_r feedback gain K_c (retraction)",
        0.0,
        lo_open=True,
        source="paper's 0.28 m/rad about doubled: with 0.28 the wing sags to 0.19 rad in "
        "retraction and crashes after it (docs/control.md)",
    )
    velocity_angle_reference: str = choice(
        "static",
        ("static", "border"),
        "the regularized velocity angle eqn:GA_Ref_Retract is taken about: border = pi/2, the "
        "static wing's at the border (the paper); static = the static wing's orientation beta "
        "(eqn:beta) at the wing's own azimuth from the wind, which equals pi/2 at the border; "
        "gamma_min and gamma_max move with it",
        source="chosen: upwind of the border (fast reel-in, a lull) a static wing has gamma_r "
        "above pi/2 and the paper's reference steers it up to the zenith (docs/control.md)",
    )
    k_theta: float = param(
        -2.5,
        "-",
        "gamma_r reference gain K_theta (retraction), < 0",
        hi=0.0,
        hi_open=True,
        source=PAPER_CTRL,
    )
    gamma_min: float = param(
        0.1,
        "rad",
        "lower saturation of gamma_r_ref (left side; mirrored on the right): the climb command; "
        "at rest the law steers at most K_c (gamma_min - gamma_r), which must exceed the "
        "steering that holds a low wing (docs/control.md)",
        0.0,
        math.pi,
        source=_TUNED,
    )
    gamma_max: float = param(
        math.pi / 2 + 0.8,
        "rad",
        "upper saturation of gamma_r_ref (left side; mirrored on the right)",
        0.0,
        math.pi,
        source=_TUNED,
    )
    k_sf: tuple[float, ...] = param(
        (-1.4, -4.6),
        "m/rad, m s/rad",
        "state feedback gains [k1, k2] as printed in the paper (see k_sf_convention)",
        source=PAPER_CTRL,
    )
    k_sf_convention: str = choice(
        "printed",
        ("printed", "proposition1"),
        "input sign the gains belong to: 'printed' = B = [0, -C] of eqn:UncertainLinSystem "
        "(the table's negative gains), 'proposition1' = B = [0, +C] (positive gains); either "
        "way the law applied to the wing is delta_ref = delta_eq - K x' with K > 0",
        source="docs/control.md (sign trap)",
    )
    elevation_gains: str = choice(
        "scheduled",
        ("scheduled", "fixed"),
        "elevation controller gains: scheduled = K = scheduled_gains / C_hat with C_hat the "
        "plant gain of Proposition 1 from the measured line force (eqn:C_gain with the "
        "aerodynamic load measured), so the loop is the same at every wind and line length; "
        "fixed = k_sf as given",
        source="chosen: eqn:C_gain varies about 30-fold over 3-10 m/s and 50-150 m of line "
        "(docs/control.md)",
    )
    scheduled_gains: tuple[float, ...] = param(
        (0.3, 1.5),
        "1/s^2, 1/s",
        "normalized state feedback gains [kappa_1, kappa_2] = C [k1, k2] (elevation_gains "
        "scheduled): the closed loop's theta_ddot = -kappa_1 dtheta - kappa_2 theta_dot + ...",
        0.0,
        lo_open=True,
        source=_TUNED,
    )
    integral_gain: float = param(
        0.0,
        "1/s^3",
        "normalized integral gain kappa_i on theta_ref - theta (delta_I' = -(kappa_i / C_hat) "
        "(theta_ref - theta)); takes out the steady offset the feed-forward misses (0: none)",
        0.0,
        source=_TUNED,
    )
    integral_limit: float = param(
        0.3,
        "m",
        "bound on the integral term (anti-windup; the integration also stops while delta_ref "
        "saturates)",
        0.0,
        source=_TUNED,
    )
    feedforward: str = choice(
        "load",
        ("load", "none"),
        "feed-forward delta_eq of the elevation controller: from the measured line force "
        "(Proposition 1 at rest: delta_eq = -d_s m_g g cos(theta_ref) / (F + m_g g "
        "sin(theta_ref))), or none",
        source="paper: the law is linearized around an equilibrium point; docs/control.md",
    )
    velocity_angle_feedforward: str = choice(
        "load",
        ("load", "none"),
        "the same feed-forward added to the velocity-angle law (none: the paper's law, whose "
        "steady bias the paper names as the reason for its larger tracking error)",
        source="chosen: mean tracking error 0.02-0.06 rad instead of 0.07-0.42 at 4-8 m/s "
        "(docs/control.md)",
    )
    max_steering: float = param(
        1.0, "m", "saturation of delta_ref in retraction", 0.0, lo_open=True, source=_TUNED
    )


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
    max_line_force: float = param(
        2500.0,
        "N",
        "above this line force the drum pays line out at low torque (torque_min)",
        0.0,
        lo_open=True,
        source="main drum torque limit 480 N m / 0.16 m = 3 kN, with a margin",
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


@record
class ReelingParams:
    """Torque reeling of the main drum (``ssec:Retr_Reeling``)."""

    traction_coefficient: float = param(
        0.0,
        "kg/m",
        "Ccal of eqn:T_mot_opt; 0 = from the estimator's C_L, E_eq, A and rho (eqn:CWTFmodel)",
        0.0,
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


# Estimator settings (used by core/estimator.py).
DIRECTION_SOURCES = ("auto", "anemometer", "traction")

_FILTER_SRC = "chosen: rate error about 0.01-0.02 rad/s in simulated figure-eights (tests)"


@record
class EstimatorParams:
    """Settings of :class:`Estimator` (SI units, radians)."""

    # --- angle filters (phi, theta) ---------------------------------------------------------
    angle_jerk_psd: float = param(
        2.0,
        "rad^2/s^5",
        "spectral density of the white jerk driving the phi and theta filters",
        0.0,
        lo_open=True,
        source=_FILTER_SRC,
    )
    angle_noise_std: float = param(
        0.0035,
        "rad",
        "line angle sensor noise std (measurement noise of the angle filters)",
        0.0,
        lo_open=True,
        source="line angle sensor (sensors.LineAngleSensorParams, 0.2 deg)",
    )
    angle_rate_init_std: float = param(
        1.0, "rad/s", "initial std of an angle rate (filter start)", 0.0, lo_open=True
    )
    angle_accel_init_std: float = param(
        1.0, "rad/s^2", "initial std of an angular acceleration", 0.0, lo_open=True
    )
    # --- line length filter -----------------------------------------------------------------
    length_jerk_psd: float = param(
        5.0,
        "m^2/s^5",
        "spectral density of the white jerk driving the line length filter",
        0.0,
        lo_open=True,
        source="chosen: reel accelerations of a few m/s^2 at phase switches",
    )
    length_noise_std: float = param(
        0.002,
        "m",
        "main drum encoder length noise std",
        0.0,
        lo_open=True,
        source="drum encoders (sensors.EncoderParams)",
    )
    speed_noise_std: float = param(
        0.02,
        "m/s",
        "main drum encoder speed noise std",
        0.0,
        lo_open=True,
        source="drum encoders (sensors.EncoderParams)",
    )
    length_rate_init_std: float = param(
        2.0, "m/s", "initial std of the reel-out speed", 0.0, lo_open=True
    )
    length_accel_init_std: float = param(
        2.0, "m/s^2", "initial std of the reel acceleration", 0.0, lo_open=True
    )
    # --- gamma_r ----------------------------------------------------------------------------
    c_fixed: float = param(
        0.0,
        "1/s",
        "regularization constant c of eqn:Gamma_reg; 0 means automatic: c = W_est / r_est",
        0.0,
        10.0,
        source="paper, ssec:Velocity_Angle_Based_Retraction (c about W0 / r)",
    )
    c_scale: float = param(
        1.0,
        "-",
        "factor on the automatic c = W_est / r (the paper: the behaviour is not sensitive to c; "
        "the reproduction sweeps this 0.5-2)",
        0.0,
        10.0,
        lo_open=True,
        source="paper, ssec:Velocity_Angle_Based_Retraction",
    )
    c_fallback: float = param(
        0.05,
        "1/s",
        "c used in automatic mode while no wind speed estimate is valid",
        0.0,
        10.0,
        lo_open=True,
        source="5 m/s over 100 m of line (paper, sec:results)",
    )
    # --- input health -----------------------------------------------------------------------
    line_angle_timeout: float = param(
        0.1, "s", "line angles are stale after this long without a good sample", 0.0, lo_open=True
    )
    drum_timeout: float = param(
        0.1, "s", "drum encoders are stale after this long", 0.0, lo_open=True
    )
    load_cell_timeout: float = param(
        0.1, "s", "load cell is stale after this long", 0.0, lo_open=True
    )
    anemometer_timeout: float = param(
        1.0, "s", "anemometer is stale after this long (it samples at 10 Hz)", 0.0, lo_open=True
    )
    wind_hold: float = param(
        60.0,
        "s",
        "a stale anemometer's last (low-passed) wind is used this long before the estimate "
        "becomes invalid (direction_source anemometer)",
        0.0,
        source="chosen: the wind direction changes over minutes; a dropout of the anemometer "
        "must not stop the crosswind flight (docs/faults.md)",
    )
    sync_timeout_wall: float = param(
        0.5,
        "s",
        "estimator_node: wall time a stamp waits for its line angles and drums before it is "
        "estimated with what arrived; that stream then counts as dropped out and later stamps "
        "do not wait for it until it is back",
        0.0,
        lo_open=True,
        source="chosen: far above the usual gap between the two topics of one step (tens of "
        "microseconds) and the scheduling stalls of a loaded machine, so a late sample is not "
        "taken for a dropout; paid once per dropout",
    )
    input_timeout_wall: float = param(
        1.0,
        "s",
        "estimator_node: wall time without line angles or drums after which it reports the "
        "input lost on /diagnostics (sim time may stand still meanwhile)",
        0.05,
        source="chosen: as control.supervisor.input_timeout_wall",
    )
    # --- wind -------------------------------------------------------------------------------
    direction_source: str = choice(
        "auto",
        DIRECTION_SOURCES,
        "wind direction used for gamma_r and by the supervisor, reported as phi_w: auto = the "
        "traction fit while it is valid (the direction where the wing flies, from the "
        "figure-eights' line force), else the anemometer; anemometer or traction alone",
        source="paper, ssec:Velocity_Angle_Based_Retraction: the direction at the wing from "
        "ground sensors or from the traction phase's line force (ZFM_TCST14); the ground "
        "anemometer can be 0.3 rad off the wing's wind (docs/control.md)",
    )
    wind_speed_source: str = choice(
        "auto",
        ("auto", "anemometer", "traction"),
        "wind speed at the wing reported as wind_speed and used for c (eqn:Gamma_reg) and the "
        "reel-in speed limit: auto = the traction fit while it is valid (it measures the wind "
        "where the wing flies), else the anemometer extrapolated with shear_exponent",
        source="chosen: the ground anemometer under-reads a sheared wind (paper, sec:results)",
    )
    force_time_constant: float = param(
        0.5,
        "s",
        "time constant of the load-cell low-pass reported as line_force (the elevation "
        "controller's feed-forward and gain schedule)",
        0.0,
        lo_open=True,
        source="chosen: averages the 5 N noise and gusts, follows the retraction's slow changes",
    )
    anemometer_time_constant: float = param(
        10.0,
        "s",
        "time constant of the anemometer low-pass (wind vector and speed)",
        0.0,
        lo_open=True,
        source="chosen: averages out gusts, follows slow direction changes",
    )
    anemometer_height: float = param(
        5.0, "m", "anemometer height z_a", 0.1, 100.0, source="paper, fig:GS1_front (about 5 m)"
    )
    shear_exponent: float = param(
        0.0,
        "-",
        "power-law shear W(z) = W_a (z / z_a)^a for the wing wind (about 0.14 over open land)",
        0.0,
        1.0,
        source="paper, eqn:L_W (uniform wind) and the simulator's default",
    )
    min_height: float = param(
        0.5, "m", "heights below this use the wind at this height", 0.01, 100.0
    )
    # --- traction force model (eqn:CWTFmodel) -----------------------------------------------
    air_density: float = param(
        1.2, "kg/m^3", "air density rho", 0.0, lo_open=True, source=PAPER_SYS
    )
    wing_area: float = param(9.0, "m^2", "wing area A", 0.0, lo_open=True, source=PAPER_SYS)
    lift_coefficient: float = param(
        0.8,
        "-",
        "C_L in traction",
        0.0,
        lo_open=True,
        source="paper, sec:results: C_L = 0.8 fitted to flight data",
    )
    efficiency: float = param(
        3.5,
        "-",
        "equivalent efficiency E_eq in traction",
        0.0,
        lo_open=True,
        source="paper, sec:results: E_eq = 3.2-3.7 fitted to flight data",
    )
    gravity_mass: float = param(
        3.5,
        "kg",
        "mass whose weight the line carries besides the traction force (wing + half the lines)",
        0.0,
        source="wing 2.45 kg (tab:system_params) + half of three 100 m lines",
    )
    traction_window: float = param(
        20.0,
        "s",
        "length of the sliding window of the traction fit (a few figure-eights)",
        0.0,
        lo_open=True,
        source="chosen: 3-4 figure-eights of about 6 s",
    )
    traction_min_samples: int = param(
        300, "-", "minimum samples in the window for a traction estimate", 3
    )
    traction_min_phi_spread: float = param(
        0.1,
        "rad",
        "minimum circular std of phi in the window (the fit needs crosswind motion)",
        0.0,
        lo_open=True,
        source="chosen: figure-eights of +-0.3 rad have about 0.2 rad",
    )
    traction_hold: float = param(
        120.0,
        "s",
        "a traction estimate stays valid this long after its last traction data (retraction)",
        0.0,
    )

    def traction_coefficient(self) -> float:
        """``Ccal`` of ``eqn:CWTFmodel`` from ``rho, A, C_L, E_eq`` [kg/m]."""
        return laws.traction_coefficient(
            self.air_density, self.wing_area, self.lift_coefficient, self.efficiency
        )


@record
class SystemParams:
    wing: WingParams = sub(WingParams)
    tether: TetherParams = sub(TetherParams)
    environment: EnvironmentParams = sub(EnvironmentParams)
    actuator: ActuatorParams = sub(ActuatorParams)
    main_drum: MainDrumParams = sub(MainDrumParams)
    steering_drums: SteeringDrumParams = sub(SteeringDrumParams)
    wind: WindParams = sub(WindParams)
    sensors: SensorParams = sub(SensorParams)
    sim: SimParams = sub(SimParams)
    estimator: EstimatorParams = sub(EstimatorParams)
    control: ControlParams = sub(ControlParams)


# --------------------------------------------------------------------------------------------
# Cross-field rules and loading
# --------------------------------------------------------------------------------------------


def _retraction_rules(c: RetractionParams, path: str) -> None:
    if len(c.k_sf) != 2:
        raise ConfigError(f"{path}k_sf: expected two gains [k1, k2], got {c.k_sf}")
    if len(c.scheduled_gains) != 2:
        raise ConfigError(
            f"{path}scheduled_gains: expected two gains [kappa_1, kappa_2], got {c.scheduled_gains}"
        )
    sign = -1.0 if c.k_sf_convention == "printed" else 1.0
    if not all(sign * k > 0.0 for k in c.k_sf):
        want = "negative" if sign < 0 else "positive"
        raise ConfigError(
            f"{path}k_sf: {list(c.k_sf)} has the wrong sign for k_sf_convention "
            f"'{c.k_sf_convention}' (both gains must be {want}; see docs/control.md)"
        )
    if not c.gamma_min < 0.5 * math.pi < c.gamma_max:
        raise ConfigError(
            f"{path}gamma_min/gamma_max: need gamma_min < pi/2 < gamma_max, got "
            f"[{c.gamma_min}, {c.gamma_max}] (reversed or not around the border)"
        )


def _transition_rules(c: TransitionParams, path: str) -> None:
    if not c.reel_in_start_azimuth < c.reel_in_full_azimuth:
        raise ConfigError(
            f"{path}reel_in_start_azimuth: {c.reel_in_start_azimuth} rad must be below "
            f"reel_in_full_azimuth {c.reel_in_full_azimuth} rad"
        )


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


def _reeling_rules(c: ReelingParams, path: str) -> None:
    if not c.torque_min < c.torque_max:
        raise ConfigError(
            f"{path}torque_min: {c.torque_min} N m must be below torque_max {c.torque_max} N m"
        )


def _system_rules(s: SystemParams, path: str) -> None:
    limit = s.actuator.delta_max * s.actuator.k_delta
    if limit >= s.wing.span:
        raise ConfigError(
            f"{path}actuator.delta_max: K_delta*delta_max = {limit} m must be "
            f"below the wing span {s.wing.span} m (roll psi = asin(delta/d_s))"
        )
    c = s.control
    if c.reeling.torque_max > s.main_drum.torque_max:
        raise ConfigError(
            f"{path}control.reeling.torque_max: {c.reeling.torque_max} N m exceeds the motor's "
            f"main_drum.torque_max {s.main_drum.torque_max} N m"
        )
    if c.supervisor.min_length <= s.sim.min_tether_length:
        raise ConfigError(
            f"{path}control.supervisor.min_length: {c.supervisor.min_length} m must be above "
            f"sim.min_tether_length {s.sim.min_tether_length} m"
        )
    if s.sim.initial.r < s.sim.min_tether_length:
        raise ConfigError(
            f"{path}sim.initial.r: {s.sim.initial.r} m is below "
            f"sim.min_tether_length {s.sim.min_tether_length} m"
        )


# Run by validate() after the field checks of each record of that type.
cross_rule(RetractionParams)(_retraction_rules)
cross_rule(TransitionParams)(_transition_rules)
cross_rule(SupervisorParams)(_supervisor_rules)
cross_rule(ReelingParams)(_reeling_rules)
cross_rule(SystemParams)(_system_rules)


def load_params(source: str | Path | Mapping[str, Any] | None = None) -> SystemParams:
    """Load :class:`SystemParams` from a YAML file or a mapping; missing keys keep defaults."""
    if source is None:
        return SystemParams()
    if isinstance(source, Mapping):
        return from_mapping(SystemParams, source)
    import yaml

    path = Path(source)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read parameter file ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from None
    try:
        return from_mapping(SystemParams, data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def describe(record_cls: type = SystemParams, prefix: str = "") -> list[tuple[str, ...]]:
    """Rows (dotted name, default, unit, range, description, source) of every field."""
    return _describe(record_cls, prefix)
