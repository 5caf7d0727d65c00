"""The paper's experiments (``fig:Exp_PwrCycle_GAreg``, ``fig:Exp_PwrCycle_ElCtrl``) as
scenario files."""

from __future__ import annotations

import math

import numpy as np

from kite_gu.core.metrics import CycleMetrics

from .claims_common import _fmt, claim
from .paper import (
    CONTROLLER_LABEL,
    EXPERIMENTS,
    FORCE_DROP_MAX,
    FORCE_DROP_MIN,
    PAPER_C_L,
    PAPER_FIT_TOLERANCE,
)


def experiment_claims(
    n: int, r: dict, fit: dict, requested_cycles: int, default_pitch: dict | None = None
) -> list[dict]:
    """Claims of experiment ``n`` (:data:`EXPERIMENTS`) from its run ``r`` (:func:`fly` with
    the series) and its force-model fit ``fit`` (:func:`loyd_fit`); for experiment 2 with
    ``default_pitch`` (the same scenario with the default wing's pitch: ``r`` and ``fit``)
    also ``experiment2.pitch_effect``."""
    fname, label, controller, paper_e = EXPERIMENTS[n]
    cyc: list[CycleMetrics] = r["cycles"]
    complete = [x for x in cyc if x.complete]
    all_done = r["ended"] == "cycles" and len(complete) == requested_cycles == len(cyc)
    pre = f"experiment{n}"
    where = (
        f"config/scenarios/{fname} (W0 {r.get('wind_speed', math.nan):g} m/s at 5 m, shear "
        "0.14, turbulence 0.1)"
    )
    out = [
        claim(
            f"{pre}.cycles_complete",
            label,
            f"autonomous power cycles with the {CONTROLLER_LABEL[controller]} retraction in "
            "the experiment's conditions",
            "power cycles flown",
            f"{where}: the run ends because all {requested_cycles} cycles were flown, every "
            "cycle has a retraction phase",
            {
                "ended": r["ended"],
                "end_phase": r["end_phase"],
                "complete_cycles": len(complete),
                "requested_cycles": requested_cycles,
                "t_end_s": r["t_end"],
                "slack_samples": r["slack_samples"],
            },
            all_done,
            f"{len(complete)}/{requested_cycles} complete, ended '{r['ended']}'",
        )
    ]
    factors = [1.0 / x.force_ratio if x.force_ratio > 0 else math.nan for x in cyc]
    within = [FORCE_DROP_MIN <= f <= FORCE_DROP_MAX for f in factors]
    ok = bool(cyc) and all(f >= FORCE_DROP_MIN for f in factors)
    out.append(
        claim(
            f"{pre}.force_drop",
            label,
            "during the retraction phase the force drops by a factor of two to three",
            "factor 2-3",
            f"mean traction force / mean retraction force (1 / force_ratio) >= "
            f"{FORCE_DROP_MIN:g} in every cycle; whether it lies within "
            f"{FORCE_DROP_MIN:g}-{FORCE_DROP_MAX:g} is reported",
            {
                "factor": factors,
                "within_two_to_three": within,
                "traction_mean_force_N": [x.traction_mean_force for x in cyc],
                "retraction_mean_force_N": [x.retraction_mean_force for x in cyc],
                "reel_in_speed_flown_m_s": [x.reel_in_speed_mean for x in cyc],
            },
            ok,
            f"factor per cycle {_fmt(factors, '{:.2f}')} (within 2-3: {sum(within)}/{len(within)})",
            "the paper states it for the elevation experiment (fig:Exp_Fmain_PwrCycle_ElCtrl); "
            "for the velocity-angle one it says 'a significant drop'",
        )
    )
    net = [x.net_energy for x in cyc]
    out.append(
        claim(
            f"{pre}.net_energy_positive",
            label,
            "a positive net energy output of the system",
            "net energy > 0",
            "net mechanical energy at the drum > 0 in every cycle (and all cycles complete)",
            {
                "net_energy_J": net,
                "traction_energy_J": [x.traction_energy for x in cyc],
                "retraction_cost_J": [x.retraction_cost for x in cyc],
                "retraction_cost_share": [x.retraction_cost_share for x in cyc],
            },
            bool(net) and all(e > 0.0 for e in net) and all_done,
            f"net {_fmt([e * 1e-3 for e in net], '{:.1f}')} kJ",
        )
    )
    cl_ok = abs(fit["c_l_fit"] - PAPER_C_L) <= PAPER_FIT_TOLERANCE * PAPER_C_L
    e_ok = abs(fit["e_eq_fit"] - paper_e) <= PAPER_FIT_TOLERANCE * paper_e
    out.append(
        claim(
            f"{pre}.force_model_values",
            "fig:Exp_PwrCycle_wCWTF",
            f"the lift coefficient and equivalent efficiency estimated using a fraction of the "
            f"data set are C_L = 0.8 and E_eq = {paper_e:g}",
            {"c_l": PAPER_C_L, "e_eq": paper_e},
            f"loyd_fit on the experiment's traction data: C_L within {PAPER_FIT_TOLERANCE:.0%} "
            f"of 0.8 and E_eq within {PAPER_FIT_TOLERANCE:.0%} of {paper_e:g}",
            {
                "c_l_fit": fit["c_l_fit"],
                "e_eq_fit": fit["e_eq_fit"],
                "c_l_sim_mean": fit["c_l_sim_mean"],
                "e_eq_sim_mean": fit["e_eq_sim_mean"],
                "base_pitch_rad": r["base_pitch"],
                "held_out_mean_model_over_measured": fit["held_out_mean_model_over_measured"],
            },
            cl_ok and e_ok,
            f"C_L {fit['c_l_fit']:.2f}, E_eq {fit['e_eq_fit']:.2f} (base pitch "
            f"{math.degrees(r['base_pitch']):.1f} deg)",
            "fitted with the true wind at the wing along the line (the paper: the anemometer's "
            "5 m wind, which under-reads a sheared wind)"
            + (
                "; the experiment's pitch was chosen so that this fit gives the paper's E_eq "
                "(config/scenarios/experiment2.yaml): E_eq here is the calibration, C_L the check"
                if n == 2
                else "; the default wing, calibrated on the default scenario's traction data"
            ),
        )
    )
    if n == 2 and default_pitch is not None:
        rd, fd = default_pitch["run"], default_pitch["fit"]
        f_hi = float(np.mean([x.traction_mean_force for x in cyc])) if cyc else math.nan
        f_lo = (
            float(np.mean([x.traction_mean_force for x in rd["cycles"]]))
            if rd["cycles"]
            else math.nan
        )
        o_hi = float(np.mean(r["border_excursion"])) if r["border_excursion"] else math.nan
        o_lo = float(np.mean(rd["border_excursion"])) if rd["border_excursion"] else math.nan
        ok = f_hi < f_lo and o_hi < o_lo and fit["e_eq_fit"] < fd["e_eq_fit"]
        out.append(
            claim(
                "experiment2.pitch_effect",
                "sec:results (fig:Exp_PHTHTraj_PwrCycle_ElCtrl)",
                "to decrease the traction force on the lines and the phi position overshoot "
                "behind the GU against the wind, the pitch angle of the wing was slightly "
                "increased, resulting in a lower efficiency of the wing",
                "lower traction force, overshoot and E_eq",
                "experiment 2 with its pitch against the same scenario with the default "
                "wing's pitch: the mean traction force (mean over the cycles), the overshoot "
                "past the border (max side (phi - phi_W) over each retraction, mean over the "
                "cycles) and the fitted E_eq are all lower",
                {
                    "base_pitch_rad": [r["base_pitch"], rd["base_pitch"]],
                    "traction_mean_force_N": [f_hi, f_lo],
                    "overshoot_rad": [o_hi, o_lo],
                    "e_eq_fit": [fit["e_eq_fit"], fd["e_eq_fit"]],
                    "c_l_fit": [fit["c_l_fit"], fd["c_l_fit"]],
                    "default_pitch_ended": rd["ended"],
                },
                ok,
                f"pitch {math.degrees(r['base_pitch']):.1f} vs {math.degrees(rd['base_pitch']):.1f}"
                f" deg: traction force {f_hi:.0f} vs {f_lo:.0f} N, overshoot {o_hi:.3f} vs "
                f"{o_lo:.3f} rad, E_eq {fit['e_eq_fit']:.2f} vs {fd['e_eq_fit']:.2f}",
                "the same wind, direction, shear, turbulence and seed; the reel-in schedule "
                "follows the wing (its table is solved for each pitch)",
            )
        )
    return out
