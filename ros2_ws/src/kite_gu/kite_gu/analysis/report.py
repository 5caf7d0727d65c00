"""Outputs of the analysis: ``metrics.json``, the CSV export, the figures, ``report.md`` per
run and ``compare.md`` for several runs (docs/analysis.md describes each file)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kite_gu.core.metrics import TABLE_COLUMNS, CycleMetrics

from . import figures as figs
from .series import GROUND_WIND_COLUMNS, PRODUCTS, SERIES_COLUMNS, TEXT_COLUMNS, Run

CSV_FORMAT = "%.10g"  # significant digits of the CSV values


def json_safe(v: Any) -> Any:
    """``v`` with NaN and infinities as ``None`` and numpy scalars as Python ones."""
    if isinstance(v, dict):
        return {str(k): json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def summary(run: Run) -> dict[str, Any]:
    """What ``metrics.json`` holds (see docs/analysis.md)."""
    t = run.series["t"]
    diag = run.diagnostics
    complete = [c for c in run.cycles if c.complete]
    return {
        "bag": str(run.path),
        "source": run.source,
        "params": run.params_source,
        "samples": int(t.size),
        "sim_time": float(t[-1]) if t.size else 0.0,
        "start_time": float(t[0]) if t.size else 0.0,
        "missed_deadlines": int(diag.get("missed_deadlines", 0)) if diag else None,
        "sim_node": diag,
        "complete_cycles": len(complete),
        "cycles": [c.as_dict() for c in run.cycles],
        "traction_force_model": {
            "ccal_kg_per_m": run.ccal,
            "c_l": run.params.estimator.lift_coefficient,
            "e_eq": run.params.estimator.efficiency,
        },
        "force_model_fit": run.force_fit,
        "topics": {k: {"type": v, "count": run.counts.get(k, 0)} for k, v in run.topics.items()},
        "unavailable": dict(run.unavailable),
        "notes": list(run.notes),
        "truncated": run.truncated,
    }


def write_json(path: Path, data: Any) -> None:
    path.write_text(json.dumps(json_safe(data), indent=2) + "\n")


def _quoted(v: str) -> str:
    return '"' + v.replace('"', '""') + '"' if any(ch in v for ch in ',"\n\r') else v


def write_csv(path: Path, columns: Sequence[str], data: dict[str, np.ndarray]) -> None:
    """CSV with a header of ``columns``; numbers with 10 significant digits (``nan`` for
    missing values), text columns quoted where needed."""
    cols = []
    fmt = []
    for name in columns:
        v = data[name]
        if name in TEXT_COLUMNS:
            uniq = {x: _quoted(str(x)) for x in set(v.tolist())}
            cols.append([uniq[x] for x in v.tolist()])
            fmt.append("%s")
        else:
            cols.append(np.asarray(v, dtype=float).tolist())
            fmt.append(CSV_FORMAT)
    line = ",".join(fmt)
    with path.open("w", newline="") as fh:
        fh.write(",".join(columns) + "\n")
        fh.writelines(line % row + "\n" for row in zip(*cols, strict=True))


def write_series(out: Path, run: Run) -> list[str]:
    """``series.csv`` and, when the bag has the anemometer, ``ground_wind.csv``."""
    files = []
    write_csv(out / "series.csv", [c[0] for c in SERIES_COLUMNS], run.series)
    files.append("series.csv")
    if run.ground_wind["t"].size:
        write_csv(out / "ground_wind.csv", [c[0] for c in GROUND_WIND_COLUMNS], run.ground_wind)
        files.append("ground_wind.csv")
    return files


def write_figures(out: Path, run: Run, prefix: str = "") -> dict[str, str]:
    """Every figure the run allows, as PNG: product -> file name."""
    done = {}
    for product, (fn, name, _) in figs.FIGURES.items():
        if not run.available(product):
            continue
        fig = fn(run)
        fig.savefig(out / f"{prefix}{name}")
        done[product] = f"{prefix}{name}"
    return done


# ----------------------------------------------------------------------------------- tables
def _cell(v: Any, fmt: str, scale: float) -> str:
    if isinstance(v, float):
        return "nan" if v != v else fmt.format(v * scale)
    return fmt.format(v)


def _md(text: str) -> str:
    """``text`` for a Markdown table cell (``|`` escaped)."""
    return text.replace("|", "\\|")


def markdown_table(cycles: Sequence[CycleMetrics]) -> str:
    """The per-cycle metrics of :data:`kite_gu.core.metrics.TABLE_COLUMNS` as Markdown."""
    heads = [_md(h) for _, h, _, _ in TABLE_COLUMNS]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for c in cycles:
        d = c.as_dict()
        cells = [_cell(d[k], f, sc) for k, _, f, sc in TABLE_COLUMNS]
        if not c.complete:
            cells[0] += "*"
        lines.append("| " + " | ".join(cells) + " |")
    if any(not c.complete for c in cycles):
        lines.append("")
        lines.append("\\* incomplete cycle (no retraction, or the run ended within it)")
    return "\n".join(lines)


def _bag_line(run: Run) -> str:
    n = sum(run.counts.values())
    t = run.series["t"]
    span = f"{t[0]:.2f}-{t[-1]:.2f} s" if t.size else "no samples"
    return (
        f"`{run.path}`: {n} messages, {len(run.topics)} topics, timeline {span} ({t.size} samples)"
    )


def write_report(out: Path, run: Run, figures: dict[str, str], files: Sequence[str]) -> Path:
    """``report.md``: the run, what could not be analysed and why, the per-cycle metrics and
    every figure (the PNG files beside it)."""
    src = {
        "truth": "the simulator's truth (/sim/state)",
        "sensors": "the ground unit's sensors (/gu/line_angles, /gu/drums)",
        "": "none (no state topic)",
    }[run.source]
    diag = run.diagnostics
    lines = [
        f"# Run {run.name}",
        "",
        f"- bag: {_bag_line(run)}",
        f"- state from {src}",
        f"- parameters: {run.params_source}",
        f"- traction force model eqn:CWTFmodel: Ccal = {run.ccal:.3f} kg/m "
        f"(C_L = {run.params.estimator.lift_coefficient:g}, "
        f"E_eq = {run.params.estimator.efficiency:g}, rho = "
        f"{run.params.estimator.air_density:g} kg/m^3, A = {run.params.estimator.wing_area:g} m^2)",
    ]
    fit = run.force_fit
    if fit:
        lines.append(
            f"- fitted to this run: Ccal = {fit['ccal_fit_kg_per_m']:.3f} kg/m on the traction "
            f"samples {fit['fit_window_s'][0]:.1f}-{fit['fit_window_s'][1]:.1f} s; on the "
            f"held-out traction samples {fit['held_out_window_s'][0]:.1f}-"
            f"{fit['held_out_window_s'][1]:.1f} s the mean model force is "
            f"{fit['held_out_model_over_measured_fit']:.2f} (fitted) and "
            f"{fit['held_out_model_over_measured_params']:.2f} (parameters) times the measured"
        )
    if diag:
        lines.append(
            f"- sim_node: missed deadlines {diag.get('missed_deadlines', '0')}, "
            f"steps {diag.get('steps', '?')}"
        )
    if run.truncated:
        lines.append(f"- **truncated bag**: {run.truncated}")
    lines.append("")
    if run.unavailable or run.notes:
        lines.append("## Not analysed, and notes")
        lines.append("")
        for prod, why in run.unavailable.items():
            lines.append(f"- **{prod}** not made: {why} (needs {PRODUCTS[prod]})")
        for note in run.notes:
            lines.append(f"- {note}")
        lines.append("")
    lines += ["## Per-cycle metrics", ""]
    if run.cycles:
        complete = sum(c.complete for c in run.cycles)
        lines += [
            f"{complete} complete cycle(s) of {len(run.cycles)}; units: s, kJ, W, N, rad "
            "(definitions: `kite_gu.core.metrics`, the same as the in-process runner's).",
            "",
            markdown_table(run.cycles),
        ]
    else:
        lines.append("No cycle: " + run.unavailable.get("metrics", "no traction phase."))
    lines += ["", "## Figures", ""]
    for product, name in figures.items():
        caption = figs.FIGURES[product][2]
        lines += [f"### {caption}", "", f"![{caption}]({name})", ""]
    lines += ["## Files", ""]
    for f in files:
        lines.append(f"- [`{f}`]({f})")
    lines.append("")
    lines.append("Columns and units of the CSV files: docs/analysis.md.")
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def analyse_to(out: Path, run: Run, figures: bool = True, csv: bool = True) -> list[str]:
    """Write every output of one run into ``out`` (created); returns the file names."""
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "metrics.json", summary(run))
    files = ["metrics.json"]
    if csv:
        files += write_series(out, run)
    made = write_figures(out, run) if figures else {}
    files += list(made.values())
    write_report(out, run, made, files)
    return ["report.md", *files]


# ------------------------------------------------------------------------------- comparison
COMPARE_METRICS = (
    ("traction_duration", "traction duration", "s", 1.0, "{:.1f}"),
    ("transition_duration", "transition duration", "s", 1.0, "{:.1f}"),
    ("retraction_duration", "retraction duration", "s", 1.0, "{:.1f}"),
    ("traction_energy", "energy out (traction)", "kJ", 1e-3, "{:.2f}"),
    ("retraction_energy", "energy in (retraction)", "kJ", 1e-3, "{:.2f}"),
    ("net_energy", "net energy", "kJ", 1e-3, "{:.2f}"),
    ("mean_power", "mean power", "W", 1.0, "{:.1f}"),
    ("traction_mean_force", "mean force, traction", "N", 1.0, "{:.0f}"),
    ("retraction_mean_force", "mean force, retraction", "N", 1.0, "{:.0f}"),
    ("retraction_peak_force", "peak force, retraction", "N", 1.0, "{:.0f}"),
    ("retraction_tracking_error", "mean |theta_ref - theta|, retraction", "rad", 1.0, "{:.3f}"),
    ("min_elevation", "minimum elevation", "rad", 1.0, "{:.3f}"),
    ("max_azimuth_from_wind", "max |phi - phi_W|", "rad", 1.0, "{:.3f}"),
)


def cycle_means(run: Run) -> dict[str, float]:
    """Mean of each :data:`COMPARE_METRICS` entry over the complete cycles (NaN if none)."""
    done = [c for c in run.cycles if c.complete]
    out = {}
    for key, *_ in COMPARE_METRICS:
        vals = [getattr(c, key) for c in done if math.isfinite(getattr(c, key))]
        out[key] = float(np.mean(vals)) if vals else math.nan
    return out


def write_compare(out: Path, runs: Sequence[Run], dirs: Sequence[str]) -> Path:
    """``compare.md`` with the comparison figures, the per-run means side by side and the
    figures of each run in a table (run directories ``dirs`` relative to ``out``)."""
    made = {}
    for key, (fn, name, _) in figs.COMPARE_FIGURES.items():
        fig = fn(runs)
        fig.savefig(out / name)
        made[key] = name
    means = [cycle_means(r) for r in runs]
    names = [r.name for r in runs]
    head = ["metric (mean over complete cycles)", "unit", *names]
    if len(runs) == 2:
        head.append(f"{names[1]} - {names[0]}")
    lines = [
        "# Comparison: " + " vs ".join(names),
        "",
        *[
            f"- {n}: {_bag_line(r)}; report [{d}/report.md]({d}/report.md)"
            for n, r, d in zip(names, runs, dirs, strict=True)
        ],  # fmt: skip
        "",
        "## Per-cycle means",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    counts = [str(sum(c.complete for c in r.cycles)) for r in runs]
    lines.append(
        "| complete cycles | - | " + " | ".join(counts) + (" | |" if len(runs) == 2 else " |")
    )
    for key, label, unit, scale, fmt in COMPARE_METRICS:
        vals = [m[key] * scale for m in means]
        cells = ["nan" if v != v else fmt.format(v) for v in vals]
        if len(runs) == 2:
            d = vals[1] - vals[0]
            cells.append("nan" if d != d else fmt.format(d))
        lines.append(f"| {_md(label)} | {unit} | " + " | ".join(cells) + " |")
    lines.append("")
    for r, n in zip(runs, names, strict=True):
        if r.unavailable:
            what = "; ".join(f"{k}: {v}" for k, v in r.unavailable.items())
            lines.append(f"- {n}: not analysed: {what}")
    lines += ["", "## Comparison figures", ""]
    for key, name in made.items():
        caption = figs.COMPARE_FIGURES[key][2]
        lines += [f"### {caption}", "", f"![{caption}]({name})", ""]
    lines += ["## The runs' figures side by side", ""]
    lines.append("| " + " | ".join(names) + " |")
    lines.append("|" + "---|" * len(names))
    for product, (_, name, _) in figs.FIGURES.items():
        cells = []
        for r, d in zip(runs, dirs, strict=True):
            if r.available(product) and (out / d / name).exists():
                cells.append(f"![{product}]({d}/{name})")
            else:
                cells.append(f"({product}: {r.unavailable.get(product, 'not drawn')})")
        lines.append("| " + " | ".join(cells) + " |")
    path = out / "compare.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def relative(path: Path, start: Path) -> str:
    return os.path.relpath(path, start)
