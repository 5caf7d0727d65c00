"""The LMI certificate of the flown loops and the LQ gains (``eqn:QuadStabCrit``,
``tab:control_params_Ctrl``)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from kite_gu.core import robust as rb
from kite_gu.core.params import SystemParams

from .claims_common import _fmt, claim
from .paper import CONTROLLERS, LQ_TOLERANCE, PAPER_K_SF, PAPER_LQ_POINT, PAPER_WIND_SPEED

#: line lengths [m] at which the LQ gains are computed with the model's own C
LQ_MODEL_LENGTHS = (150.0, 100.0, 50.0)


def _certificate_summary(cert: dict, name: str) -> dict:
    """The details of one certificate of :func:`kite_gu.core.certificate.certify` (``name``
    ``"elevation"`` or ``"velocity_angle"``): outcome, margin, box, bounds, limiting vertices,
    and for the elevation loop the two-axis cross-check."""
    c = cert[name]
    m = cert["measurement"]
    g = m["grid"]
    out: dict[str, Any] = {
        "feasible": c["feasible"],
        "margin": c["margin"],
        "decay_rate_1_s": c["decay_rate"],
        "all_hurwitz": c["all_hurwitz"],
        "max_spectral_abscissa_1_s": max(c["spectral_abscissa"]),
        "n_vertices": c["n_vertices"],
        "n_states": c["n_states"],
        "gains": c["gains"],
        "bounds": c["bounds"],
        "limiting_reason": c["limiting_reason"],
        "limiting": [
            {
                "vertex": i,
                "label": c["vertices"][i]["label"],
                "spectral_abscissa_1_s": c["vertices"][i]["spectral_abscissa"],
                "decay_rate_1_s": c["vertices"][i].get("decay_rate", math.nan),
            }
            for i in c["limiting"]
        ],
        "box": {
            "wind_speeds_m_s": g["wind_speeds"],
            "lengths_m": g["lengths"],
            "speeds": g["speeds"],
            "requested_reel_in_m_s": [g["requested_speed_min"], g["reel_in_speed_max"]]
            if g["speeds"] == "schedule"
            else [g["reel_in_speed_min"], g["reel_in_speed_max"]],
            "reel_in_speeds_m_s": m["reel_in_speeds"],
            "static_positions": m["n_points"],
            "grid_points_without_one": len(m["missing"]),
        },
        "rho": [m["rho"]["min"], m["rho"]["max"]],
        "rho_min_at": m["rho"]["min_at"],
    }
    if name == "elevation":
        out["rho_floor"] = c.get("rho_floor", math.nan)
        for key in ("nonlinear_check", "nonlinear_check_feedforward"):
            if key in c:
                nl = c[key]
                out[key] = {
                    "n_unstable": nl["n_unstable"],
                    "n_points": nl["n_points"],
                    "unstable_wind_speeds_m_s": sorted(
                        {u["wind_speed"] for u in nl["unstable_at"]}
                    ),
                    "max_spectral_abscissa_1_s": nl["max_spectral_abscissa"],
                    "at": nl["at"],
                }
    return out


def certificate_claims(cert: dict, cert_box: dict | None = None) -> list[dict]:
    """``certificate.<controller>``: the LMI certificate (``eqn:QuadStabCrit``) of each flown
    loop over the speeds the schedule flies holds iff it is feasible; ``cert_box`` (the first
    certificate's box, from holding the line) is reported beside."""
    out = []
    for name in CONTROLLERS:
        summ = _certificate_summary(cert, name)
        measured = dict(summ)
        if cert_box is not None:
            old = _certificate_summary(cert_box, name)
            measured["box_from_zero_speed"] = {
                k: old[k] for k in ("feasible", "margin", "rho", "box", "limiting_reason")
            }
        b = summ["box"]
        v_lo, v_hi = b["reel_in_speeds_m_s"]
        box_txt = (
            f"wind at the wing {b['wind_speeds_m_s'][0]:g}-{b['wind_speeds_m_s'][-1]:g} m/s, "
            f"line {b['lengths_m'][0]:g}-{b['lengths_m'][-1]:g} m, the reel-in speeds the "
            f"schedule flies for requested {b['requested_reel_in_m_s'][0]:g}-"
            f"{b['requested_reel_in_m_s'][1]:g} m/s ({v_lo:.2f}-{v_hi:.2f} m/s, "
            f"{b['static_positions']} static positions)"
        )
        lim = "; ".join(
            f"{x['label']} (abscissa {x['spectral_abscissa_1_s']:.4f} 1/s)"
            for x in summ["limiting"]
        )
        if name == "elevation":
            g = summ["gains"]
            gains = (
                f"kappa = {g['kappa']}" if g["kappa"] is not None else f"fixed k = {g['k']}"
            ) + f", kappa_i = {g['kappa_i']:g}"
            label = "eqn:Lin_CL_Sys_Pos, eqn:QuadStabCrit"
            statement = (
                "the elevation controller is robustly stable in the presence of the uncertain, "
                "time-varying parameters Theta = [r, r_dot, C] (a common quadratic Lyapunov "
                "function over the vertices)"
            )
            nl = summ.get("nonlinear_check", {})
            nlf = summ.get("nonlinear_check_feedforward", {})
            uncovered = (
                "Not covered: the heading (azimuth) mode, which the elevation law does not "
                "steer: the nonlinear model's two-axis linearization closed with the flown law "
                f"is unstable at {nl.get('n_unstable')} of {nl.get('n_points')} static "
                f"positions of the box (W = {_fmt(nl.get('unstable_wind_speeds_m_s', []), '{:g}')}"
                " m/s)"
                + (
                    f", at {nlf['n_unstable']} with the feed-forward's force dependence"
                    if nlf
                    else ""
                )
                + "; also the time variation of C_hat (frozen in the normalized loop), the "
                "saturations, the reel-in's transients (the hand-over ramp, the overfly "
                "protection's slow-down), a wind estimate off the wind at the wing (the "
                "schedule picks the speed from the estimate) and turbulence"
            )
        else:
            g = summ["gains"]
            gains = f"K_c = {g['k_c']:g} m/rad, K_theta = {g['k_theta']:g}"
            label = "eqn:Lin_CL_Sys, eqn:QuadStabCrit"
            statement = (
                "the velocity-angle controller is robustly stable for the uncertain, "
                "time-varying parameters Theta = [K, |W_a^p|] (a common quadratic Lyapunov "
                "function over the vertices)"
            )
            uncovered = (
                "Not covered: the loop is the paper's eqn:Lin_CL_Sys (gamma_r taken for gamma "
                "at rest, the saturation of gamma_ref and the offset T left out); the flown "
                "law's reference about the static wing's orientation (which moves with the "
                "azimuth) and its load feed-forward are not in the matrix; nor the "
                "reel-in's transients, a wind estimate off the wind at the wing and turbulence"
            )
        old_txt = ""
        if cert_box is not None:
            ob = measured["box_from_zero_speed"]
            old_txt = (
                f"; over the first certificate's box (reel-in from 0 m/s): "
                f"{'feasible' if ob['feasible'] else 'NOT feasible'}, margin {ob['margin']:.3g}, "
                f"rho {ob['rho'][0]:.3f}-{ob['rho'][1]:.3f}"
            )
        out.append(
            claim(
                f"certificate.{name}",
                label,
                statement,
                "robustly stable (LMI feasible)",
                f"the LMI of eqn:QuadStabCrit with the flown gains ({gains}) is feasible over "
                f"the box measured on the nonlinear model ({box_txt}); "
                "kite_gu.core.certificate.certify",
                measured,
                bool(summ["feasible"]),
                f"{'feasible' if summ['feasible'] else 'NOT feasible'}, margin "
                f"{summ['margin']:.3g}, decay rate {summ['decay_rate_1_s']:.3g} 1/s, rho "
                f"{summ['rho'][0]:.3f}-{summ['rho'][1]:.3f}",
                f"limiting ({summ['limiting_reason']}): {lim}{old_txt}. {uncovered}",
            )
        )
    return out


def lq_table_gains() -> dict:
    """LQ gains with identity weights (:func:`kite_gu.core.robust.lq_design_at`) at the
    paper's operating point :data:`PAPER_LQ_POINT` with the printed input sign, beside the
    table's :data:`PAPER_K_SF`."""
    pt = PAPER_LQ_POINT
    k = rb.lq_design_at(pt["theta_ref"], pt["r"], pt["r_dot"], pt["c_theta"], input_sign=-1.0)
    rel = [abs(float(a) - b) / abs(b) for a, b in zip(k, PAPER_K_SF, strict=True)]
    return {
        "point": dict(pt),
        "input_sign": -1.0,
        "k_lq": [float(x) for x in k],
        "k_table": list(PAPER_K_SF),
        "relative_difference": rel,
    }


def lq_model_points(params: SystemParams) -> list[dict]:
    """The LQ gains at this model's own ``C`` where the default scenario's schedule flies:
    wind :data:`PAPER_WIND_SPEED` at the wing (the scenario's uniform wind), the reel-in speed
    the schedule sets for the requested one (:func:`kite_gu.core.robust.scheduled_reel_in_speed`)
    at each of :data:`LQ_MODEL_LENGTHS`; ``C`` measured as the certificate measures it
    (:func:`kite_gu.core.robust.measure_point`), the printed input sign; beside them the gains
    the scheduled law flies there (``-kappa / C_hat`` in the printed sign)."""
    from kite_gu.core.reel_limit import reel_in_table

    rp, reel = params.control.retraction, params.control.reeling
    table = reel_in_table(params) if reel.reel_in_schedule == "wind" else None
    req = -reel.retraction_speed
    theta_ref = params.control.theta_ref
    rows = []
    for r in LQ_MODEL_LENGTHS:
        v = rb.scheduled_reel_in_speed(params, table, PAPER_WIND_SPEED, r, req)
        pt = rb.measure_point(params, PAPER_WIND_SPEED, r, v)
        k = rb.lq_design_at(theta_ref, r, -v, pt.c_theta, input_sign=-1.0)
        rows.append(
            {
                "wind_speed_m_s": PAPER_WIND_SPEED,
                "r_m": r,
                "reel_in_speed_m_s": v,
                "phi_rel_rad": pt.phi_rel,
                "c_theta": pt.c_theta,
                "c_hat": pt.c_hat,
                "k_lq": [float(x) for x in k],
                "k_flown": [-rp.scheduled_gains[0] / pt.c_hat, -rp.scheduled_gains[1] / pt.c_hat]
                if rp.elevation_gains == "scheduled"
                else list(rp.k_sf),
            }
        )
    return rows


def lq_claims(model_points: Sequence[dict]) -> list[dict]:
    """``lq.table_gains``: LQ with identity weights at the paper's operating point gives the
    table's gains within :data:`LQ_TOLERANCE`; the LQ gains at the model's own ``C``
    (``model_points`` of :func:`lq_model_points`) are reported, not judged."""
    lq = lq_table_gains()
    ok = all(d <= LQ_TOLERANCE for d in lq["relative_difference"])
    pts = list(model_points)
    model_txt = "; ".join(
        f"r = {m['r_m']:g} m, v = {m['reel_in_speed_m_s']:.2f} m/s: C = {m['c_theta']:.4f}, "
        f"LQ [{m['k_lq'][0]:.2f}, {m['k_lq'][1]:.2f}], flown [{m['k_flown'][0]:.2f}, "
        f"{m['k_flown'][1]:.2f}]"
        for m in pts
    )
    pt = lq["point"]
    return [
        claim(
            "lq.table_gains",
            "sec:results, tab:control_params_Ctrl, eqn:UncertainLinSystem",
            "for the state feedback approach an LQ regulator with weighting matrices equal to "
            "the identity matrix was used (k_1 = -1.4, k_2 = -4.6)",
            {"k_sf": list(PAPER_K_SF)},
            f"LQ gains (identity weights) of eqn:UncertainLinSystem at theta_ref = "
            f"{pt['theta_ref']:g} rad, r = {pt['r']:g} m, r_dot = {pt['r_dot']:g} m/s, C = "
            f"{pt['c_theta']:g} (printed sign B = [0, -C]) within {LQ_TOLERANCE:.0%} of the "
            "table's, each gain",
            {**lq, "model_points": pts},
            ok,
            f"LQ [{lq['k_lq'][0]:.3f}, {lq['k_lq'][1]:.3f}] vs the table's [-1.4, -4.6] "
            f"({_fmt([100 * d for d in lq['relative_difference']], '{:.1f}')} %)",
            "the operating point is the paper's; at this model's own C (measured at the static "
            f"position, W = {PAPER_WIND_SPEED:g} m/s at the wing, the reel-in the schedule "
            f"flies; reported, not judged): {model_txt}",
        )
    ]
