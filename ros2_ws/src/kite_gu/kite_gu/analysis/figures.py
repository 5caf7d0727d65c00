"""Figures of a run, in the spirit of the paper's; each function returns its
:class:`matplotlib.figure.Figure` (Agg canvas, no pyplot state) for saving or inspection.

The plotted data are the run's series as they are (no smoothing, no decimation), so a test can
read them back from the figure: lines carry a ``gid`` naming what they show (for example
``path:traction`` or ``force:model``), phase shading ``phase:<name>``. Angles that wrap at
``+-pi`` (``gamma``, ``gamma_r``) are drawn with a NaN point inserted at each wrap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from kite_gu.core.metrics import CycleMetrics

from .series import Run

PHASE_COLORS = {
    "traction": "tab:blue",
    "transition": "tab:orange",
    "retraction": "tab:green",
    "safe": "tab:red",
    "done": "0.35",
    "unknown": "0.7",
}
SHADE = {"transition": "#fde9c4", "retraction": "#d6e8f7", "safe": "#f7d6d6"}
RUN_COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple")
GAMMA_MARGIN_S = 20.0  # [s] shown before the end of traction and after the retraction start


def _figure(width: float, height: float) -> Figure:
    return Figure(figsize=(width, height), dpi=110, layout="constrained")


def _runs(phase: np.ndarray) -> list[tuple[str, int, int]]:
    """Runs ``(name, i0, i1)`` (``i1`` exclusive) of equal phase."""
    if phase.size == 0:
        return []
    change = np.flatnonzero(phase[1:] != phase[:-1]) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [phase.size]))
    return [(str(phase[a]), int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def phase_mask(phase: np.ndarray, name: str) -> np.ndarray:
    """Samples of phase ``name``, each run extended by the first sample after it, so that the
    runs of consecutive phases join up when drawn."""
    m = phase == name
    ext = m.copy()
    ext[1:] |= m[:-1]
    return ext


def _shade(ax, t: np.ndarray, phase: np.ndarray) -> None:
    seen = set()
    for name, a, b in _runs(phase):
        col = SHADE.get(name)
        if col:
            ax.axvspan(
                t[a],
                t[min(b, t.size - 1)],
                color=col,
                lw=0,
                gid=f"phase:{name}",
                label=name if name not in seen else None,
            )
            seen.add(name)


def figure(width: float, height: float) -> Figure:
    """A new figure [inches] in the style of this module's (Agg canvas, no pyplot state, its
    dpi and constrained layout), for figures drawn elsewhere: the paper reproduction's
    (:mod:`kite_gu.apps.reproduce.plots`) and the envelope's heat maps. Save it with
    ``fig.savefig(path)`` (at the figure's dpi)."""
    return _figure(width, height)


def shade_phases(ax, t: np.ndarray, phase: np.ndarray) -> None:
    """Shade the transition, retraction and safe phases of ``phase`` (phase names, one per
    sample of ``t``) as this module's figures do (:data:`SHADE`, gid ``phase:<name>``, one
    legend entry per phase)."""
    _shade(ax, t, phase)


def _cycle_slice(t: np.ndarray, c: CycleMetrics) -> np.ndarray:
    return (t >= c.start) & (t <= c.end)


def broken(x: np.ndarray, y: np.ndarray, jump: float = math.pi) -> tuple[np.ndarray, np.ndarray]:
    """``x, y`` with a NaN point inserted between samples where ``|dy| > jump`` (wraps)."""
    if y.size < 2:
        return x, y
    at = np.flatnonzero(np.abs(np.diff(y)) > jump) + 1
    return (
        np.insert(x, at, 0.5 * (x[at - 1] + x[at])),
        np.insert(y.astype(float), at, np.nan),
    )


def _grid(n: int, max_cols: int = 4) -> tuple[int, int]:
    cols = max(1, min(n, max_cols))
    return int(math.ceil(n / cols)), cols


def _nodata(fig: Figure, text: str) -> Figure:
    ax = fig.subplots()
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)
    ax.set_axis_off()
    return fig


# ------------------------------------------------------------------------------- one run
def path(run: Run) -> Figure:
    """The ``(phi, theta)`` path of each cycle, coloured by phase (gid ``path:<phase>``)."""
    s = run.series
    windows = [(f"cycle {c.cycle}" + ("" if c.complete else " (incomplete)"), c)
               for c in run.cycles]  # fmt: skip
    if not windows:
        windows = [("whole run (no traction phase)", None)]
    rows, cols = _grid(len(windows))
    fig = _figure(3.6 * cols, 3.0 * rows + 0.4)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, (title, c) in zip(axes, windows, strict=False):
        m = _cycle_slice(s["t"], c) if c is not None else np.ones(s["t"].size, bool)
        phi, theta, ph = s["phi"][m], s["theta"][m], s["phase"][m]
        for name, col in PHASE_COLORS.items():
            pm = phase_mask(ph, name)
            if not (ph == name).any():
                continue
            ax.plot(
                np.where(pm, phi, np.nan),
                np.where(pm, theta, np.nan),
                color=col,
                lw=0.9,
                label=name,
                gid=f"path:{name}",
            )
        if phi.size:
            ax.plot(phi[:1], theta[:1], "ko", ms=4, gid="path:start")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(r"azimuth $\phi$ [rad]")
        ax.set_ylabel(r"elevation $\theta$ [rad]")
        ax.grid(alpha=0.3)
    for ax in axes[len(windows) :]:
        ax.set_axis_off()
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"{run.name}: path, coloured by phase (dot: cycle start)", fontsize=10)
    return fig


def angles(run: Run) -> Figure:
    """Time courses of ``phi`` (with ``phi_W``) and of ``theta`` with ``theta_ref``."""
    s = run.series
    fig = _figure(9.0, 5.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for ax in (ax1, ax2):
        _shade(ax, s["t"], s["phase"])
    ax1.plot(s["t"], s["phi"], "k-", lw=0.7, label=r"$\phi$", gid="angles:phi")
    ax1.plot(s["t"], s["phi_w"], "--", color="tab:blue", lw=0.8, label=r"$\phi_W$",
             gid="angles:phi_w")  # fmt: skip
    ax2.plot(s["t"], s["theta"], "k-", lw=0.8, label=r"$\theta$", gid="angles:theta")
    ax2.plot(s["t"], s["theta_ref"], "--", color="tab:red", lw=1.0,
             label=r"$\theta_\mathrm{ref}$", gid="angles:theta_ref")  # fmt: skip
    ax1.set_ylabel("azimuth [rad]")
    ax2.set_ylabel("elevation [rad]")
    ax2.set_xlabel("time [s]  (shaded: transition, retraction)")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right", ncol=4)
    fig.suptitle(f"{run.name}: azimuth and elevation")
    return fig


def gamma_windows(run: Run) -> list[tuple[CycleMetrics, float, float]]:
    """``(cycle, t0, t1)`` of each cycle with a retraction: from ``GAMMA_MARGIN_S`` before the
    end of its traction phase to ``GAMMA_MARGIN_S`` after the start of its retraction."""
    out = []
    for c in run.cycles:
        if math.isfinite(c.retraction_start_time) and math.isfinite(c.traction_end_time):
            out.append(
                (c, c.traction_end_time - GAMMA_MARGIN_S, c.retraction_start_time + GAMMA_MARGIN_S)
            )
    return out


def gamma(run: Run) -> Figure:
    """``gamma`` (dashed) and ``gamma_r`` (solid) through each traction-to-retraction
    transition (``fig:GAvsGAreg_PwrCycle_SKPdata``), with the active ``gamma_ref`` (dotted)."""
    s = run.series
    wins = gamma_windows(run)
    if not wins:
        return _nodata(_figure(6, 3), "no traction-to-retraction transition")
    rows, cols = _grid(len(wins), 3)
    fig = _figure(4.6 * cols, 3.0 * rows + 0.4)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, (c, t0, t1) in zip(axes, wins, strict=False):
        m = (s["t"] >= t0) & (s["t"] <= t1)
        t = s["t"][m]
        _shade(ax, t, s["phase"][m])
        ax.plot(*broken(t, s["gamma"][m]), "k--", lw=0.8, label=r"$\gamma$", gid="gamma:gamma")
        ax.plot(*broken(t, s["gamma_r"][m]), "k-", lw=1.0, label=r"$\gamma^r$",
                gid="gamma:gamma_r")  # fmt: skip
        if np.isfinite(s["gamma_ref"][m]).any():
            ax.plot(*broken(t, s["gamma_ref"][m]), ":", color="tab:red", lw=1.0,
                    label=r"$\gamma_\mathrm{ref}$", gid="gamma:gamma_ref")  # fmt: skip
        ax.axvline(c.traction_end_time, color="0.4", lw=0.8, ls="-.", gid="gamma:traction_end")
        ax.axvline(c.retraction_start_time, color="0.4", lw=0.8, ls=":",
                   gid="gamma:retraction_start")  # fmt: skip
        ax.set_title(f"cycle {c.cycle}", fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("angle [rad]")
        ax.set_ylim(-math.pi - 0.2, math.pi + 0.2)
        ax.grid(alpha=0.3)
    for ax in axes[len(wins) :]:
        ax.set_axis_off()
    axes[0].legend(fontsize=7, loc="lower left", ncol=2)
    fig.suptitle(
        f"{run.name}: velocity angle and regularized velocity angle through the transition "
        "(dash-dot: end of traction, dotted: start of retraction)",
        fontsize=10,
    )
    return fig


def force_model(run: Run) -> Figure:
    """Line force and mechanical power against the traction force model ``eqn:CWTFmodel``
    (``fig:Exp_PwrCycle_wCWTF``): measured solid; the model with the anemometer's wind as the
    wing's (as in the paper) and the run's ``Ccal`` (estimator parameters) dot-dashed, and with
    ``Ccal`` fitted to the run (:func:`~.series.fit_force_model`) dashed."""
    s = run.series
    est = run.params.estimator
    fig = _figure(9.0, 5.4)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for ax in (ax1, ax2):
        _shade(ax, s["t"], s["phase"])
    ax1.plot(s["t"], s["force"], "k-", lw=0.6, label="line force", gid="force:measured")
    ax1.plot(s["t"], s["force_model"], "-.", color="tab:red", lw=1.0,
             label="model, anemometer wind", gid="force:model")  # fmt: skip
    fit = run.force_fit
    if fit:
        ax1.plot(s["t"], s["force_model_fit"], "--", color="tab:blue", lw=0.9,
                 label=f"model, Ccal fitted = {fit['ccal_fit_kg_per_m']:.1f} kg/m",
                 gid="force:model_fit")  # fmt: skip
    ax2.plot(s["t"], s["power"] * 1e-3, "k-", lw=0.6, label="mechanical power",
             gid="power:measured")  # fmt: skip
    ax2.plot(s["t"], s["power_model"] * 1e-3, "-.", color="tab:red", lw=1.0,
             label="model x reel-out speed", gid="power:model")  # fmt: skip
    if fit:
        ax2.plot(s["t"], s["power_model_fit"] * 1e-3, "--", color="tab:blue", lw=0.9,
                 label="fitted model x reel-out speed", gid="power:model_fit")  # fmt: skip
    ax1.set_ylabel("force [N]")
    ax2.set_ylabel("power [kW]")
    ax2.set_xlabel("time [s]  (shaded: transition, retraction)")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right", ncol=3)
    fig.suptitle(
        f"{run.name}: force and power vs eqn:CWTFmodel, Ccal = {run.ccal:.2f} kg/m "
        f"(C_L = {est.lift_coefficient:g}, E_eq = {est.efficiency:g})",
        fontsize=10,
    )
    return fig


def length(run: Run) -> Figure:
    """Line length ``r`` with the supervisor's switching lengths."""
    s = run.series
    sup = run.params.control.supervisor
    fig = _figure(9.0, 3.2)
    ax = fig.subplots()
    _shade(ax, s["t"], s["phase"])
    ax.plot(s["t"], s["r"], "k-", lw=1.0, label="line length r", gid="length:r")
    ax.axhline(sup.max_length, color="tab:blue", lw=0.8, ls="--", label="max_length",
               gid="length:max")  # fmt: skip
    ax.axhline(sup.min_length, color="tab:green", lw=0.8, ls="--", label="min_length",
               gid="length:min")  # fmt: skip
    ax.set_xlabel("time [s]  (shaded: transition, retraction)")
    ax.set_ylabel("length [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right", ncol=3)
    fig.suptitle(f"{run.name}: line length")
    return fig


def ground_wind(run: Run) -> Figure:
    """Ground wind speed (dotted) and its one-minute average (solid), and its direction."""
    g = run.ground_wind
    fig = _figure(9.0, 4.4)
    ax1, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    ax1.plot(g["t"], g["speed"], ":", color="0.3", lw=0.8, label="anemometer",
             gid="wind:speed")  # fmt: skip
    ax1.plot(g["t"], g["speed_1min"], "k-", lw=1.3, label="1 min average", gid="wind:average")
    ax2.plot(g["t"], g["direction"], "k-", lw=0.8, gid="wind:direction")
    ax1.set_ylabel("speed [m/s]")
    ax2.set_ylabel("direction [rad]")
    ax2.set_xlabel("time [s]")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    ax1.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"{run.name}: ground wind ({run.params.estimator.anemometer_height:g} m)")
    return fig


def path3d(run: Run) -> Figure:
    """The wing's path in G (``eqn:WingPos``), coloured by phase, with its ground projection."""
    s = run.series
    fig = _figure(7.0, 6.0)
    ax = fig.add_subplot(projection="3d")
    ph = s["phase"]
    for name, col in PHASE_COLORS.items():
        if not (ph == name).any():
            continue
        pm = phase_mask(ph, name)
        ax.plot(
            np.where(pm, s["x"], np.nan),
            np.where(pm, s["y"], np.nan),
            np.where(pm, s["z"], np.nan),
            color=col,
            lw=0.7,
            label=name,
            gid=f"path3d:{name}",
        )
    ax.plot(s["x"], s["y"], np.zeros_like(s["x"]), color="0.6", lw=0.5,
            label="ground projection", gid="path3d:ground")  # fmt: skip
    ax.plot([0.0], [0.0], [0.0], "k^", ms=6, label="ground unit", gid="path3d:gu")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{run.name}: path of the wing in G")
    return fig


ENERGY_BARS = (
    ("traction_energy", "out (traction)", "tab:blue"),
    ("retraction_energy", "in (retraction)", "tab:orange"),
    ("net_energy", "net", "k"),
)


def energy(run: Run) -> Figure:
    """Energy per cycle [kJ]: generated in traction, spent in retraction, net (the metrics'
    values; incomplete cycles hatched). Bar containers are labelled with the metric's name."""
    fig = _figure(max(5.0, 1.0 + 0.8 * len(run.cycles)), 3.6)
    ax = fig.subplots()
    k = np.array([c.cycle for c in run.cycles], dtype=float)
    width = 0.27
    for j, (key, _label, col) in enumerate(ENERGY_BARS):
        vals = np.array([getattr(c, key) for c in run.cycles]) * 1e-3
        bars = ax.bar(k + (j - 1) * width, vals, width, color=col, label=key,
                      gid=f"energy:{key}")  # fmt: skip
        for b, c in zip(bars, run.cycles, strict=True):
            if not c.complete:
                b.set_hatch("//")
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_xticks(k)
    ax.set_xlabel("cycle  (hatched: incomplete)")
    ax.set_ylabel("energy [kJ]")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(ax.containers, [lab for _, lab, _ in ENERGY_BARS], fontsize=7)
    fig.suptitle(f"{run.name}: mechanical energy per cycle")
    return fig


#: product -> (function, file name, caption)
FIGURES = {
    "path": (path, "path.png", "(phi, theta) path of each cycle, coloured by phase"),
    "angles": (angles, "angles.png", "phi and theta over time, with phi_W and theta_ref"),
    "gamma": (
        gamma,
        "gamma.png",
        "gamma (dashed) and gamma_r (solid) through the traction-to-retraction transition "
        "(fig:GAvsGAreg_PwrCycle_SKPdata)",
    ),
    "force_model": (
        force_model,
        "force_model.png",
        "line force and mechanical power against the traction force model eqn:CWTFmodel "
        "(fig:Exp_PwrCycle_wCWTF)",
    ),
    "length": (length, "length.png", "line length"),
    "ground_wind": (ground_wind, "ground_wind.png", "ground wind and its one-minute average"),
    "path3d": (path3d, "path3d.png", "3D path of the wing with its ground projection"),
    "energy": (energy, "energy.png", "energy per cycle"),
}


# ------------------------------------------------------------------------------ comparison
def compare_energy(runs: Sequence[Run]) -> Figure:
    """Energy out, in and net per cycle of each run side by side (gid
    ``compare:<metric>:<run index>``)."""
    fig = _figure(10.0, 3.4)
    axes = fig.subplots(1, 3, sharex=True)
    width = 0.8 / max(len(runs), 1)
    for ax, (key, label, _) in zip(axes, ENERGY_BARS, strict=True):
        for j, run in enumerate(runs):
            k = np.array([c.cycle for c in run.cycles], dtype=float)
            vals = np.array([getattr(c, key) for c in run.cycles]) * 1e-3
            ax.bar(k + (j - 0.5 * (len(runs) - 1)) * width, vals, width,
                   color=RUN_COLORS[j % len(RUN_COLORS)], label=run.name,
                   gid=f"compare:{key}:{j}")  # fmt: skip
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_xticks(sorted({c.cycle for r in runs for c in r.cycles}))
        ax.set_title(f"energy {label} [kJ]", fontsize=9)
        ax.set_xlabel("cycle")
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=7)
    fig.suptitle("energy per cycle")
    return fig


def compare_retraction(runs: Sequence[Run]) -> Figure:
    """``theta`` and ``theta_ref`` over each retraction against the time since it started,
    every run in its colour (gid ``compare:theta:<run index>:<cycle>``)."""
    fig = _figure(9.0, 3.8)
    ax = fig.subplots()
    for j, run in enumerate(runs):
        s = run.series
        col = RUN_COLORS[j % len(RUN_COLORS)]
        for c in run.cycles:
            m = _cycle_slice(s["t"], c) & (s["phase"] == "retraction")
            if not m.any():
                continue
            tt = s["t"][m] - c.retraction_start_time
            ax.plot(tt, s["theta"][m], "-", color=col, lw=0.9,
                    label=run.name if c.cycle == 1 else None,
                    gid=f"compare:theta:{j}:{c.cycle}")  # fmt: skip
            ax.plot(tt, s["theta_ref"][m], ":", color=col, lw=0.8)
    ax.set_xlabel("time since the start of the retraction [s]  (dotted: theta_ref)")
    ax.set_ylabel(r"elevation $\theta$ [rad]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle("elevation in retraction")
    return fig


def compare_path(runs: Sequence[Run]) -> Figure:
    """``(phi, theta)`` of the transition and retraction of every cycle, every run in its
    colour (gid ``compare:path:<run index>``)."""
    fig = _figure(6.5, 4.4)
    ax = fig.subplots()
    for j, run in enumerate(runs):
        s = run.series
        m = phase_mask(s["phase"], "transition") | phase_mask(s["phase"], "retraction")
        ax.plot(np.where(m, s["phi"], np.nan), np.where(m, s["theta"], np.nan), "-",
                color=RUN_COLORS[j % len(RUN_COLORS)], lw=0.8, label=run.name,
                gid=f"compare:path:{j}")  # fmt: skip
    ax.set_xlabel(r"azimuth $\phi$ [rad]")
    ax.set_ylabel(r"elevation $\theta$ [rad]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.suptitle("path in transition and retraction")
    return fig


COMPARE_FIGURES = {
    "compare_energy": (compare_energy, "compare_energy.png", "energy per cycle"),
    "compare_retraction": (
        compare_retraction,
        "compare_retraction.png",
        "elevation and its reference in every retraction",
    ),
    "compare_path": (compare_path, "compare_path.png", "path in transition and retraction"),
}
