"""``report.md`` of the paper reproduction (``kite_gu.apps.reproduce``): every claim with the
paper's statement and value, the measured value, the criterion and whether it holds; the
figures; the runs through the node graph.

Claims are the dicts of ``reproduce.claim`` (``id``, ``paper_label``, ``statement``,
``paper_value``, ``criterion``, ``measured``, ``holds``, ``summary``, ``note``). A claim that
does not hold is shown like the others, marked **no**, and listed again at the top with its
note (the reason, where known).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

FIGURE_CAPTIONS = {
    "phi_theta_elevation.png": "fig:PHTH_PwrCycle: phi and theta over one power cycle, "
    "elevation (state feedback) retraction",
    "phi_theta_velocity_angle.png": "fig:PHTH_PwrCycle: phi and theta over one power cycle, "
    "regularized velocity angle retraction",
    "tracking_vs_reel_speed.png": "fig:TrackErr_PwrCycles: mean retraction tracking error "
    "versus the reel-in speed",
    "tracking_vs_wind_speed.png": "fig:TrackErr_PwrCycles: mean retraction tracking error "
    "versus the wind speed",
    "loyd_force_model.png": "fig:Exp_PwrCycle_wCWTF: line force against the traction force "
    "model eqn:CWTFmodel",
    "experiment1_force_model.png": "fig:Exp_PwrCycle_GAreg as a scenario (experiment1.yaml): "
    "line force against eqn:CWTFmodel",
    "experiment2_force_model.png": "fig:Exp_PwrCycle_ElCtrl as a scenario (experiment2.yaml): "
    "line force against eqn:CWTFmodel",
}


def _md(text: Any) -> str:
    """One Markdown table cell: no line breaks, ``|`` escaped."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _value(v: Any) -> str:
    if isinstance(v, float):
        return "nan" if v != v else f"{v:.4g}"
    if isinstance(v, dict):
        return ", ".join(f"{k} {_value(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return ", ".join(_value(x) for x in v)
    return str(v)


def claims_table(claims: Sequence[dict]) -> list[str]:
    """Markdown table of ``claims`` (one row each)."""
    lines = [
        "| claim | paper | the paper says | paper's value | measured | criterion | holds |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        holds = "yes" if c["holds"] else "**no**"
        lines.append(
            "| "
            + " | ".join(
                _md(x)
                for x in (
                    f"`{c['id']}`",
                    c["paper_label"],
                    c["statement"],
                    _value(c["paper_value"]),
                    c["summary"],
                    c["criterion"],
                )
            )
            + f" | {holds} |"
        )
    return lines


def failing(claims: Sequence[dict]) -> list[str]:
    """Bullets of the claims that do not hold, with their notes."""
    out = []
    for c in claims:
        if not c["holds"]:
            why = c.get("note") or "no reason recorded beyond the measured values"
            out.append(f"- `{c['id']}` ({c['paper_label']}): measured {_md(c['summary'])}. {why}")
    return out


def _metric_row(label: str, unit: str, values: Sequence[float], scale: float, fmt: str) -> str:
    cells = ["nan" if not math.isfinite(v) else fmt.format(v * scale) for v in values]
    return f"| {label} | {unit} | " + " | ".join(cells) + " |"


GRAPH_METRICS = (
    ("traction_duration", "traction duration", "s", 1.0, "{:.2f}"),
    ("transition_duration", "transition duration", "s", 1.0, "{:.2f}"),
    ("retraction_duration", "retraction duration", "s", 1.0, "{:.2f}"),
    ("traction_energy", "energy out", "kJ", 1e-3, "{:.2f}"),
    ("retraction_energy", "energy in", "kJ", 1e-3, "{:.2f}"),
    ("net_energy", "net energy", "kJ", 1e-3, "{:.2f}"),
    ("retraction_tracking_error", "mean retraction tracking error", "rad", 1.0, "{:.4f}"),
    ("min_elevation", "minimum elevation", "rad", 1.0, "{:.4f}"),
    ("max_azimuth_from_wind", "max azimuth from the wind", "rad", 1.0, "{:.4f}"),
)


def graph_section(graph: dict, in_process: dict) -> list[str]:
    """The node-graph runs: ``graph`` maps controller -> the dict ``reproduce.run_graph``
    returns; ``in_process`` maps controller -> the first in-process scenario cycle (or
    ``None``)."""
    lines = [
        "## Through the node graph",
        "",
        "One power cycle per retraction controller flown by `scripts/full_cycle.sh` (sim, "
        "estimator, controller, reeling and recorder nodes as separate processes over DDS, "
        "lockstep), recorded to a bag and analysed by `analyze` (docs/analysis.md). The graph "
        "runs the same core; the reeling node sees a phase change one control period later "
        "than the in-process loop (docs/interfaces.md), so the numbers differ slightly. The "
        "graph records on after the phase `done` until its nodes are stopped: the claims and "
        "the table below measure its series up to the first `done` sample, where the "
        "in-process loop stops (the bag's own analysis keeps every sample).",
        "",
    ]
    if len(graph) > 1 and all("report" in g for g in graph.values()):
        lines += [
            "Both runs side by side: [graph_compare/compare.md](graph_compare/compare.md).",
            "",
        ]
    for c, g in graph.items():
        lines.append(f"### {c}")
        lines.append("")
        lines.append(
            f"- `full_cycle.sh` exit code {g['exit_code']}, wall time {g['wall_s']:.1f} s; "
            f"directory `{g['dir']}`; log `{g['log']}`"
        )
        if g.get("error"):
            lines.append(f"- **not analysed**: {g['error']}")
            lines.append("")
            continue
        m = g.get("metrics", {})
        if m:
            rtf = m.get("real_time_factor")
            lines.append(
                f"- real-time factor {rtf:.2f}x, missed deadlines {m.get('missed_deadlines')}"
                if isinstance(rtf, (int, float))
                else f"- missed deadlines {m.get('missed_deadlines')}"
            )
        lines.append(f"- analysis: [{g['report']}]({g['report']})")
        if g.get("unavailable"):
            lines.append(f"- not analysed: {json.dumps(g['unavailable'])}")
        lines.append("")
        cyc = g["cycles"][0] if g["cycles"] else None
        ref = in_process.get(c)
        if cyc is not None:
            lines += [
                "| cycle 1 | unit | node graph | in-process |",
                "|---|---|---|---|",
            ]
            for key, label, unit, scale, fmt in GRAPH_METRICS:
                a = getattr(cyc, key)
                b = getattr(ref, key) if ref is not None else math.nan
                lines.append(_metric_row(label, unit, (a, b), scale, fmt))
            lines.append("")
        for name in g.get("figures", []):
            lines += [f"![{c}: {name}]({g['analysis_dir']}/{name})", ""]
    return lines


def write_claims_report(
    out: Path,
    claims: Sequence[dict],
    files: Sequence[str],
    meta: dict,
    graph: dict | None = None,
    in_process: dict | None = None,
) -> Path:
    """Write ``out/report.md``; returns its path."""
    main = [c for c in claims if not c["id"].startswith("graph.")]
    via_graph = [c for c in claims if c["id"].startswith("graph.")]
    n_ok = sum(c["holds"] for c in claims)
    lines = [
        "# Reproduction of the paper's simulation results",
        "",
        "Zgraggen, Fagiano, Morari, *Automatic Retraction and Full Cycle Operation for a Class "
        "of Airborne Wind Energy Generators*, `sec:results`. Written by "
        "`scripts/reproduce_paper.sh` (`python -m kite_gu.apps.reproduce`); the data behind "
        "each claim are in `claims.json` and the CSV files beside this report.",
        "",
        f"- mode: {meta.get('mode')}; {meta.get('runs')} in-process runs on "
        f"{meta.get('jobs')} processes"
        + (f"; {len(graph)} runs through the node graph" if graph else ""),
        f"- wall time: {meta.get('wall_time_s', math.nan):.0f} s",
        f"- **{n_ok} of {len(claims)} claims hold**",
        "",
    ]
    bad = failing(claims)
    if bad:
        lines += ["## Claims that do not hold", "", *bad, ""]
    lines += ["## Claims (in-process closed loop)", "", *claims_table(main), ""]
    if via_graph:
        lines += [
            "## Claims through the node graph",
            "",
            "The scenario's claims computed, by the same code, from the one-cycle runs through "
            "the node graph.",
            "",
            *claims_table(via_graph),
            "",
        ]
    pngs = [f for f in files if f.endswith(".png")]
    if pngs:
        lines += ["## Figures", ""]
        for f in pngs:
            cap = FIGURE_CAPTIONS.get(f, f)
            lines += [f"### {cap}", "", f"![{cap}]({f})", ""]
    if graph:
        lines += graph_section(graph, in_process or {})
    lines += ["## Files", ""]
    lines += [f"- [`{f}`]({f})" for f in ("claims.json", "run_info.json", *files)]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
