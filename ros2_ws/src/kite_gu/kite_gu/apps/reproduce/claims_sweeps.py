"""Claims of the tracking-error sweeps over the reel-in and the wind speed
(``fig:TrackErr_PwrCycles``)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from kite_gu.core import control as ctl

from .claims_common import claim
from .paper import (
    PAPER_LAW,
    PAPER_REEL_IN_SPEED,
    PAPER_WIND_SPEED,
    R_CHECK,
    THETA_REF_CHECK,
    VARIANTS,
)


def sweep_rows(results: dict, kind: str, xs: Sequence[float], vmax: dict) -> list[dict]:
    """Rows of a tracking-error sweep (``kind`` 'reel' or 'wind'), one per point and variant
    (:data:`VARIANTS`); ``vmax`` maps the wind speed to the wing's maximum reel-in speed.
    ``reel_in_speed`` is the requested speed, ``reel_in_speed_set`` the one the supervisor set
    (mean over the retraction) and ``reel_in_speed_flown`` the drum's measured mean."""
    rows = []
    for x in xs:
        wind = PAPER_WIND_SPEED if kind == "reel" else x
        reel = x if kind == "reel" else PAPER_REEL_IN_SPEED
        for c in VARIANTS:
            r = results[(kind, c, x)]
            cyc = r["cycles"]
            c1 = cyc[0] if cyc else None
            complete = r["ended"] == "cycles" and c1 is not None and c1.complete
            notes = list(r["notes"])
            end = ""
            if r["crashed"]:
                end = f"{r['ended']} in phase {r['end_phase']} at t={r['t_end']:.1f} s"
                if r["end_phase"] == ctl.TRACTION and r["traction_time_s"] > 0.0:
                    end += (
                        f" (the wing spent {r['traction_low_time_s']:.0f} of "
                        f"{r['traction_time_s']:.0f} s of traction below "
                        f"{r['traction_low_elevation']:.2f} rad, in or near the low-elevation "
                        "recovery: the figure-eights are not sustained at this wind speed)"
                    )
            elif not complete:
                end = f"incomplete: ended '{r['ended']}' in phase {r['end_phase']}"
            if end:
                notes.append(end)
            rows.append(
                {
                    "x": x,
                    "controller": c,
                    "error": c1.retraction_tracking_error if c1 else math.nan,
                    "ended": r["ended"],
                    "crashed": r["crashed"],
                    "complete": complete,
                    "feedforward": r["feedforward"],
                    "feedforward_refused": r["feedforward_refused"],
                    "wind_speed": wind,
                    "reel_in_speed": reel,
                    "reel_in_speed_set": c1.reel_in_speed_set if c1 else math.nan,
                    "reel_in_speed_flown": c1.reel_in_speed_mean if c1 else math.nan,
                    "max_reel_in_speed": vmax[wind],
                    "notes": "; ".join(notes),
                    "end": end,
                }
            )
    return rows


def sweep_claims(rows: list[dict], kind: str) -> list[dict]:
    """Point-by-point comparison over one sweep: the elevation controller against the paper's
    velocity-angle law (:data:`PAPER_LAW`), the velocity-angle controller as flown beside."""
    by_x: dict[float, dict[str, dict]] = {}
    for row in rows:
        by_x.setdefault(row["x"], {})[row["controller"]] = row
    unit = "m/s"
    what = "reel-in speed" if kind == "reel" else "wind speed W0"
    points = []
    for x, d in by_x.items():
        el, pa, va = d["elevation"], d[PAPER_LAW], d["velocity_angle"]
        feasible = el["reel_in_speed"] <= el["max_reel_in_speed"]
        reasons = []
        for row in (el, pa):
            if not row["complete"]:
                reasons.append(f"{row['controller']}: {row['end']}")
        if not reasons and not el["error"] < pa["error"]:
            reasons.append(
                f"elevation error {el['error']:.3f} >= the paper's velocity-angle law "
                f"{pa['error']:.3f} rad"
            )
        if not feasible:
            reasons.append(
                f"reel-in {el['reel_in_speed']:g} m/s is beyond this wing's maximum "
                f"{el['max_reel_in_speed']:.2f} m/s at W0={el['wind_speed']:g} m/s "
                f"(theta={THETA_REF_CHECK:g} rad, r={R_CHECK:g} m)"
            )
        passed = el["complete"] and pa["complete"] and el["error"] < pa["error"]
        for row in (el, pa):
            if row["feedforward_refused"]:
                reasons.append(
                    f"{row['controller']} flown without feed-forward (no equilibrium at the "
                    "design point)"
                )
        pt = {
            "x": x,
            "elevation_error": el["error"],
            "velocity_angle_paper_error": pa["error"],
            "velocity_angle_flown_error": va["error"],
            "velocity_angle_flown_complete": bool(va["complete"]),
            "reel_in_speed_requested": el["reel_in_speed"],
            "reel_in_speed_flown": {c: d[c]["reel_in_speed_flown"] for c in VARIANTS if c in d},
            "passed": bool(passed),
            "feasible": bool(feasible),
            "reasons": reasons,
        }
        points.append(pt)
    label = "fig:TrackErr_PwrCycles_Rdot" if kind == "reel" else "fig:TrackErr_PwrCycles_W0"
    if kind == "reel":
        cond = (
            f"W0 = {PAPER_WIND_SPEED:g} m/s, the reel-in speed flown as set "
            "(reel_in_schedule fixed)"
        )
    else:
        cond = "reel-in 2.5 m/s requested, flown as the wind schedule allows"
    base = f"tracking.{'reel_speed' if kind == 'reel' else 'wind_speed'}"
    feas = [p for p in points if p["feasible"]]
    out = []
    for cid, subset, scope in (
        (base, points, "every point of the sweep"),
        (
            f"{base}.feasible",
            feas,
            "the points where the requested reel-in speed is within the wing's maximum (a "
            "static border position exists at theta_ref, r = 150 m)",
        ),
    ):
        n_pass = sum(p["passed"] for p in subset)
        ok = bool(subset) and n_pass == len(subset)
        fails = [
            f"{p['x']:g} {unit}: " + "; ".join(p["reasons"]) for p in subset if not p["passed"]
        ]
        n_flown = sum(
            p["velocity_angle_flown_complete"]
            and p["elevation_error"] < p["velocity_angle_flown_error"]
            for p in subset
        )
        out.append(
            claim(
                cid,
                label,
                f"the state feedback (elevation) controller has a lower average theta tracking "
                f"error than the velocity-angle controller over the {what} ({cond}, one "
                "retraction per point)",
                "dashed (state feedback) below solid (regularized velocity angle)",
                f"elevation error < the paper's velocity-angle law's error (reference pi/2, no "
                f"feed-forward, flown K_c), both cycles complete, at {scope}; the "
                "velocity-angle controller as flown reported beside",
                {
                    "points": subset,
                    "passed": n_pass,
                    "total": len(subset),
                    "elevation_below_flown_velocity_angle": int(n_flown),
                },
                ok,
                f"{n_pass}/{len(subset)} points (against the velocity-angle law as flown: "
                f"{n_flown}/{len(subset)})",
                "; ".join(
                    x
                    for x in (
                        "premise changed: judged against the paper's velocity-angle law (the "
                        "flown one has its bias removed)"
                        + (
                            "; the reel-in speed flown as set (the wind schedule would fly "
                            "every request above its limit at the same speed)"
                            if kind == "reel"
                            else ""
                        ),
                        "failures: " + " | ".join(fails) if fails else "",
                    )
                    if x
                ),
            )
        )
    return out
