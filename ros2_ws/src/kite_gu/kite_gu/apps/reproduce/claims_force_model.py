"""The traction force model ``eqn:CWTFmodel`` fitted to traction data and its claims
(``fig:Exp_PwrCycle_wCWTF``)."""

from __future__ import annotations

import math

import numpy as np

from kite_gu.core import control as ctl
from kite_gu.core import laws, runner
from kite_gu.core.params import SystemParams

from .claims_common import claim
from .paper import FIT_TOLERANCE, HELD_OUT_TOLERANCE, PAPER_C_L, PAPER_E_EQ, PAPER_FIT_TOLERANCE


def loyd_fit(series: dict, params: SystemParams) -> dict:
    """Fit ``eqn:CWTFmodel`` to traction-phase samples of ``series``, as the paper did with
    "a fraction of the data set" (``fig:Exp_PwrCycle_wCWTF``).

    The traction samples are split in time into a first half (fit) and a second half (held
    out). On the fit half: ``Ccal`` by least squares of ``F = Ccal (W^r - r_dot)^2``, ``E_eq``
    by least squares of ``|v_tangential| = E_eq (W^r - r_dot)`` (Loyd's crosswind speed
    ratio), ``C_L`` from both via :func:`kite_gu.core.laws.traction_coefficient`, and the
    simulator's means of ``C_L`` and ``E_eq = C_L/C_D,eq`` over the same samples. On the held
    out half: mean model force over mean measured force, per-sample ``R^2`` and the ratio of
    the standard deviations (the model does not follow the speed changes along a
    figure-eight, so it varies less).
    """
    idx = np.flatnonzero(series["phase"] == runner.PHASE_CODE[ctl.TRACTION])
    half = idx.size // 2
    u_all = series["wind_radial"] - series["r_dot"]
    f_all, v_all = series["force"], series["tangential_speed"]

    fi, ho = idx[:half], idx[half:]
    u, f, v = u_all[fi], f_all[fi], v_all[fi]
    x = u * u
    ccal = float(np.sum(f * x) / np.sum(x * x))
    e_fit = float(np.sum(v * u) / np.sum(u * u))
    rho, area = params.environment.air_density, params.wing.area
    c_l_fit = ccal / laws.traction_coefficient(rho, area, 1.0, e_fit)
    c_l_sim = float(np.mean(series["c_l"][fi]))
    e_sim = float(np.mean(series["e_eq"][fi]))
    big = u > 1.0

    def r2(meas: np.ndarray, model: np.ndarray) -> float:
        return float(1.0 - np.sum((meas - model) ** 2) / np.sum((meas - np.mean(meas)) ** 2))

    f_ho, model_ho = f_all[ho], ccal * u_all[ho] ** 2
    return {
        "fit_samples": int(fi.size),
        "fit_window_s": [float(series["t"][fi[0]]), float(series["t"][fi[-1]])],
        "held_out_samples": int(ho.size),
        "held_out_window_s": [float(series["t"][ho[0]]), float(series["t"][ho[-1]])],
        "ccal_fit_kg_per_m": ccal,
        "r2_fit": r2(f, ccal * x),
        "r2_held_out": r2(f_ho, model_ho),
        "held_out_mean_force_N": float(np.mean(f_ho)),
        "held_out_mean_model_N": float(np.mean(model_ho)),
        "held_out_mean_model_over_measured": float(np.mean(model_ho) / np.mean(f_ho)),
        "held_out_std_model_over_measured": float(np.std(model_ho) / np.std(f_ho)),
        "e_eq_fit": e_fit,
        "speed_ratio_median": float(np.median(v[big] / u[big])) if big.any() else math.nan,
        "c_l_fit": float(c_l_fit),
        "c_l_sim_mean": c_l_sim,
        "e_eq_sim_mean": e_sim,
        "ccal_from_sim_means_kg_per_m": laws.traction_coefficient(rho, area, c_l_sim, e_sim),
        "estimator_c_l": params.estimator.lift_coefficient,
        "estimator_e_eq": params.estimator.efficiency,
    }


def loyd_claims(fit: dict) -> list[dict]:
    """Claims of the traction force model fit (``eqn:CWTFmodel``)."""
    rel_cl = abs(fit["c_l_fit"] - fit["c_l_sim_mean"]) / fit["c_l_sim_mean"]
    rel_e = abs(fit["e_eq_fit"] - fit["e_eq_sim_mean"]) / fit["e_eq_sim_mean"]
    cl_ok = abs(fit["c_l_fit"] - PAPER_C_L) <= PAPER_FIT_TOLERANCE * PAPER_C_L
    e_lo = PAPER_E_EQ[0] * (1.0 - PAPER_FIT_TOLERANCE)
    e_hi = PAPER_E_EQ[1] * (1.0 + PAPER_FIT_TOLERANCE)
    e_ok = e_lo <= fit["e_eq_fit"] <= e_hi
    return [
        claim(
            "loyd.force_model_fit",
            "eqn:CWTFmodel, fig:Exp_PwrCycle_wCWTF",
            "the simplified traction force model corresponds well to the force during the "
            "traction phase",
            "good correspondence in traction (slight underestimate); less variability than "
            "the measurement",
            "Ccal fitted by least squares of F = Ccal (W^r - r_dot)^2 on the first half of the "
            "traction samples; on the held-out second half the mean model force is within "
            f"{HELD_OUT_TOLERANCE:.0%} of the mean measured force",
            fit,
            abs(fit["held_out_mean_model_over_measured"] - 1.0) <= HELD_OUT_TOLERANCE,
            f"Ccal {fit['ccal_fit_kg_per_m']:.2f} kg/m, held-out mean model/measured "
            f"{fit['held_out_mean_model_over_measured']:.3f}, std ratio "
            f"{fit['held_out_std_model_over_measured']:.2f}, R^2 {fit['r2_held_out']:.2f}",
            "per-sample R^2 is low: the model has no term for the force swings along each "
            "figure-eight (the paper: 'does not consider the changing wing speeds')",
        ),
        claim(
            "loyd.c_l",
            "eqn:CWTFmodel",
            "C_L estimated from the force data with the model matches the wing's lift coefficient",
            {"paper_fit": PAPER_C_L},
            f"C_L from Ccal and the fitted E_eq within {FIT_TOLERANCE:.0%} of the simulator's "
            "traction-phase mean C_L",
            {
                "c_l_fit": fit["c_l_fit"],
                "c_l_sim_mean": fit["c_l_sim_mean"],
                "relative_difference": rel_cl,
            },
            rel_cl <= FIT_TOLERANCE,
            f"fit {fit['c_l_fit']:.2f} vs sim {fit['c_l_sim_mean']:.2f} (paper 0.8)",
        ),
        claim(
            "loyd.e_eq",
            "eqn:CWTFmodel",
            "the crosswind speed ratio |v_t| / (W^r - r_dot) is about E_eq (Loyd)",
            {"paper_fit": list(PAPER_E_EQ)},
            f"least-squares E_eq within {FIT_TOLERANCE:.0%} of the simulator's traction-phase "
            "mean C_L/C_D,eq",
            {
                "e_eq_fit": fit["e_eq_fit"],
                "e_eq_sim_mean": fit["e_eq_sim_mean"],
                "relative_difference": rel_e,
            },
            rel_e <= FIT_TOLERANCE,
            f"fit {fit['e_eq_fit']:.2f} vs sim {fit['e_eq_sim_mean']:.2f} (paper 3.2-3.7)",
        ),
        claim(
            "loyd.paper_values",
            "fig:Exp_PwrCycle_wCWTF",
            "the fitted values are C_L = 0.8 and E_eq = 3.7 (velocity-angle flight) or 3.2 "
            "(elevation flight) on the prototype",
            {"c_l": PAPER_C_L, "e_eq": list(PAPER_E_EQ)},
            f"fitted C_L within {PAPER_FIT_TOLERANCE:.0%} of 0.8 and fitted E_eq in "
            f"[{e_lo:.2f}, {e_hi:.2f}] (3.2-3.7 widened by {PAPER_FIT_TOLERANCE:.0%})",
            {"c_l_fit": fit["c_l_fit"], "e_eq_fit": fit["e_eq_fit"]},
            cl_ok and e_ok,
            f"C_L {fit['c_l_fit']:.2f}, E_eq {fit['e_eq_fit']:.2f}",
            "the paper's values come from flight data of the prototype, these from the "
            "simulated wing of the default scenario",
        ),
    ]
