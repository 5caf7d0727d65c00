"""The reproduction's figures in the style of the paper's, drawn in the style of every figure of
the package (:func:`kite_gu.analysis.figures.figure`: Agg canvas, dpi, constrained layout; the
phases shaded by :func:`kite_gu.analysis.figures.shade_phases`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from kite_gu.analysis import figures
from kite_gu.core import control as ctl
from kite_gu.core.metrics import CycleMetrics

from .paper import (
    PAPER_LAW,
    PAPER_REEL_IN_SPEED,
    PAPER_SWITCH_TO_RETRACTION,
    PAPER_SWITCH_TO_TRACTION,
    PAPER_WIND_SPEED,
    VARIANTS,
)


def _phase_names(codes: np.ndarray) -> np.ndarray:
    """The phase names of the runner's phase codes (what :func:`figures.shade_phases` takes)."""
    return np.asarray(ctl.PHASES)[np.asarray(codes).astype(int)]


def plot_phi_theta(path: Path, series: dict, cyc: CycleMetrics, controller: str) -> None:
    """``fig:PHTH_PwrCycle``: phi (dashed) and theta (solid) over one power cycle."""
    t = series["t"]
    m = (t >= cyc.start) & (t <= cyc.end)
    fig = figures.figure(7.0, 3.6)
    ax = fig.subplots()
    figures.shade_phases(ax, t[m], _phase_names(series["phase"][m]))
    ax.plot(t[m], series["theta"][m], "k-", lw=1.2, label=r"$\theta$")
    ax.plot(t[m], series["phi"][m] - series["phi_w"][m], "k--", lw=1.0, label=r"$\phi-\phi_W$")
    ax.axhline(
        series["theta_ref"][0], color="tab:red", lw=0.8, ls=":", label=r"$\theta_\mathrm{ref}$"
    )
    ax.axhline(0.5 * math.pi, color="tab:blue", lw=0.8, ls=":", label=r"$\pi/2$")
    for tp in (PAPER_SWITCH_TO_RETRACTION, PAPER_SWITCH_TO_TRACTION):
        ax.axvline(tp, color="0.5", lw=0.8, ls="-.")
    ax.set_xlabel("time [s]  (shaded: transition, retraction; dash-dot: paper's 73 s, 138 s)")
    ax.set_ylabel("angle [rad]")
    ax.set_title(f"One power cycle, {controller} retraction, W0 = 5 m/s, reel-in 2.5 m/s")
    ax.legend(loc="lower left", fontsize=8, ncol=4)
    ax.grid(alpha=0.3)
    fig.savefig(path)


def plot_sweep(path: Path, rows: list[dict], kind: str, vmax: dict) -> None:
    """``fig:TrackErr_PwrCycles``: solid the paper's velocity-angle law, dashed state feedback,
    dotted the velocity-angle controller as flown."""
    fig = figures.figure(6.0, 3.6)
    ax = fig.subplots()
    styles = {
        PAPER_LAW: ("k-o", "regularized velocity angle (the paper's law)"),
        "elevation": ("k--s", "state feedback (elevation)"),
        "velocity_angle": (":^", "regularized velocity angle as flown"),
    }
    for c in VARIANTS:
        sel = [r for r in rows if r["controller"] == c]
        if not sel:
            continue
        x = np.array([r["x"] for r in sel])
        y = np.array([r["error"] if r["complete"] else math.nan for r in sel])
        st, lab = styles[c]
        kw = {"color": "0.45"} if c == "velocity_angle" else {}
        ax.plot(x, y, st, ms=4, mfc="white", label=lab, **kw)
        bad = [r["x"] for r in sel if not r["complete"]]
        if bad:
            ax.plot(
                bad,
                np.zeros(len(bad)),
                "rx",
                ms=8,
                clip_on=False,
                label=f"{c}: crashed / incomplete",
            )
    if kind == "reel":
        ax.axvline(
            vmax[PAPER_WIND_SPEED],
            color="tab:red",
            lw=0.8,
            ls=":",
            label="max reel-in speed (static border position)",
        )
        ax.set_xlabel("reel-in speed, flown as set [m/s]  (W0 = 5 m/s)")
    else:
        infeasible = [w for w in sorted(vmax) if vmax[w] < PAPER_REEL_IN_SPEED]
        for w in infeasible:
            if w in {r["x"] for r in rows}:
                ax.axvspan(w - 0.5, w + 0.5, color="#f7d6d6", lw=0)
        ax.set_xlabel("wind speed W0 [m/s]  (reel-in 2.5 m/s requested; red: beyond max)")
    ax.set_ylabel(r"mean $|\theta_\mathrm{ref}-\theta|$ [rad]")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(path)


def plot_loyd(
    path: Path,
    t: np.ndarray,
    force: np.ndarray,
    model: np.ndarray,
    fit: dict,
    fitted: np.ndarray,
    title: str = "Traction force vs simplified model, one power cycle (elevation retraction)",
) -> None:
    """``fig:Exp_PwrCycle_wCWTF``: measured line force (solid) and model (dot-dashed); the
    samples the model was fitted on (``fitted``, boolean per sample) are shaded."""
    fig = figures.figure(7.0, 3.6)
    ax = fig.subplots()
    edges = np.flatnonzero(np.diff(np.concatenate(([0], fitted.astype(int), [0]))))
    for k, (a, b) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        ax.axvspan(t[a], t[b - 1], color="0.9", lw=0, label="fit samples" if k == 0 else None)
    ax.plot(t, force, "k-", lw=0.8, label="line force (simulated)")
    ax.plot(
        t,
        model,
        "-.",
        color="tab:red",
        lw=1.0,
        label=f"eqn:CWTFmodel, Ccal={fit['ccal_fit_kg_per_m']:.2f} kg/m "
        f"(C_L={fit['c_l_fit']:.2f}, E_eq={fit['e_eq_fit']:.2f})",
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.set_title(title)
    # placed as in figures.force_model: loc="best" searches every sample of the series (slow,
    # with a warning, once per layout pass) and lands there on these figures anyway
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    fig.savefig(path)
