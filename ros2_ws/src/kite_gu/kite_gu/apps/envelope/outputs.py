"""The envelope's outputs: ``envelope.csv``, the heat maps, ``envelope.md`` and
``envelope.json``."""

from __future__ import annotations

import csv
import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from kite_gu.analysis import figures
from kite_gu.analysis.report import json_safe

from .grid import AXES, CONTROLLERS, Cell
from .judge import _METRIC_COLUMNS, TARGET_TEXT, TARGETS

CSV_COLUMNS = (
    *AXES,
    "veer_sign",
    "veer",
    "seed",
    "complete",
    *_METRIC_COLUMNS,
    "ended",
    *(f"pass_{k}" for k in TARGETS),
    "pass",
    "reason",
    "wall_s",
)
#: heat maps: metric column, title, unit, scale, format, target it is judged by
HEAT_MAPS = (
    ("targets_passed", "targets passed", f"of {len(TARGETS)}", 1.0, "{:.0f}", "pass"),
    ("net_energy", "net energy, cycle 1", "kJ", 1e-3, "{:.0f}", "pass_net_energy"),
    ("force_ratio", "mean retraction / traction force", "-", 1.0, "{:.2f}", "pass_force_ratio"),
    ("min_elevation_all", "min elevation (cycle 1, relaunch)", "rad", 1.0, "{:.2f}",
     "pass_min_elevation"),
    ("tracking_error", "mean |theta - theta_ref| in retraction", "rad", 1.0, "{:.3f}",
     "pass_tracking"),
    ("retraction_cost_share", "retraction cost / traction energy", "-", 1.0, "{:.2f}", None),
    ("mean_power", "mean power, cycle 1", "W", 1.0, "{:.0f}", None),
    ("reel_in_speed_mean", "reel-in speed flown", "m/s", 1.0, "{:.1f}", None),
)  # fmt: skip


def _cell_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def write_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([_cell_text(r.get(c, "")) for c in CSV_COLUMNS])


def _values(rows: list[dict], key: str) -> list:
    seen: list = []
    for r in rows:
        if r[key] not in seen:
            seen.append(r[key])
    return sorted(seen) if key != "side" else [s for s in ("left", "right", "nearest") if s in seen]


def heat_maps(out: Path, rows: list[dict]) -> list[str]:
    """One PNG per metric of :data:`HEAT_MAPS`: a panel per controller (rows of panels) and
    reel-in speed (columns of panels); in each, rows ``W0``, columns ``phi_W`` x side x
    turbulence; the value written in each cell, cells failing the metric's target crossed.
    Drawn in the package's figure style (:func:`kite_gu.analysis.figures.figure`)."""
    ctrls = [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]
    winds = _values(rows, "wind_speed")
    reels = _values(rows, "reel_in_speed")
    index = {tuple(r[a] for a in AXES): r for r in rows}
    # the columns that hold a cell (a restricted or --quick grid leaves others empty)
    cols = [
        col
        for col in itertools.product(
            _values(rows, "wind_direction"), _values(rows, "side"), _values(rows, "turbulence")
        )
        if any((r["wind_direction"], r["side"], r["turbulence"]) == col for r in rows)
    ]
    files = []
    for key, title, unit, scale, fmt, target in HEAT_MAPS:
        fig = figures.figure(
            1.2 + 0.62 * len(cols) * len(reels), 1.0 + 0.42 * len(winds) * len(ctrls)
        )
        axes = fig.subplots(len(ctrls), len(reels), squeeze=False)
        grids = []
        for ci, c in enumerate(ctrls):
            for vi, v in enumerate(reels):
                z = np.full((len(winds), len(cols)), np.nan)
                bad = np.zeros_like(z, dtype=bool)
                for wi, w in enumerate(winds):
                    for k, (d, s, ti) in enumerate(cols):
                        r = index.get((c, w, d, s, ti, v))
                        if r is None or "error" in r:
                            continue
                        val = r.get(key, math.nan)
                        z[wi, k] = float(val) * scale if val is not None else math.nan
                        bad[wi, k] = target is not None and not r.get(target, False)
                grids.append((ci, vi, z, bad))
        finite = np.concatenate([g[2][np.isfinite(g[2])] for g in grids] or [np.zeros(0)])
        # the colours span the 2nd to 98th percentile, so one outlier does not flatten the rest
        lo, hi = (
            (float(np.percentile(finite, 2)), float(np.percentile(finite, 98)))
            if finite.size
            else (0.0, 1.0)
        )
        if key == "targets_passed":
            lo, hi = 0.0, float(len(TARGETS))
        if hi <= lo:
            hi = lo + 1.0
        im = None
        for ci, vi, z, bad in grids:
            ax = axes[ci][vi]
            im = ax.imshow(
                np.ma.masked_invalid(z), cmap="viridis", vmin=lo, vmax=hi, aspect="auto",
                origin="lower",
            )  # fmt: skip
            for (wi, k), val in np.ndenumerate(z):
                if math.isfinite(val):
                    frac = min(max((val - lo) / (hi - lo), 0.0), 1.0)
                    ax.text(k, wi, fmt.format(val), ha="center", va="center", fontsize=6.5,
                            color="black" if frac > 0.6 else "white")  # fmt: skip
                else:
                    ax.text(k, wi, "-", ha="center", va="center", fontsize=6.5, color="grey")
                if bad[wi, k]:
                    ax.plot([k - 0.45, k + 0.45], [wi - 0.45, wi + 0.45], color="red", lw=0.8)
            ax.set_yticks(range(len(winds)), [f"{w:g}" for w in winds], fontsize=7)
            ax.set_xticks(
                range(len(cols)),
                [f"{d:+g}\n{s[0].upper()}\n{ti:g}" for d, s, ti in cols],
                fontsize=6.5,
            )
            ax.set_title(f"{ctrls[ci]}, reel-in {reels[vi]:g} m/s", fontsize=8)
            if vi == 0:
                ax.set_ylabel("W0 [m/s]", fontsize=8)
            if ci == len(ctrls) - 1:
                ax.set_xlabel("phi_W [rad] / side / turbulence", fontsize=7)
        if im is not None:
            fig.colorbar(im, ax=axes, shrink=0.8, extend="both", label=f"{title} [{unit}]")
        crossed = "; crossed: fails its target" if target else ""
        fig.suptitle(f"{title} [{unit}]{crossed}", fontsize=9)
        name = f"heat_{key}.png"
        fig.savefig(out / name)
        files.append(name)
    return files


def summary(rows: list[dict]) -> dict[str, Any]:
    """Passing cells per controller: all targets and each target."""
    out: dict[str, Any] = {}
    for c in CONTROLLERS:
        rs = [r for r in rows if r["controller"] == c and "error" not in r]
        if not rs:
            continue
        out[c] = {
            "cells": len(rs),
            "pass": sum(bool(r["pass"]) for r in rs),
            **{k: sum(bool(r[f"pass_{k}"]) for r in rs) for k in TARGETS},
        }
    return out


def write_markdown(
    path: Path, rows: list[dict], counts: dict, meta: dict, figures: list[str]
) -> None:
    lines = [
        "# Operating envelope, measured",
        "",
        f"{meta['cells']} cells, {meta['cycles']} cycles each, in-process "
        f"(`kite_gu.core.runner`), {meta['jobs']} jobs: wall time {meta['wall_time_s']:.0f} s. "
        f"Shear exponent {meta['shear']}, direction error {meta['direction_error']} rad at "
        f"{meta['veer_height']:g} m (veer +-{meta['veer']:.5f} rad/m, sign alternating over the "
        "grid), generated by `python -m kite_gu.apps.envelope`.",
        "",
        "Targets: " + "; ".join(f"{k}: {v}" for k, v in TARGET_TEXT.items()) + ".",
        "",
        "## Passing cells",
        "",
        "| controller | cells | all targets | " + " | ".join(TARGETS) + " |",
        "|---|" + "---|" * (len(TARGETS) + 2),
    ]
    for c, n in counts.items():
        lines.append(
            f"| {c} | {n['cells']} | {n['pass']} | " + " | ".join(str(n[k]) for k in TARGETS) + " |"
        )
    reels = _values(rows, "reel_in_speed")
    turbs = _values(rows, "turbulence")
    for c in counts:
        rs = [r for r in rows if r["controller"] == c and "error" not in r]
        lines += [
            "",
            f"## {c}: cells passing every target, of those flown (over phi_W and sides)",
            "",
            "| W0 m/s | "
            + " | ".join(f"reel-in {v:g}, I {ti:g}" for v in reels for ti in turbs)
            + " |",
            "|---|" + "---|" * (len(reels) * len(turbs)),
        ]
        for w in _values(rs, "wind_speed"):
            cells = []
            for v in reels:
                for ti in turbs:
                    sel = [
                        r
                        for r in rs
                        if r["wind_speed"] == w
                        and r["reel_in_speed"] == v
                        and r["turbulence"] == ti
                    ]
                    cells.append(f"{sum(bool(r['pass']) for r in sel)}/{len(sel)}" if sel else "-")
            lines.append(f"| {w:g} | " + " | ".join(cells) + " |")
    lines += ["", "## Figures", ""]
    lines += [f"![{f}]({f})" for f in figures]
    errors = [r for r in rows if "error" in r]
    if errors:
        lines += ["", "## Cells that could not be run", ""]
        for r in errors:
            last = r["error"].strip().splitlines()[-1]
            lines.append(
                f"- {Cell(**{k: r[k] for k in Cell.__dataclass_fields__}).label()}: {last}"
            )
    failing = [r for r in rows if "error" not in r and not r["pass"]]
    lines += [
        "",
        f"## Failing cells ({len(failing)})",
        "",
        "| controller | W0 | phi_W | side | I | reel-in | veer | failed | reason |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in failing:
        failed = ", ".join(k for k in TARGETS if not r[f"pass_{k}"])
        reason = r["reason"].replace("|", "\\|")  # a literal | inside a table cell
        lines.append(
            f"| {r['controller']} | {r['wind_speed']:g} | {r['wind_direction']:+g} | {r['side']} "
            f"| {r['turbulence']:g} | {r['reel_in_speed']:g} | {'+' if r['veer_sign'] > 0 else '-'}"
            f" | {failed} | {reason} |"
        )
    path.write_text("\n".join(lines) + "\n")


def write_outputs(out: Path, rows: list[dict], meta: dict) -> dict:
    """``envelope.csv``, the heat maps, ``envelope.md`` and ``envelope.json`` in ``out``."""
    for r in rows:
        if "error" not in r:
            r["targets_passed"] = sum(bool(r[f"pass_{k}"]) for k in TARGETS)
    write_csv(out / "envelope.csv", rows)
    ok = [r for r in rows if "error" not in r]
    figures = heat_maps(out, ok) if ok else []
    counts = summary(rows)
    write_markdown(out / "envelope.md", rows, counts, meta, figures)
    doc = {
        **meta,
        "targets": TARGET_TEXT,
        "passing": counts,
        "figures": figures,
        "rows": rows,
    }
    (out / "envelope.json").write_text(json.dumps(json_safe(doc), indent=1) + "\n")
    return counts
