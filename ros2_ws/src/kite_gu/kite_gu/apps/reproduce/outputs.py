"""Output files: every claim computed from the results and written with the data behind it
(CSV, JSON, PNG), and the table of the claims printed at the end."""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kite_gu import scenario
from kite_gu.analysis.report import json_safe
from kite_gu.core import control as ctl
from kite_gu.core import runner
from kite_gu.core.metrics import CycleMetrics
from kite_gu.core.params import SystemParams

from .claims_angles import (
    c_scale_claims,
    c_scale_rows,
    gamma_r_claims,
    gamma_r_stats,
    roll_claims,
    roll_stats,
)
from .claims_experiments import experiment_claims
from .claims_force_model import loyd_claims, loyd_fit
from .claims_robustness import bad_input_claims, turbulence_claims, turbulence_rows
from .claims_scenario import scenario_claims
from .claims_stability import certificate_claims, lq_claims
from .claims_sweeps import sweep_claims, sweep_rows
from .paper import CONTROLLERS, EXPERIMENTS
from .plan import Plan, _run_overrides, build_params, experiment_file
from .plots import plot_loyd, plot_phi_theta, plot_sweep


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return "nan" if v != v else repr(v)
    return str(v)


def write_csv(path: Path, rows: list[dict], columns: Sequence[str]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for row in rows:
            w.writerow([_cell(row[c]) for c in columns])


def write_series_csv(path: Path, series: dict) -> None:
    """Time series, one row per control period, columns of :data:`runner.SERIES` plus the
    phase name."""
    names = [s[0] for s in runner.SERIES]
    data = np.column_stack([series[n] for n in names])
    phases = np.asarray(ctl.PHASES, dtype=object)[series["phase"].astype(int)]
    with path.open("w") as fh:
        fh.write(",".join(names + ["phase_name"]) + "\n")
        for row, ph in zip(data, phases, strict=True):
            fh.write(",".join(f"{v:.10g}" for v in row) + f",{ph}\n")


CYCLE_COLUMNS = (
    "cycle",
    "complete",
    "traction_duration",
    "transition_duration",
    "retraction_duration",
    "traction_energy",
    "retraction_energy",
    "net_energy",
    "traction_mean_force",
    "retraction_mean_force",
    "retraction_tracking_error",
    "min_elevation",
    "max_azimuth_from_wind",
)


def write_force_model(
    out: Path,
    stem: str,
    s: dict,
    cycles: Sequence[CycleMetrics],
    fit: dict,
    title: str | None = None,
) -> list[str]:
    """``stem.csv`` and ``stem.png``: the line force and ``eqn:CWTFmodel`` with the fitted
    ``Ccal`` over the first cycle of the series ``s`` (all of it without a cycle)."""
    c1 = cycles[0] if cycles else None
    m = (s["t"] >= c1.start) & (s["t"] <= c1.end) if c1 else np.ones(s["t"].size, bool)
    model = fit["ccal_fit_kg_per_m"] * (s["wind_radial"] - s["r_dot"]) ** 2
    rows = [
        {
            "t": float(s["t"][i]),
            "phase": ctl.PHASES[int(s["phase"][i])],
            "force": float(s["force"][i]),
            "force_model": float(model[i]),
            "wind_radial": float(s["wind_radial"][i]),
            "r_dot": float(s["r_dot"][i]),
            "tangential_speed": float(s["tangential_speed"][i]),
            "c_l": float(s["c_l"][i]),
            "e_eq": float(s["e_eq"][i]),
        }
        for i in np.flatnonzero(m)
    ]
    write_csv(out / f"{stem}.csv", rows, tuple(rows[0]) if rows else ("t",))
    w0, w1 = fit["fit_window_s"]
    fitted = (s["phase"] == runner.PHASE_CODE[ctl.TRACTION]) & (s["t"] >= w0) & (s["t"] <= w1)
    kw = {"title": title} if title else {}
    plot_loyd(out / f"{stem}.png", s["t"][m], s["force"][m], model[m], fit, fitted[m], **kw)
    return [f"{stem}.csv", f"{stem}.png"]


def write_outputs(out: Path, results: dict, plan: Plan) -> tuple[list[dict], list[str]]:
    """Compute every claim and write CSV/PNG files; returns the claims and the file names."""
    files: list[str] = []
    claims: list[dict] = []
    vmax = {k[1]: r["value"] for k, r in results.items() if k[0] == "vmax"}

    # 1. scenario
    claims += scenario_claims(results, plan)
    for c in CONTROLLERS:
        r = results[("scenario", c)]
        name = f"scenario_{c}.csv"
        write_series_csv(out / name, r["series"])
        files.append(name)
        rows = [dict(x.as_dict(), controller=c) for x in r["cycles"]]
        name = f"scenario_{c}_cycles.csv"
        write_csv(
            out / name,
            rows,
            (
                "controller",
                *CYCLE_COLUMNS,
                "retraction_start_time",
                "traction_end_time",
                "start",
                "end",
            ),
        )
        files.append(name)
        if r["cycles"]:
            name = f"phi_theta_{c}.png"
            plot_phi_theta(out / name, r["series"], r["cycles"][0], c)
            files.append(name)

    # 2. tracking-error sweeps
    cols = (
        "x",
        "controller",
        "error",
        "ended",
        "crashed",
        "complete",
        "feedforward",
        "wind_speed",
        "reel_in_speed",
        "reel_in_speed_set",
        "reel_in_speed_flown",
        "max_reel_in_speed",
        "notes",
    )
    for kind, xs, stem in (
        ("reel", plan.reel_speeds, "tracking_vs_reel_speed"),
        ("wind", plan.wind_speeds, "tracking_vs_wind_speed"),
    ):
        rows = sweep_rows(results, kind, xs, vmax)
        write_csv(out / f"{stem}.csv", rows, cols)
        plot_sweep(out / f"{stem}.png", rows, kind, vmax)
        files += [f"{stem}.csv", f"{stem}.png"]
        claims += sweep_claims(rows, kind)

    # 3. traction force model
    r = results[("scenario", "elevation")]
    params = build_params(_run_overrides("elevation", plan.scenario_cycles))
    fit = loyd_fit(r["series"], params)
    claims += loyd_claims(fit)
    files += write_force_model(out, "loyd_force_model", r["series"], r["cycles"], fit)

    # 4. turbulence
    trows = turbulence_rows(results, plan)
    tcols = (
        "seed",
        "controller",
        "ended",
        "crashed",
        "end_phase",
        "t_end",
        "complete_cycles",
        "requested_cycles",
        "slack_samples",
        "min_force",
        "mean_tracking_error",
        "feedforward",
    )
    write_csv(out / "turbulence.csv", trows, tcols)
    files.append("turbulence.csv")
    for seed in plan.seeds:
        rows = [
            dict(
                x.as_dict(),
                controller=row["controller"],
                seed=seed,
                ended=row["ended"],
                slack_samples=row["slack_samples"],
                min_force=row["min_force"],
            )
            for row in trows
            if row["seed"] == seed
            for x in row["cycles"]
        ]
        name = f"turbulence_seed_{seed:02d}.csv"
        write_csv(
            out / name,
            rows,
            ("seed", "controller", "ended", "slack_samples", "min_force", *CYCLE_COLUMNS),
        )
        files.append(name)
    claims += turbulence_claims(trows, plan)

    # 5. invalid settings
    claims += bad_input_claims()

    # 6. the certificate of the flown loops, the LQ gains
    cres = results[("certificate",)]
    claims += certificate_claims(cres["certificate"], cres["certificate_box"])
    claims += lq_claims(cres["lq_model"])
    (out / "certificate.json").write_text(
        json.dumps(
            json_safe({"schedule": cres["certificate"], "box": cres["certificate_box"]}),
            indent=1,
        )
        + "\n"
    )
    files.append("certificate.json")

    # 7. gamma_r against gamma, roll, the regularization constant
    gstats = {
        c: gamma_r_stats(results[("scenario", c)]["series"], results[("scenario", c)]["side"])
        for c in CONTROLLERS
    }
    claims += gamma_r_claims(gstats)
    rstats = {
        c: roll_stats(results[("scenario", c)]["series"], results[("scenario", c)]["wing_span"])
        for c in CONTROLLERS
    }
    claims += roll_claims(rstats)
    crows = c_scale_rows(results, plan)
    write_csv(out / "c_scale.csv", crows, tuple(crows[0]) if crows else ("c_scale",))
    files.append("c_scale.csv")
    claims += c_scale_claims(crows)

    # 8. the paper's experiments as scenarios
    for n, (fname, _, _, _) in EXPERIMENTS.items():
        r = results[("experiment", n)]
        base = experiment_file(n)
        params = build_params(scenario.overrides(cycles=plan.experiment_cycles), base)
        fit = loyd_fit(r["series"], params)
        default_pitch = None
        rp = results.get(("experiment_pitch", n))
        if rp is not None:
            pp = build_params(
                scenario.overrides(cycles=plan.experiment_cycles)
                + (("wing.base_pitch", SystemParams().wing.base_pitch),),
                base,
            )
            default_pitch = {"run": rp, "fit": loyd_fit(rp["series"], pp)}
        claims += experiment_claims(n, r, fit, plan.experiment_cycles, default_pitch)
        name = f"experiment{n}_cycles.csv"
        rows = [dict(x.as_dict(), experiment=n) for x in r["cycles"]]
        write_csv(out / name, rows, ("experiment", *CYCLE_COLUMNS, "force_ratio"))
        files.append(name)
        files += write_force_model(
            out,
            f"experiment{n}_force_model",
            r["series"],
            r["cycles"],
            fit,
            f"Experiment {n} ({fname}): line force vs eqn:CWTFmodel, cycle 1",
        )
    return claims, files


def format_claims(claims: list[dict]) -> str:
    """Fixed-width table: id, holds, short measured summary."""
    w = max(len(c["id"]) for c in claims)
    lines = [f"{'claim'.ljust(w)}  holds  measured", f"{'-' * w}  -----  --------"]
    for c in claims:
        summ = c["summary"]
        if len(summ) > 110:
            summ = summ[:107] + "..."
        lines.append(f"{c['id'].ljust(w)}  {'yes' if c['holds'] else 'NO ':5s}  {summ}")
    n = sum(c["holds"] for c in claims)
    lines.append(f"{n}/{len(claims)} claims hold")
    return "\n".join(lines)
