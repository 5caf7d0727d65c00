"""Fly full power cycles in-process and print the per-cycle table.

Simulator, estimator, supervisor with the traction, transition and retraction controllers, and
the torque reeling, stepped together at the control rate (:mod:`kite_gu.core.runner`). Writes
the time series (CSV, one row per control period, units in the header) and the per-cycle
metrics (JSON) to ``--out``.

Run as ``ros2 run kite_gu cycles`` (or ``scripts/run.sh``); ``--help`` lists the options.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from kite_gu.core import runner
from kite_gu.core.errors import ConfigError
from kite_gu.core.metrics import format_table
from kite_gu.core.params import load_params, replace_path


def write_series(path: Path, res: runner.RunResult) -> None:
    """CSV of the time series; the header row names each column with its unit."""
    names = [n for n, _, _ in runner.SERIES]
    units = {n: u for n, u, _ in runner.SERIES}
    data = np.column_stack([res.series[n] for n in names]) if names else np.empty((0, 0))
    header = ",".join(f"{n} [{units[n]}]" for n in names)
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.6g")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="cycles", description=__doc__.split("\n")[0])
    ap.add_argument("--params", help="YAML parameter file (missing keys keep their defaults)")
    ap.add_argument(
        "--controller",
        choices=("elevation", "velocity_angle"),
        help="retraction controller (default: the parameter file's, elevation)",
    )
    ap.add_argument("--cycles", type=int, help="power cycles to fly (default 3)")
    ap.add_argument("--seed", type=int, help="seed of turbulence and sensor noise")
    ap.add_argument("--duration", type=float, default=1200.0, help="time limit [s] (default 1200)")
    ap.add_argument("--out", default="out/cycles", help="output directory (default out/cycles)")
    args = ap.parse_args(argv)
    try:
        params = load_params(args.params)
        if args.controller:
            params = replace_path(params, "control.retraction.controller", args.controller)
        if args.cycles is not None:
            if args.cycles < 1:
                raise ConfigError(f"--cycles: need at least 1, got {args.cycles}")
            params = replace_path(params, "control.supervisor.cycles", args.cycles)
        if not (args.duration > 0 and math.isfinite(args.duration)):
            raise ConfigError(f"--duration: need a positive number of seconds, got {args.duration}")
        t0 = time.perf_counter()
        res = runner.run(params, duration=args.duration, seed=args.seed)
        wall = time.perf_counter() - t0
    except ConfigError as exc:
        print(f"cycles: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_series(out / "series.csv", res)
    rp = params.control.retraction
    summary = {
        "ended": res.ended,
        "t_end": res.t_end,
        "wall_time": wall,
        "controller": rp.controller,
        "elevation_gains": list(res.design.k),
        "cycles": [c.as_dict() for c in res.cycles],
    }
    (out / "metrics.json").write_text(json.dumps(summary, indent=2, allow_nan=True) + "\n")

    w = params.wind
    print(
        f"Power cycles, in-process: W0 = {w.speed} m/s, turbulence {w.turbulence_intensity}, "
        f"retraction controller '{rp.controller}', reel-in "
        f"{-params.control.reeling.retraction_speed} m/s, r "
        f"{params.control.supervisor.max_length:.0f} -> "
        f"{params.control.supervisor.min_length:.0f} m, theta_ref "
        f"{params.control.theta_ref} rad"
    )
    if rp.controller == "elevation":
        k1, k2 = res.design.k
        print(
            f"elevation gains K = [{k1:.3f}, {k2:.3f}] ({rp.gain_source}); delta_eq(r) "
            f"{', '.join(f'{d:+.3f}' for d in res.design.delta_eq)} m"
        )
    print(format_table(res.cycles))
    done = [c for c in res.cycles if c.complete]
    net = sum(c.net_energy for c in done)
    print(
        f"ended: {res.ended} at t = {res.t_end:.1f} s; {len(done)} complete cycles, net "
        f"{net / 1e3:.1f} kJ; {res.t_end / wall:.0f}x real time ({wall:.1f} s wall)"
    )
    print(f"time series: {out / 'series.csv'}; metrics: {out / 'metrics.json'}")
    return 1 if res.crashed else 0


if __name__ == "__main__":
    sys.exit(main())
