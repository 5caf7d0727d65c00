"""The steering controllers of the three flight phases (``kite_gu.core.control``): traction
(figure-eights), transition (to the border of the wind window) and retraction.
"""

from __future__ import annotations

import math

from ..errors import ConfigError
from .schema import choice, cross_rule, param, record
from .sources import PAPER_CTRL
from .sources import TUNED as _TUNED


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


@cross_rule(TransitionParams)
def _transition_rules(c: TransitionParams, path: str) -> None:
    if not c.reel_in_start_azimuth < c.reel_in_full_azimuth:
        raise ConfigError(
            f"{path}reel_in_start_azimuth: {c.reel_in_start_azimuth} rad must be below "
            f"reel_in_full_azimuth {c.reel_in_full_azimuth} rad"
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


@cross_rule(RetractionParams)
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
