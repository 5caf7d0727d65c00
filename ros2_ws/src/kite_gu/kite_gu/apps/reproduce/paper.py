"""The paper's values, the criteria the claims are judged by, the variants flown and the
ids of every claim (``sec:results``)."""

from __future__ import annotations

import math

from kite_gu.core import robust as rb

CONTROLLERS = ("elevation", "velocity_angle")
#: the paper's velocity-angle law (eqn:GA_Ref_Retract about pi/2, eqn:VelocityAngleCtrlLaw
#: without feed-forward) with the flown gain K_c: a variant flown for the comparisons
PAPER_LAW = "velocity_angle_paper"
PAPER_LAW_OVERRIDES = (
    ("control.retraction.velocity_angle_reference", "border"),
    ("control.retraction.velocity_angle_feedforward", "none"),
)
#: the variants of the comparisons (scenario and sweeps)
VARIANTS = (*CONTROLLERS, PAPER_LAW)
CONTROLLER_LABEL = {
    "elevation": "elevation (state feedback, eqn:K_statefeedback)",
    "velocity_angle": "regularized velocity angle (eqn:VelocityAngleCtrlLaw)",
    PAPER_LAW: "the paper's regularized velocity-angle law (reference pi/2, no feed-forward)",
}

# Paper values (sec:results, ssec:Retr_Reeling, fig:Exp_PwrCycle_wCWTF, tab:control_params_Ctrl).
PAPER_WIND_SPEED = 5.0  # W0 [m/s]
PAPER_REEL_IN_SPEED = 2.5  # [m/s]
PAPER_SWITCH_TO_RETRACTION = 73.0  # [s], "Around 73 s, the controller switches ..."
PAPER_SWITCH_TO_TRACTION = 138.0  # [s], "Around 138 s, the controller switches ..."
PAPER_C_L = 0.8
PAPER_E_EQ = (3.2, 3.7)
PAPER_K_SF = (-1.4, -4.6)  # [m/rad, m s/rad], printed sign (B = [0, -C])
PAPER_K_C = 0.28  # [m/rad] gamma_r feedback gain (retraction)
PAPER_LQ_POINT = {"theta_ref": 1.0, "r": 150.0, "r_dot": -2.5, "c_theta": 0.15}
PAPER_ROLL_MAX = math.radians(18.0)  # [rad] "the roll angle was within +-18 deg"
PAPER_C_SCALES = (0.5, 0.75, 1.0, 1.5, 2.0)  # factors on c = W_est / r of eqn:Gamma_reg

# Criteria (stated in each claim).
TRACKING_LIMIT = 0.2  # [rad] mean |theta_ref - theta| over a retraction
TIMING_TOLERANCE = 10.0  # [s] phase switch times beside the paper's
FORCE_RATIO_LIMIT = 0.5  # mean retraction force / mean traction force
FIT_TOLERANCE = 0.2  # relative, fitted C_L and E_eq versus the simulator's means
HELD_OUT_TOLERANCE = 0.1  # relative, mean model force vs measured on held-out traction data
PAPER_FIT_TOLERANCE = 0.2  # relative, fitted values versus the paper's
LQ_TOLERANCE = 0.1  # relative, LQ gains at the paper's operating point versus the table's
TURBULENCE_INTENSITY = 0.1  # relative std of each turbulence component (WindParams)
THETA_REF_CHECK = 1.0  # [rad] elevation of the maximum-reel-in-speed check
R_CHECK = 150.0  # [m] line length of the maximum-reel-in-speed check
#: gamma_r ~ gamma where the wing's tangential speed exceeds this many times the wind at the
#: wing: with c r = W the regularization moves the angle by at most asin(W / v) (pi/6 here)
FAST_SPEED_RATIO = 2.0
#: ... and the wing is static where it is below this fraction of the wind at the wing: the
#: regularization then outweighs the wing's own motion ten to one (within asin(0.1) of beta)
STATIC_SPEED_RATIO = 0.1
GAMMA_MEDIAN_LIMIT = 0.1  # [rad] median |gamma_r - gamma| in fast crosswind flight
GAMMA_P95_LIMIT = math.asin(1.0 / FAST_SPEED_RATIO)  # [rad] its 95th percentile
#: "near pi/2" at the static border position: the border region of the robustness analysis
BORDER_OFFSET_LIMIT = rb.RetractionUncertainty().phi_offset_max  # [rad]
C_SCALE_BAND = 0.05  # [rad] largest spread of the mean tracking errors over the c sweep
FORCE_DROP_MIN, FORCE_DROP_MAX = 2.0, 3.0  # "the force drops by a factor of two to three"

#: the paper's experiments as scenario files (config/scenarios/): number -> (file, figure,
#: retraction controller, the paper's fitted E_eq)
EXPERIMENTS = {
    1: ("experiment1.yaml", "fig:Exp_PwrCycle_GAreg", "velocity_angle", 3.7),
    2: ("experiment2.yaml", "fig:Exp_PwrCycle_ElCtrl", "elevation", 3.2),
}

CLAIM_IDS = tuple(
    [
        f"scenario.{c}.{k}"
        for c in CONTROLLERS
        for k in (
            "cycles_complete",
            "theta_tracking",
            "phi_past_border",
            "net_energy_positive",
            "retraction_force_ratio",
            "phase_timing",
        )
    ]
    + [
        "scenario.elevation_tracks_better",
        "tracking.reel_speed",
        "tracking.reel_speed.feasible",
        "tracking.wind_speed",
        "tracking.wind_speed.feasible",
        "loyd.force_model_fit",
        "loyd.c_l",
        "loyd.e_eq",
        "loyd.paper_values",
        "turbulence.elevation",
        "turbulence.velocity_angle",
        "bad_input.min_length",
        "bad_input.k_sf_sign",
        "bad_input.gamma_limits",
        "certificate.elevation",
        "certificate.velocity_angle",
        "lq.table_gains",
        "gamma_r.crosswind",
        "gamma_r.static",
        "roll.elevation",
        "roll.velocity_angle",
        "regularization.c_insensitive",
    ]
    + [
        f"experiment{n}.{k}"
        for n in EXPERIMENTS
        for k in ("cycles_complete", "force_drop", "net_energy_positive", "force_model_values")
    ]
    + ["experiment2.pitch_effect"]
)
