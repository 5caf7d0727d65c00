"""Per-cycle metrics of a recorded run, from its bag (the same definitions as the in-process
runner: :func:`kite_gu.core.metrics.cycle_metrics`).

Reads the truth (``/sim/state``, ``/sim/wind``) and the controller's phase, reference and
scheduled reel-in speed (``/controller/state``), joined by stamp, and writes ``metrics.json``
with the per-cycle metrics, the requested reel-in speed (the run's ``params.yaml``), the
sim_node's missed deadlines, the real-time factor (from its last ``/diagnostics``) and
whether the bag holds every message of the run (``bag_completeness``:
:func:`kite_gu.analysis.completeness.check`, reported, not part of the exit code). Prints the
per-cycle table.

    python -m kite_gu.apps.bag_metrics BAG [--out metrics.json] [--cycles N]

Exit code 0 when every expected cycle is complete within the safety bounds (no crash, minimum
elevation above ``--min-elevation``), 1 otherwise, 2 on a bag it cannot read.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from kite_gu import bag as kbag
from kite_gu.analysis import completeness
from kite_gu.analysis.series import load_run
from kite_gu.core.metrics import cycle_metrics, format_table
from kite_gu.ros import interface as itf
from kite_gu.scenario import requested_reel_in_speed


def read_run(path: str | Path) -> dict:
    """Series (numpy arrays joined on the stamps both truth and controller have) and the last
    sim_node diagnostics of a bag (read by :func:`kite_gu.analysis.series.load_run`, which the
    ``analyze`` tool uses too).

    Raises
    ------
    KeyError
        the bag has no ``/sim/state`` or no ``/controller/state``
    kite_gu.bag.BagError
        not a bag, unreadable, or truncated (``python -m kite_gu.bag recover`` rebuilds it)
    """
    run = load_run(path, require=(itf.SIM_STATE, itf.CONTROLLER_STATE), allow_truncated=False)
    s = run.series
    out = {k: s[k] for k in ("t", "theta", "phi", "r", "force", "power", "theta_ref", "phi_w")}
    out["reel_in_speed"] = s["reel_in_speed"]  # scheduled, /controller/state (NaN if absent)
    out["reel_speed"] = s["reel_speed"]  # the drum's, /sim/state
    out["phase"] = s["phase"]
    out["diagnostics"] = run.diagnostics
    out["params"] = run.params
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bag_metrics", description=__doc__.split("\n")[0])
    ap.add_argument("bag")
    ap.add_argument("--out", help="metrics.json to write")
    ap.add_argument("--cycles", type=int, default=0, help="cycles expected (0: any)")
    ap.add_argument("--min-elevation", type=float, default=0.05, help="safety bound [rad]")
    ap.add_argument("--wall-time", type=float, help="wall time of the run [s], for the report")
    args = ap.parse_args(argv)
    try:
        run = read_run(args.bag)
        complete = completeness.check(args.bag)
    except (kbag.BagError, KeyError, OSError, ValueError) as exc:
        print(f"bag_metrics: error: {exc}", file=sys.stderr)
        return 2
    cycles = cycle_metrics(
        run["t"],
        run["phase"],
        run["theta"],
        run["phi"],
        run["r"],
        run["force"],
        run["power"],
        run["theta_ref"],
        run["phi_w"],
        reel_in_speed=run["reel_in_speed"],
        reel_speed=run["reel_speed"],
    )
    diag = run["diagnostics"]
    t_end = float(run["t"][-1]) if len(run["t"]) else 0.0
    latency = {}
    for topic in ("steering_cmd", "main_drum_cmd"):
        if f"latency_{topic}_p50_ms" in diag:
            latency[topic] = {
                k: float(diag[f"latency_{topic}_{k}"])
                for k in ("p50_ms", "p99_ms", "max_ms", "samples")
            }
    done = [c for c in cycles if c.complete]
    safe = all(c.min_elevation > args.min_elevation for c in done)
    enough = len(done) >= args.cycles if args.cycles else bool(done)
    summary = {
        "bag": str(args.bag),
        "sim_time": t_end,
        "samples": len(run["t"]),
        # sim_node counts only what happened: no counter in its diagnostics means none missed
        "missed_deadlines": int(diag.get("missed_deadlines", 0)) if diag else None,
        "sim_node": diag,
        "wall_time": args.wall_time,
        "real_time_factor": t_end / args.wall_time if args.wall_time else None,
        # wall time from the samples of a step leaving sim_node to its command arriving there
        "control_latency": latency or None,
        # the requested reel-in speed of the run's params.yaml (the flown one is per cycle)
        "reel_in_speed_requested": requested_reel_in_speed(run["params"]),
        "complete_cycles": len(done),
        "within_safety_bounds": bool(safe),
        "cycles": [c.as_dict() for c in cycles],
        # every step's messages and every latched change recorded (lockstep; reported only)
        "bag_completeness": complete,
    }
    if args.out:
        Path(args.out).write_text(json.dumps(summary, indent=2) + "\n")
    print(format_table(cycles))
    rt = f", {summary['real_time_factor']:.1f}x real time" if args.wall_time else ""
    print(
        f"{len(done)} complete cycles in {t_end:.1f} s of sim time{rt}; missed deadlines "
        f"{summary['missed_deadlines']}"
    )
    print(completeness.summary(complete))
    for topic, lat in latency.items():
        print(
            f"control latency {topic}: p50 {lat['p50_ms']:.2f} ms, p99 {lat['p99_ms']:.2f} ms,"
            f" max {lat['max_ms']:.2f} ms over the last {int(min(lat['samples'], 60000))} steps"
        )
    return 0 if (enough and safe) else 1


if __name__ == "__main__":
    sys.exit(main())
