"""``gamma^r`` against ``gamma``, the roll angle in retraction, the regularization constant
``c`` swept."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from kite_gu.core import control as ctl
from kite_gu.core import runner

from .claims_common import _fmt, _wrap, claim
from .paper import (
    BORDER_OFFSET_LIMIT,
    C_SCALE_BAND,
    CONTROLLER_LABEL,
    FAST_SPEED_RATIO,
    GAMMA_MEDIAN_LIMIT,
    GAMMA_P95_LIMIT,
    PAPER_ROLL_MAX,
    STATIC_SPEED_RATIO,
    TRACKING_LIMIT,
)
from .plan import Plan


def circular_spread(a: np.ndarray) -> float:
    """Circular standard deviation ``sqrt(-2 ln R)`` [rad] of the finite angles ``a`` (``R``
    the length of their mean unit vector; 0 for equal angles, NaN for none)."""
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    if not a.size:
        return math.nan
    r = float(np.hypot(np.mean(np.cos(a)), np.mean(np.sin(a))))
    return math.sqrt(-2.0 * math.log(r)) if r > 0.0 else math.inf


def gamma_r_stats(series: dict, side: float) -> dict:
    """``gamma^r`` (``eqn:Gamma_reg``) against ``gamma`` (``eqn:Gamma``), both the estimator's.

    Crosswind: traction samples where the true tangential speed exceeds
    :data:`FAST_SPEED_RATIO` times the true wind speed at the wing: median and 95th percentile
    of ``|wrap(gamma_r - gamma)|`` and the share within the geometric bound
    ``asin(W / |v_t|)``. Static: the retraction samples (the wing held at the border) where the
    true tangential speed is below :data:`STATIC_SPEED_RATIO` times the wind at the wing, on the
    retraction's side ``s`` (``side``, or the sign of the mean ``phi - phi_W`` when NaN): the
    share of finite ``gamma_r``, the median and 95th percentile of ``|wrap(gamma_r - s pi/2)|``,
    the median of ``|wrap(gamma_r - beta)|`` (``eqn:beta`` at the true position and wind
    direction) and of ``|wrap(beta - s pi/2)|``, the circular spread (:func:`circular_spread`)
    of ``gamma_r`` and of ``gamma``; the same offset and spreads over all retraction samples.
    """
    ph = series["phase"]
    g, gr = series["gamma"], series["gamma_r"]
    vt, ws = series["tangential_speed"], series["wind_speed"]
    finite = np.isfinite(g) & np.isfinite(gr)
    trac = ph == runner.PHASE_CODE[ctl.TRACTION]
    fast = trac & finite & (vt > FAST_SPEED_RATIO * ws)
    d = np.abs(_wrap(gr - g))
    bound = np.arcsin(np.clip(ws / np.where(vt > 0.0, vt, np.inf), 0.0, 1.0))
    out: dict[str, Any] = {
        "speed_ratio": FAST_SPEED_RATIO,
        "traction_samples": int(np.count_nonzero(trac)),
        "crosswind_samples": int(np.count_nonzero(fast)),
        "crosswind_median_rad": float(np.median(d[fast])) if fast.any() else math.nan,
        "crosswind_p95_rad": float(np.percentile(d[fast], 95)) if fast.any() else math.nan,
        "crosswind_share_within_bound": float(np.mean(d[fast] <= bound[fast]))
        if fast.any()
        else math.nan,
    }
    retr = ph == runner.PHASE_CODE[ctl.RETRACTION]
    rel = _wrap(series["phi"] - series["phi_w"])
    s = side if side == side else (1.0 if retr.any() and np.mean(rel[retr]) >= 0.0 else -1.0)
    static = retr & (vt < STATIC_SPEED_RATIO * ws)
    beta = np.arctan2(np.sin(rel), np.sin(series["theta"]) * np.cos(rel))
    off = np.abs(_wrap(gr - s * 0.5 * math.pi))

    def med(a: np.ndarray, m: np.ndarray, q: float = 50.0) -> float:
        m = m & np.isfinite(a)
        return float(np.percentile(a[m], q)) if m.any() else math.nan

    out.update(
        side=s,
        static_speed_ratio=STATIC_SPEED_RATIO,
        retraction_samples=int(np.count_nonzero(retr)),
        static_samples=int(np.count_nonzero(static)),
        static_gamma_r_finite_share=float(np.mean(np.isfinite(gr[static])))
        if static.any()
        else 0.0,
        static_gamma_finite_share=float(np.mean(np.isfinite(g[static]))) if static.any() else 0.0,
        static_offset_median_rad=med(off, static),
        static_offset_p95_rad=med(off, static, 95.0),
        static_from_beta_median_rad=med(np.abs(_wrap(gr - beta)), static),
        static_beta_offset_median_rad=med(np.abs(_wrap(beta - s * 0.5 * math.pi)), static),
        static_gamma_r_spread_rad=circular_spread(gr[static]),
        static_gamma_spread_rad=circular_spread(g[static]),
        static_tangential_speed_median_m_s=med(vt, static),
        static_phi_rel_median_rad=med(s * rel, static),
        retraction_offset_median_rad=med(off, retr),
        retraction_gamma_r_spread_rad=circular_spread(gr[retr]),
        retraction_gamma_spread_rad=circular_spread(g[retr]),
    )
    return out


def gamma_r_claims(stats: dict[str, dict]) -> list[dict]:
    """``gamma_r.crosswind`` and ``gamma_r.static`` over the runs of ``stats`` (name ->
    :func:`gamma_r_stats`), each judged on every run."""
    runs = list(stats)
    cw_ok = [
        stats[n]["crosswind_samples"] > 0
        and stats[n]["crosswind_median_rad"] <= GAMMA_MEDIAN_LIMIT
        and stats[n]["crosswind_p95_rad"] <= GAMMA_P95_LIMIT
        for n in runs
    ]
    st_ok = [
        stats[n]["static_samples"] > 0
        and stats[n]["static_gamma_r_finite_share"] == 1.0
        and stats[n]["static_offset_median_rad"] <= BORDER_OFFSET_LIMIT
        and stats[n]["static_gamma_spread_rad"] > stats[n]["static_gamma_r_spread_rad"]
        for n in runs
    ]
    keys_cw = (
        "speed_ratio",
        "traction_samples",
        "crosswind_samples",
        "crosswind_median_rad",
        "crosswind_p95_rad",
        "crosswind_share_within_bound",
    )
    keys_st = (
        "side",
        "static_speed_ratio",
        "retraction_samples",
        "static_samples",
        "static_gamma_r_finite_share",
        "static_gamma_finite_share",
        "static_offset_median_rad",
        "static_offset_p95_rad",
        "static_from_beta_median_rad",
        "static_beta_offset_median_rad",
        "static_gamma_r_spread_rad",
        "static_gamma_spread_rad",
        "static_tangential_speed_median_m_s",
        "static_phi_rel_median_rad",
        "retraction_offset_median_rad",
        "retraction_gamma_r_spread_rad",
        "retraction_gamma_spread_rad",
    )

    def txt(n: str, fields: Sequence[tuple[str, str]]) -> str:
        return f"{n}: " + ", ".join(f"{lab} {stats[n][k]:.3f}" for k, lab in fields)

    return [
        claim(
            "gamma_r.crosswind",
            "ssec:Velocity_Angle_Based_Retraction, fig:GAvsGAreg_PwrCycle_SKPdata",
            "during the traction phase when the speed of the wing is significantly larger than "
            "the wind speed we have gamma^r ~ gamma",
            "gamma^r ~ gamma in crosswind flight",
            f"traction samples with tangential speed > {FAST_SPEED_RATIO:g} x the wind speed at "
            f"the wing (there, with c r = W, the regularization turns the angle by at most "
            f"asin(1/{FAST_SPEED_RATIO:g}) = {GAMMA_P95_LIMIT:.3f} rad): median "
            f"|wrap(gamma_r - gamma)| <= {GAMMA_MEDIAN_LIMIT:g} rad and its 95th percentile <= "
            f"{GAMMA_P95_LIMIT:.3f} rad, in the scenario of each controller (the estimator's "
            "angles, true speeds)",
            {n: {k: stats[n][k] for k in keys_cw} for n in runs},
            bool(runs) and all(cw_ok),
            " | ".join(
                txt(n, (("crosswind_median_rad", "median"), ("crosswind_p95_rad", "p95"))) + " rad"
                for n in runs
            ),
            "the paper's figure is flight data of the prototype, these the estimator's angles "
            "in the simulated scenario; the share of samples within the per-sample bound "
            "asin(W/|v_t|) is in the measured data",
        ),
        claim(
            "gamma_r.static",
            "ssec:Velocity_Angle_Based_Retraction, fig:GAvsGAreg_PwrCycle_SKPdata",
            "during the retraction phase, when the wing speed approaches zero, gamma^r still "
            "provides a reasonable value whereas gamma becomes undefined",
            "gamma^r defined (about pi/2 at the border), gamma erratic",
            "over the retraction samples where the wing is static (true tangential speed < "
            f"{STATIC_SPEED_RATIO:g} x the wind at the wing: there the regularization outweighs "
            "the wing's motion ten to one): gamma_r finite in every sample, median "
            f"|wrap(gamma_r - s pi/2)| <= {BORDER_OFFSET_LIMIT:g} rad (the border region of the "
            "robustness analysis, RetractionUncertainty.phi_offset_max; s the side), and the "
            "circular spread of gamma larger than that of gamma_r, in the scenario of each "
            "controller",
            {n: {k: stats[n][k] for k in keys_st} for n in runs},
            bool(runs) and all(st_ok),
            " | ".join(
                txt(
                    n,
                    (
                        ("static_offset_median_rad", "gamma_r - s pi/2 median"),
                        ("static_gamma_r_spread_rad", "spread gamma_r"),
                        ("static_gamma_spread_rad", "spread gamma"),
                    ),
                )
                + " rad"
                for n in runs
            ),
            "gamma = atan2(cos(theta) phi_dot, theta_dot) of the estimated rates stays finite "
            "(atan2), but at rest its direction is the rate noise's: its spread is the measure "
            "of 'undefined'. The static wing sits past the border (phi - phi_W above pi/2 while "
            "reeling in), where the wing's orientation beta (eqn:beta) is itself off pi/2: the "
            "median of |beta - s pi/2| and of |gamma_r - beta| are in the measured data, and the "
            "offset and spreads over all retraction samples (including the approach to the "
            "border)",
        ),
    ]


def roll_stats(series: dict, span: float) -> dict:
    """Roll angle ``psi = asin(delta / d_s)`` (``eqn:APP_psi_definition``, the true steering
    ``delta``, ``span`` = ``d_s`` [m]) over the retraction samples: ``max`` and 99th percentile
    of ``|psi|`` [rad], the share within :data:`PAPER_ROLL_MAX`, the samples."""
    retr = series["phase"] == runner.PHASE_CODE[ctl.RETRACTION]
    psi = np.abs(np.arcsin(np.clip(series["delta"][retr] / span, -1.0, 1.0)))
    if not psi.size:
        return {"samples": 0, "max_rad": math.nan, "p99_rad": math.nan, "share_within": math.nan}
    out = {
        "samples": int(psi.size),
        "max_rad": float(np.max(psi)),
        "p99_rad": float(np.percentile(psi, 99)),
        "share_within": float(np.mean(psi <= PAPER_ROLL_MAX)),
    }
    if "t" in series:
        # where the largest roll is: its time and how long after its retraction started
        idx = np.flatnonzero(retr)
        i = int(idx[int(np.argmax(psi))])
        start = i
        while start > 0 and retr[start - 1]:
            start -= 1
        out["max_at_s"] = float(series["t"][i])
        out["max_after_retraction_start_s"] = float(series["t"][i] - series["t"][start])
    return out


def roll_claims(stats: dict[str, dict]) -> list[dict]:
    """``roll.<controller>``: ``|psi|`` within :data:`PAPER_ROLL_MAX` over every retraction
    sample of the scenario (``stats``: controller -> :func:`roll_stats`)."""
    out = []
    for c, st in stats.items():
        ok = st["samples"] > 0 and st["max_rad"] <= PAPER_ROLL_MAX
        out.append(
            claim(
                f"roll.{c}",
                "ssec:Elevation_Dynamics_Based_Retraction, as:SmallInput, eqn:APP_psi_definition",
                "the control input psi is small: during our test flights the roll angle was "
                f"within +-18 deg ({CONTROLLER_LABEL[c]} retraction)",
                "|psi| <= 18 deg",
                "psi = asin(delta / d_s) of the true steering delta: max |psi| over every "
                f"retraction sample of the scenario <= {math.degrees(PAPER_ROLL_MAX):g} deg "
                f"({PAPER_ROLL_MAX:.4f} rad); 99th percentile reported",
                {**st, "limit_rad": PAPER_ROLL_MAX},
                ok,
                f"max {math.degrees(st['max_rad']):.1f} deg"
                + (
                    f" (at {st['max_at_s']:.1f} s, {st['max_after_retraction_start_s']:.1f} s "
                    "into its retraction)"
                    if "max_at_s" in st
                    else ""
                )
                + f", 99th percentile {math.degrees(st['p99_rad']):.1f} deg ({st['samples']} "
                "samples)",
                "the paper's bound is from its test flights, these from the simulated scenario",
            )
        )
    return out


def c_scale_rows(results: dict, plan: Plan) -> list[dict]:
    """One row per factor of the ``c`` sweep (velocity-angle controller, default scenario)."""
    rows = []
    for k in plan.c_scales:
        r = results[("c_scale", k)]
        c1 = r["cycles"][0] if r["cycles"] else None
        rows.append(
            {
                "c_scale": k,
                "ended": r["ended"],
                "end_phase": r["end_phase"],
                "complete": r["ended"] == "cycles" and c1 is not None and c1.complete,
                "error": c1.retraction_tracking_error if c1 else math.nan,
                "net_energy": c1.net_energy if c1 else math.nan,
            }
        )
    return rows


def c_scale_claims(rows: Sequence[dict]) -> list[dict]:
    """``regularization.c_insensitive``: every cycle of the sweep completes, every mean
    tracking error is below :data:`TRACKING_LIMIT` and they lie within :data:`C_SCALE_BAND`."""
    errs = [r["error"] for r in rows]
    finite = [e for e in errs if e == e]
    spread = (max(finite) - min(finite)) if finite else math.nan
    complete = bool(rows) and all(r["complete"] for r in rows)
    ok = complete and all(e < TRACKING_LIMIT for e in errs) and spread <= C_SCALE_BAND
    bad = [f"c x {r['c_scale']:g}: ended '{r['ended']}' in {r['end_phase']}" for r in rows]
    return [
        claim(
            "regularization.c_insensitive",
            "ssec:Velocity_Angle_Based_Retraction, eqn:Gamma_reg",
            "in simulations and experiments the system behavior resulted to be not sensitive to "
            "the regularization constant c",
            "not sensitive to c",
            "c = c_scale x W_est / r with c_scale in "
            f"{{{_fmt([r['c_scale'] for r in rows], '{:g}')}}}, the velocity-angle controller "
            "as flown, the default scenario, one cycle each: "
            f"every cycle completes, every mean retraction tracking error < {TRACKING_LIMIT:g} "
            f"rad, and the errors within a band of {C_SCALE_BAND:g} rad (max - min)",
            {"rows": list(rows), "spread_rad": spread, "band_rad": C_SCALE_BAND},
            ok,
            f"errors {_fmt(errs)} rad, spread {spread:.3f} rad",
            ""
            if complete
            else " | ".join(b for b, r in zip(bad, rows, strict=True) if not r["complete"]),
        )
    ]
