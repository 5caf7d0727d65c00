#!/usr/bin/env python3
"""Line force through transition and retraction, before and after the border hand-over.

Flies one power cycle of the paper's scenario (W0 = 5 m/s, reel-in 2.5 m/s, 150 -> 50 m,
theta_ref = 1 rad) with each retraction controller, with the default settings ("after") and with
the settings the transition had before (``BEFORE``: target 1.0 rad from the wind, line reeled
in at a constant 1 m/s, gamma fed back, hand-over at 1.2 rad or after 30 s, gamma_min
pi/2 - 0.8), prints the force measures of docs/control.md and plots force, azimuth from the wind
and elevation against time.

Usage: python scripts/retraction_force.py [--out FILE.png]   (after `source env.sh`)
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from kite_gu.apps.reproduce import build_params, reel_in_forces, run_duration
from kite_gu.core import runner

SCENARIO = (("control.supervisor.cycles", 1),)
BEFORE = (
    ("control.transition.target_azimuth", 1.0),
    ("control.transition.done_azimuth", 1.2),
    ("control.transition.timeout", 30.0),
    ("control.transition.feedback", "gamma"),
    ("control.transition.target_lead", 0.0),
    ("control.transition.operating_point", "none"),
    ("control.transition.reel_in_full_azimuth", 2.5),  # the ramp never starts:
    ("control.transition.reel_in_start_azimuth", 2.4),  # a constant transition_speed
    ("control.reeling.transition_speed", -1.0),
    ("control.retraction.gamma_min", 0.5 * math.pi - 0.8),
    ("control.reeling.overfly_release_force", 0.0),
)


def fly(controller: str, before: bool) -> runner.RunResult:
    ov = [*SCENARIO, ("control.retraction.controller", controller)]
    if before:
        ov += BEFORE
    p = build_params(ov)
    return runner.run(p, duration=run_duration(p))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="PNG file for the figure (default: no figure)")
    args = ap.parse_args(argv)
    runs = {(c, b): fly(c, b) for c in ("elevation", "velocity_angle") for b in (True, False)}
    head = (
        f"{'controller':15s} {'settings':8s} {'hand-over s':>11s} {'az rad':>6s} "
        f"{'F_re/F_tr':>9s} {'trans+retr':>10s} {'per metre':>9s} {'trans m':>7s} "
        f"{'retr m':>6s} {'net kJ':>6s} {'|dth| rad':>9s} {'back s':>6s}"
    )
    print(head)
    for (c, b), res in runs.items():
        cyc = res.cycles[0]
        m = reel_in_forces(res.series, res.cycles[:1])
        print(
            f"{c:15s} {'before' if b else 'after':8s} {cyc.retraction_start_time:11.1f} "
            f"{m['handover_azimuth_rad'][0]:6.2f} "
            f"{cyc.retraction_mean_force / cyc.traction_mean_force:9.2f} "
            f"{m['transition_and_retraction_ratio'][0]:10.2f} "
            f"{m['reel_in_weighted_ratio'][0]:9.2f} {m['transition_reel_in_m'][0]:7.1f} "
            f"{m['retraction_reel_in_m'][0]:6.1f} {cyc.net_energy * 1e-3:6.1f} "
            f"{cyc.retraction_tracking_error:9.3f} {cyc.end:6.1f}"
        )
    if not args.out:
        return 0
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex="col")
    for j, c in enumerate(("elevation", "velocity_angle")):
        for b, style in ((True, ":"), (False, "-")):
            res = runs[(c, b)]
            s, ph = res.series, res.phase_names()
            keep = s["t"] >= 70.0
            t = s["t"][keep]
            rel = np.abs(np.remainder(s["phi"] - s["phi_w"] + math.pi, 2 * math.pi) - math.pi)
            label = "before" if b else "after"
            axes[0, j].plot(t, s["force"][keep], style, lw=1, label=label)
            axes[1, j].plot(t, rel[keep], style, lw=1, label=label)
            axes[2, j].plot(t, s["theta"][keep], style, lw=1, label=label)
            for k, name in enumerate(("transition", "retraction")):
                i = np.flatnonzero(ph == name)
                if i.size:
                    for ax in axes[:, j]:
                        ax.axvline(s["t"][i[0]], ls=style, lw=0.8, color=f"C{2 + k}")
        axes[0, j].axhline(0.5 * runs[(c, False)].cycles[0].traction_mean_force, color="k", lw=0.6)
        axes[0, j].set_title(f"{c.replace('_', ' ')} retraction")
        axes[1, j].axhline(0.5 * math.pi, color="k", lw=0.6)
        axes[2, j].set_xlabel("t [s]")
    axes[0, 0].set_ylabel("line force [N]")
    axes[1, 0].set_ylabel("|phi - phi_W| [rad]")
    axes[2, 0].set_ylabel("theta [rad]")
    axes[0, 0].legend(loc="upper right", fontsize=8)
    fig.suptitle(
        "W0 = 5 m/s, reel-in 2.5 m/s: vertical lines = start of transition (green) and "
        "retraction (red); black: half the traction force, pi/2",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
