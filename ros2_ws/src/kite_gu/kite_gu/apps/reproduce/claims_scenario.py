"""Claims of the ``sec:results`` scenario: per controller, and the comparison of the
controllers (``fig:PHTH_PwrCycle``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kite_gu.core.metrics import CycleMetrics

from .claims_common import _fmt, border_excursion, claim, reel_in_forces
from .paper import (
    CONTROLLER_LABEL,
    CONTROLLERS,
    FORCE_RATIO_LIMIT,
    PAPER_K_C,
    PAPER_LAW,
    PAPER_REEL_IN_SPEED,
    PAPER_SWITCH_TO_RETRACTION,
    PAPER_SWITCH_TO_TRACTION,
    PAPER_WIND_SPEED,
    R_CHECK,
    TIMING_TOLERANCE,
    TRACKING_LIMIT,
)
from .plan import Plan


def scenario_claims(results: dict, plan: Plan) -> list[dict]:
    """Claims of the ``sec:results`` scenario, per controller, and the comparison.

    ``results`` holds ``("scenario", c)`` for both controllers; the comparison is judged
    against ``("scenario", PAPER_LAW)`` where it is there (else between the controllers as
    flown), with ``("table_gain",)`` reported beside it; ``("vmax", W0)`` names the wing's
    maximum reel-in speed in the timing claim's reason.
    """
    out = []
    n_req = plan.scenario_cycles
    mean_err = {}
    vmax = results.get(("vmax", PAPER_WIND_SPEED), {}).get("value", math.nan)
    for c in CONTROLLERS:
        r = results[("scenario", c)]
        cyc: list[CycleMetrics] = r["cycles"]
        complete = [x for x in cyc if x.complete]
        all_done = r["ended"] == "cycles" and len(complete) == n_req == len(cyc)
        name = CONTROLLER_LABEL[c]
        pre = f"scenario.{c}"
        out.append(
            claim(
                f"{pre}.cycles_complete",
                "sec:results",
                f"{n_req} consecutive power cycles fly without a crash ({name})",
                f"{n_req} cycles",
                "run ended because all cycles were flown (not a crash or the time limit), every "
                "cycle has a retraction phase",
                {
                    "ended": r["ended"],
                    "complete_cycles": len(complete),
                    "requested_cycles": n_req,
                    "t_end_s": r["t_end"],
                },
                all_done,
                f"{len(complete)}/{n_req} complete, ended '{r['ended']}'",
            )
        )
        errs = [x.retraction_tracking_error for x in cyc]
        mean_err[c] = float(np.mean(errs)) if errs else math.nan
        ok = len(errs) == n_req and all(e < TRACKING_LIMIT for e in errs)
        out.append(
            claim(
                f"{pre}.theta_tracking",
                "fig:PHTH_PwrCycle",
                f"during retraction theta tracks theta_ref = 1 rad ({name})",
                "theta_ref = 1 rad tracked",
                f"mean |theta_ref - theta| over each retraction below {TRACKING_LIMIT} rad",
                {"mean_abs_error_rad": errs},
                ok,
                f"mean |err| per cycle {_fmt(errs)} rad",
            )
        )
        exc = border_excursion(r["series"], cyc, r["side"])
        ok = len(exc) == n_req and all(e > 0.5 * math.pi for e in exc)
        out.append(
            claim(
                f"{pre}.phi_past_border",
                "sec:results",
                "phi becomes slightly larger than pi/2 due to the reel-in speed: the wing "
                f"surpasses the GU against the wind ({name})",
                "max (phi - phi_W) slightly > pi/2",
                "max side*(phi - phi_W) over each retraction > pi/2 (true angles)",
                {"max_side_phi_rel_rad": exc, "pi_over_2": 0.5 * math.pi},
                ok,
                f"max side*(phi-phi_W) {_fmt(exc)} rad (pi/2 = 1.571)",
            )
        )
        net = [x.net_energy for x in cyc]
        ok = len(net) == n_req and all(e > 0.0 for e in net) and all_done
        out.append(
            claim(
                f"{pre}.net_energy_positive",
                "sec:results",
                f"the power cycles give a positive net energy output ({name})",
                "net energy > 0",
                "net mechanical energy at the drum > 0 in every cycle (and all cycles complete)",
                {
                    "net_energy_J": net,
                    "traction_energy_J": [x.traction_energy for x in cyc],
                    "retraction_energy_J": [x.retraction_energy for x in cyc],
                },
                ok,
                f"net {_fmt([e * 1e-3 for e in net], '{:.1f}')} kJ",
            )
        )
        ratio = [x.force_ratio for x in cyc]
        ok = len(ratio) == n_req and all(q <= FORCE_RATIO_LIMIT for q in ratio)
        reel = reel_in_forces(r["series"], cyc)
        out.append(
            claim(
                f"{pre}.retraction_force_ratio",
                "sec:results",
                f"a significant drop in traction force during the retraction phase ({name})",
                "significant drop (checked as: at most half)",
                f"mean retraction force / mean traction force <= {FORCE_RATIO_LIMIT} per cycle",
                {
                    "ratio": ratio,
                    "traction_mean_force_N": [x.traction_mean_force for x in cyc],
                    "retraction_mean_force_N": [x.retraction_mean_force for x in cyc],
                    **reel,
                },
                ok,
                f"ratio per cycle {_fmt(ratio, '{:.2f}')} (transition + retraction "
                f"{_fmt(reel['transition_and_retraction_ratio'], '{:.2f}')}, per metre reeled "
                f"in {_fmt(reel['reel_in_weighted_ratio'], '{:.2f}')})",
                "the retraction phase starts when the transition hands the wing over at the "
                "border (the paper's experiments: a transient flight to the border, then the "
                "retraction controller); measured beside the criterion: the mean force over "
                "transition and retraction together, the force per metre of line reeled in over "
                "both (integral of F |r_dot| over the reel-in / its length) and the line reeled "
                "in in each phase" + ("" if ok else "; not tuned: reported as measured"),
            )
        )
        if cyc:
            c1 = cyc[0]
            t_out, t_re, t_back = c1.traction_end_time, c1.retraction_start_time, c1.end
            v_set, v_flown = c1.reel_in_speed_set, c1.reel_in_speed_mean
        else:
            t_out = t_re = t_back = v_set = v_flown = math.nan
        ok_out = abs(t_out - PAPER_SWITCH_TO_RETRACTION) <= TIMING_TOLERANCE
        ok_back = abs(t_back - PAPER_SWITCH_TO_TRACTION) <= TIMING_TOLERANCE
        ok = bool(cyc) and cyc[0].complete and ok_out and ok_back
        why = ""
        if cyc and not ok_back:
            why = (
                f"; not holding: the return to traction is {t_back - PAPER_SWITCH_TO_TRACTION:+.1f}"
                f" s from the paper's 138 s; the retraction reeled in at {v_flown:.2f} m/s "
                f"(scheduled {v_set:.2f} m/s from the wind estimate; the paper's "
                f"{PAPER_REEL_IN_SPEED:g} m/s"
                + (
                    f" is beyond this wing's maximum {vmax:.2f} m/s at W0 = "
                    f"{PAPER_WIND_SPEED:g} m/s, r = {R_CHECK:g} m"
                    if vmax == vmax
                    else " is not flown"
                )
                + ")"
            )
        out.append(
            claim(
                f"{pre}.phase_timing",
                "sec:results, fig:PHTH_PwrCycle",
                "around 73 s the controller switches from traction to retraction, around 138 s "
                f"back to traction ({name})",
                {
                    "traction_to_retraction_s": PAPER_SWITCH_TO_RETRACTION,
                    "retraction_to_traction_s": PAPER_SWITCH_TO_TRACTION,
                },
                f"first cycle: end of traction within {TIMING_TOLERANCE:g} s of 73 s and the "
                f"return to traction within {TIMING_TOLERANCE:g} s of 138 s",
                {
                    "traction_end_s": t_out,
                    "retraction_start_s": t_re,
                    "back_to_traction_s": t_back,
                    "transition_duration_s": cyc[0].transition_duration if cyc else math.nan,
                    "retraction_duration_s": cyc[0].retraction_duration if cyc else math.nan,
                    "reel_in_speed_set_m_s": v_set,
                    "reel_in_speed_flown_m_s": v_flown,
                    "max_reel_in_speed_m_s": vmax,
                },
                ok,
                f"traction end {t_out:.1f} s, retraction {t_re:.1f} s, back {t_back:.1f} s "
                f"(reel-in {v_flown:.2f} m/s)",
                "the paper's simulation names one switch traction -> retraction at 73 s; here "
                "a transition phase (flight to the border, line reeled in slowly) starts at the "
                "end of traction (compared with 73 s) and the retraction law takes over at "
                "retraction_start_s" + why,
            )
        )
    e_el, e_va = mean_err["elevation"], mean_err["velocity_angle"]
    paper = results.get(("scenario", PAPER_LAW))
    measured: dict[str, Any] = {"elevation_rad": e_el, "velocity_angle_flown_rad": e_va}
    note = ""
    if paper is not None:
        pc = paper["cycles"]
        errs = [x.retraction_tracking_error for x in pc]
        finite = [e for e in errs if e == e]
        e_pa = float(np.mean(finite)) if finite else math.nan
        n_done = sum(x.complete for x in pc)
        complete = paper["ended"] == "cycles" and n_done == n_req == len(pc)
        measured.update(
            velocity_angle_paper_law_rad=e_pa,
            paper_law_errors_rad=errs,
            paper_law_ended=paper["ended"],
            paper_law_end_phase=paper["end_phase"],
            paper_law_t_end_s=paper["t_end"],
            paper_law_complete_cycles=n_done,
        )
        table = results.get(("table_gain",))
        if table is not None:
            tc = table["cycles"]
            measured["paper_law_table_gain"] = {
                "k_c": PAPER_K_C,
                "ended": table["ended"],
                "end_phase": table["end_phase"],
                "t_end_s": table["t_end"],
                "complete_cycles": sum(x.complete for x in tc),
                "retraction_tracking_error_rad": [x.retraction_tracking_error for x in tc],
            }
            if table["crashed"]:
                note = (
                    f"the paper's law with the table's K_c = {PAPER_K_C:g} m/rad crashes here "
                    f"({table['ended']} in phase {table['end_phase']} at "
                    f"{table['t_end']:.1f} s): the comparison flies it with the flown K_c "
                    "(control.retraction.gain)"
                )
        holds = e_el < e_pa and complete
        crit = (
            "mean over the scenario's cycles of the mean retraction |theta_ref - theta|: "
            "elevation < the paper's velocity-angle law (velocity_angle_reference border = "
            "pi/2, velocity_angle_feedforward none, flown K_c), all its cycles complete; the "
            "velocity-angle controller as flown (reference about the static wing's "
            "orientation, load feed-forward) reported beside"
        )
        summary = (
            f"elevation {e_el:.3f} vs the paper's velocity-angle law {e_pa:.3f} rad (as flown "
            f"{e_va:.3f} rad)"
        )
        if not complete:
            summary += (
                f"; the paper's law: {n_done}/{n_req} cycles complete, ended '{paper['ended']}' "
                f"in phase {paper['end_phase']} at {paper['t_end']:.1f} s (its error over the "
                f"retractions it flew)"
            )
        note = "; ".join(
            x
            for x in (
                "premise changed: both controllers as flown have the bias the paper names "
                "removed (feed-forward, reference about the static orientation), so the "
                "paper's comparison is judged with the paper's velocity-angle law",
                note,
            )
            if x
        )
    else:
        holds = e_el < e_va
        crit = (
            "mean over the scenario's cycles of the mean retraction |theta_ref - theta|: "
            "elevation < velocity angle, both as flown (the paper's law is not flown here)"
        )
        summary = f"elevation {e_el:.3f} vs velocity angle {e_va:.3f} rad"
    out.append(
        claim(
            "scenario.elevation_tracks_better",
            "sec:results, fig:PHTH_PwrCycle",
            "the tracking of theta_ref during retraction is better achieved by the state "
            "feedback (elevation) controller",
            "elevation error < velocity-angle error",
            crit,
            measured,
            holds,
            summary,
            note,
        )
    )
    return out
