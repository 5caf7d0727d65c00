#!/usr/bin/env python3
"""Measure each control choice of docs/control.md against its alternative on one subset of the
envelope (the same cells, seeds, shear and direction error as scripts/envelope.sh).

    source env.sh && python scripts/control_choices.py [--jobs 2] [--only NAME ...]

Prints one row per variant and controller: cells passing every target and each target, the
mean tracking error, force ratio, net energy and mean power over the cells that completed.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

from kite_gu.apps import envelope as env

#: the subset: light to strong wind, both sides, calm and turbulent, the paper's reel-in
CELLS = dict(
    wind_speeds=(3.0, 4.0, 5.0, 8.0),
    directions=(0.0,),
    sides=("left", "right"),
    turbulences=(0.0, 0.1),
    reel_in_speeds=(2.5,),
)

VARIANTS: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    ("defaults", (), ("elevation", "velocity_angle")),
    # elevation controller
    ("elevation: no feed-forward", ("control.retraction.feedforward=none",), ("elevation",)),
    ("elevation: integral 0.05", ("control.retraction.integral_gain=0.05",), ("elevation",)),
    ("elevation: paper's fixed gains [1.4, 4.6]",
     ("control.retraction.elevation_gains=fixed",), ("elevation",)),
    ("elevation: scheduled [0.12, 0.4]",
     ("control.retraction.scheduled_gains=[0.12, 0.4]",), ("elevation",)),
    ("elevation: scheduled [1.0, 1.8]",
     ("control.retraction.scheduled_gains=[1.0, 1.8]",), ("elevation",)),
    # velocity-angle controller
    ("velocity angle: reference pi/2 (paper)",
     ("control.retraction.velocity_angle_reference=border",), ("velocity_angle",)),
    ("velocity angle: no feed-forward (paper)",
     ("control.retraction.velocity_angle_feedforward=none",), ("velocity_angle",)),
    ("velocity angle: the paper's law, K_c 0.28",
     ("control.retraction.velocity_angle_reference=border",
      "control.retraction.velocity_angle_feedforward=none",
      "control.retraction.gain=0.28"), ("velocity_angle",)),
    # both
    ("wind direction from the anemometer only",
     ("estimator.direction_source=anemometer",), ("elevation", "velocity_angle")),
    ("reel-in as requested (no schedule)",
     ("control.reeling.reel_in_schedule=fixed",), ("elevation", "velocity_angle")),
    ("traction: fixed gain (no light-wind rise)",
     ("control.traction.gain_reference_force=0",), ("elevation",)),
    ("traction: no floor raise", ("control.traction.max_floor_raise=0",), ("elevation",)),
    ("traction: no power raise", ("control.traction.max_power_raise=0",), ("elevation",)),
    ("traction: gravity compensation",
     ("control.traction.gravity_compensation=load",), ("elevation",)),
)  # fmt: skip


def summarize(rows: list[dict]) -> str:
    ok = [r for r in rows if r.get("complete")]
    n = len(rows)
    counts = " ".join(f"{k} {sum(bool(r.get(f'pass_{k}')) for r in rows)}" for k in env.TARGETS)

    def mean(key: str) -> float:
        v = np.array([r.get(key, math.nan) for r in ok], dtype=float)
        v = v[np.isfinite(v)]
        return float(np.mean(v)) if v.size else math.nan

    return (
        f"{sum(bool(r.get('pass')) for r in rows):2d}/{n} pass ({counts}); mean over "
        f"{len(ok)} complete: |dth| {mean('tracking_error'):.3f} rad, F_re/F_tr "
        f"{mean('force_ratio'):.2f}, net {mean('net_energy') / 1e3:.1f} kJ, P "
        f"{mean('mean_power'):.0f} W, min theta {mean('min_elevation_all'):.2f} rad"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--only", nargs="*", help="variant names (substrings) to run")
    ap.add_argument(
        "--wind-speeds", help="comma-separated W0 [m/s] instead of the subset's 3, 4, 5, 8"
    )
    args = ap.parse_args(argv)
    cells_axes = dict(CELLS)
    if args.wind_speeds:
        cells_axes["wind_speeds"] = tuple(float(w) for w in args.wind_speeds.split(","))
    t0 = time.perf_counter()
    n_cells = 0
    for name, sets, controllers in VARIANTS:
        if args.only and not any(o in name for o in args.only):
            continue
        for c in controllers:
            cells = env.make_cells(controllers=(c,), **cells_axes)
            rows = env.run_cells(cells, env.Setup(sets=sets), args.jobs)
            n_cells += len(cells)
            errors = [r["error"] for r in rows if "error" in r]
            if errors:
                print(errors[0], file=sys.stderr)
                return 1
            print(f"{name:45s} {c:15s} {summarize(rows)}", flush=True)
    print(f"{n_cells} cells in {time.perf_counter() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
