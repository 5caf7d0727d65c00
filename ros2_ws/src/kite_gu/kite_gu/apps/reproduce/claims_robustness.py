"""Power cycles in turbulent wind over many seeds, and invalid settings refused with
:class:`~kite_gu.core.errors.ConfigError`."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from kite_gu.core.errors import ConfigError
from kite_gu.core.params import SystemParams, load_params, replace_path

from .claims_common import claim
from .paper import CONTROLLER_LABEL, CONTROLLERS, TURBULENCE_INTENSITY
from .plan import Plan


def turbulence_rows(results: dict, plan: Plan) -> list[dict]:
    """One row per seed and controller of the turbulence runs."""
    rows = []
    for seed in plan.seeds:
        for c in CONTROLLERS:
            r = results[("turbulence", c, seed)]
            cyc = r["cycles"]
            n_complete = sum(x.complete for x in cyc)
            rows.append(
                {
                    "seed": seed,
                    "controller": c,
                    "ended": r["ended"],
                    "crashed": r["crashed"],
                    "end_phase": r["end_phase"],
                    "t_end": r["t_end"],
                    "complete_cycles": n_complete,
                    "requested_cycles": plan.turbulence_cycles,
                    "slack_samples": r["slack_samples"],
                    "min_force": r["min_force"],
                    "mean_tracking_error": float(
                        np.mean([x.retraction_tracking_error for x in cyc])
                    )
                    if cyc
                    else math.nan,
                    "feedforward": r["feedforward"],
                    "feedforward_refused": r["feedforward_refused"],
                    "cycles": cyc,
                }
            )
    return rows


def turbulence_claims(rows: list[dict], plan: Plan) -> list[dict]:
    """Every cycle completes in turbulence: no crash, lines taut."""
    out = []
    for c in CONTROLLERS:
        sel = [r for r in rows if r["controller"] == c]
        good = [
            r["ended"] == "cycles"
            and r["complete_cycles"] == plan.turbulence_cycles
            and r["slack_samples"] == 0
            for r in sel
        ]
        bad = [
            f"seed {r['seed']}: ended '{r['ended']}' in {r['end_phase']} at {r['t_end']:.1f} s, "
            f"{r['complete_cycles']}/{r['requested_cycles']} cycles, "
            f"{r['slack_samples']} slack samples"
            for r, g in zip(sel, good, strict=True)
            if not g
        ]
        slack = sum(r["slack_samples"] for r in sel)
        crashes = sum(r["crashed"] for r in sel)
        measured = {
            "seeds": len(sel),
            "seeds_all_cycles_complete": int(sum(good)),
            "crashed_runs": int(crashes),
            "slack_samples_total": int(slack),
            "min_force_N": float(min(r["min_force"] for r in sel)) if sel else math.nan,
            "per_seed": [
                {
                    k: r[k]
                    for k in (
                        "seed",
                        "ended",
                        "complete_cycles",
                        "slack_samples",
                        "min_force",
                        "mean_tracking_error",
                    )
                }
                for r in sel
            ],
        }
        out.append(
            claim(
                f"turbulence.{c}",
                "sec:results (robustness beyond the paper's calm-wind simulations)",
                f"automatic power cycles with the {CONTROLLER_LABEL[c]} retraction complete "
                f"in turbulent wind",
                "(the paper's experiments fly in natural wind; its simulations are calm)",
                f"turbulence intensity {TURBULENCE_INTENSITY:g} (relative std per component), "
                f"{len(sel)} seeds x {plan.turbulence_cycles} cycles: every run flies all "
                "cycles, no crash, line force > 0 in every sample",
                measured,
                bool(sel) and all(good),
                f"{sum(good)}/{len(sel)} seeds, {crashes} crashes, {slack} slack samples",
                " | ".join(bad),
            )
        )
    return out


def _refused(fn: Callable[[], Any]) -> tuple[bool, str]:
    try:
        fn()
    except ConfigError as exc:
        return True, str(exc)
    return False, "accepted"


def bad_input_claims() -> list[dict]:
    """Invalid settings refused on construction with a :class:`ConfigError` naming the field."""
    p = SystemParams()
    rp = p.control.retraction
    cases = {
        "bad_input.min_length": (
            "min_length >= max_length",
            "min_length",
            [
                (
                    "replace_path min_length=200 (max 150)",
                    lambda: replace_path(p, "control.supervisor.min_length", 200.0),
                ),
                (
                    "load_params min_length=150 = max_length",
                    lambda: load_params({"control": {"supervisor": {"min_length": 150.0}}}),
                ),
            ],
        ),
        "bad_input.k_sf_sign": (
            "state feedback gains of the wrong sign for k_sf_convention",
            "k_sf",
            [
                (
                    "replace_path k_sf=[1.4, 4.6] with convention 'printed'",
                    lambda: replace_path(p, "control.retraction.k_sf", (1.4, 4.6)),
                ),
                (
                    "load_params convention 'proposition1' with the printed [-1.4, -4.6]",
                    lambda: load_params(
                        {"control": {"retraction": {"k_sf_convention": "proposition1"}}}
                    ),
                ),
            ],
        ),
        "bad_input.gamma_limits": (
            "saturation limits of gamma_r_ref reversed (gamma_min > gamma_max)",
            "gamma_min",
            [
                (
                    "load_params gamma_min/gamma_max swapped",
                    lambda: load_params(
                        {
                            "control": {
                                "retraction": {"gamma_min": rp.gamma_max, "gamma_max": rp.gamma_min}
                            }
                        }
                    ),
                ),
                (
                    "replace_path gamma_min=2.5 > gamma_max",
                    lambda: replace_path(p, "control.retraction.gamma_min", 2.5),
                ),
            ],
        ),
    }
    out = []
    for cid, (what, fieldname, tries) in cases.items():
        measured = []
        for desc, fn in tries:
            refused, msg = _refused(fn)
            measured.append({"input": desc, "refused": refused, "message": msg})
        ok = all(m["refused"] and fieldname in m["message"] for m in measured)
        out.append(
            claim(
                cid,
                "tab:control_params_Ctrl, docs/parameters.md",
                f"an invalid configuration ({what}) is refused before flight",
                "(implementation requirement, not a paper result)",
                f"ConfigError on construction whose message names '{fieldname}'",
                measured,
                ok,
                "; ".join(m["message"] if m["refused"] else "ACCEPTED" for m in measured),
            )
        )
    return out
