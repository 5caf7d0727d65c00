"""Fly full power cycles in-process and print the per-cycle table.

Simulator, estimator, supervisor with the traction, transition and retraction controllers, and
the torque reeling, stepped together at the control rate (:mod:`kite_gu.core.runner`). Writes
the time series (CSV, one row per control period, units in the header) and the per-cycle
metrics (JSON) to ``--out``. The scenario options (``--retraction``, ``--wind-speed``,
``--reel-in-speed``, ``--set``, ...) are those of ``scripts/full_cycle.sh`` with the same mapping
to parameters (:mod:`kite_gu.scenario`); process faults (``kill:``, ``stop:``) need the node
graph and are refused here.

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

from kite_gu import scenario
from kite_gu.core import runner
from kite_gu.core.errors import ConfigError
from kite_gu.core.metrics import format_table
from kite_gu.core.schedule import write_schedule


def write_series(path: Path, res: runner.RunResult) -> None:
    """CSV of the time series; the header row names each column with its unit."""
    names = [n for n, _, _ in runner.SERIES]
    units = {n: u for n, u, _ in runner.SERIES}
    data = np.column_stack([res.series[n] for n in names]) if names else np.empty((0, 0))
    header = ",".join(f"{n} [{units[n]}]" for n in names)
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt="%.6g")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="cycles",
        description=__doc__.split("\n")[0],
        epilog="Exit code 0 when the run did not crash, 1 when it did, 2 on a bad option.",
    )
    scenario.add_arguments(ap, out_default="out/cycles")
    # the former name of --retraction, for old command lines
    ap.add_argument(
        "--controller",
        dest="retraction",
        choices=tuple(scenario.RETRACTIONS),
        help=argparse.SUPPRESS,
    )
    ap.add_argument("--duration", type=float, default=1200.0, help="time limit [s] (default 1200)")
    args = ap.parse_args(argv)
    try:
        if not (args.duration > 0 and math.isfinite(args.duration)):
            raise ConfigError(f"--duration: need a positive number of seconds, got {args.duration}")
        sc = scenario.from_args(args)
        if sc.process_faults:
            raise ConfigError(
                f"--fault {sc.process_faults[0].text()}: process faults (kill, stop) need the "
                "node graph (scripts/full_cycle.sh); the in-process run has no processes"
            )
        params = sc.params
        t0 = time.perf_counter()
        res = runner.run(params, duration=args.duration, schedule=sc.schedule)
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
        "reel_in_speed_requested": scenario.requested_reel_in_speed(params),
        "elevation_design": res.design.note,
        "cycles": [c.as_dict() for c in res.cycles],
    }
    if sc.schedule is not None:
        summary["schedule"] = [
            {"t": t, "wind_speed_estimate": w, "settings": sc.schedule.at(w)}
            for t, w in res.info["schedule_log"]
        ]
        write_schedule(sc.schedule, out / "schedule.yaml", "the settings schedule flown")
    (out / "metrics.json").write_text(json.dumps(summary, indent=2, allow_nan=True) + "\n")

    w = params.wind
    print(
        f"Power cycles, in-process: W0 = {w.speed} m/s, turbulence {w.turbulence_intensity}, "
        f"retraction controller '{rp.controller}', requested reel-in "
        f"{-params.control.reeling.retraction_speed} m/s (flown: v_in), r "
        f"{params.control.supervisor.max_length:.0f} -> "
        f"{params.control.supervisor.min_length:.0f} m, theta_ref "
        f"{params.control.theta_ref} rad"
    )
    if rp.controller == "elevation":
        print(f"elevation law: {res.design.note}; feed-forward {rp.feedforward}")
    print(format_table(res.cycles))
    for t, w in res.info.get("schedule_log", ()):
        print(sc.schedule.describe(t, w))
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
