"""Per-cycle metrics of a recorded run, from its bag (the same definitions as the in-process
runner: :func:`kite_gu.core.metrics.cycle_metrics`).

Reads the truth (``/sim/state``, ``/sim/wind``) and the controller's phase and reference
(``/controller/state``), joined by stamp, and writes ``metrics.json`` with the per-cycle
metrics, the sim_node's missed deadlines and the real-time factor (from its last
``/diagnostics``). Prints the per-cycle table.

    python -m kite_gu.apps.bag_metrics BAG [--out metrics.json] [--cycles N]

Exit code 0 when every expected cycle is complete within the safety bounds (no crash, minimum
elevation above ``--min-elevation``), 1 otherwise, 2 on a bag it cannot read.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from kite_gu import bag as kbag
from kite_gu.core.control import PHASES
from kite_gu.core.metrics import cycle_metrics, format_table
from kite_gu.ros import interface as itf


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def read_run(path: str | Path) -> dict:
    """Series (numpy arrays joined on the stamps both truth and controller have) and the last
    sim_node diagnostics of a bag."""
    path = Path(path)
    truth: dict[int, tuple] = {}
    wind: dict[int, float] = {}
    ctrl: dict[int, tuple] = {}
    diag: dict[str, str] = {}
    names_state = itf.SIM_STATE_NAMES
    with kbag.open_bag(path) as reader:
        have = {c.topic for c in reader.connections}
        missing = [t for t in (itf.SIM_STATE, itf.CONTROLLER_STATE) if t not in have]
        if missing:
            raise KeyError(f"{path}: the bag has no {', '.join(missing)}")
        wanted = [
            c
            for c in reader.connections
            if c.topic in (itf.SIM_STATE, itf.SIM_WIND, itf.CONTROLLER_STATE, itf.DIAGNOSTICS)
        ]
        for conn, _, raw in reader.messages(connections=wanted):
            msg = kbag.decode(reader, conn.msgtype, raw)
            if conn.topic == itf.SIM_STATE:
                if tuple(msg.name) != names_state:
                    continue
                p, v = msg.position, msg.velocity
                truth[_stamp(msg)] = (p[0], p[1], p[2], p[5], p[7], v[3])
            elif conn.topic == itf.SIM_WIND:
                wind[_stamp(msg)] = math.atan2(msg.vector.y, msg.vector.x)
            elif conn.topic == itf.CONTROLLER_STATE:
                if tuple(msg.name) != itf.CONTROLLER_NAMES:
                    continue
                p = msg.position
                ctrl[_stamp(msg)] = (int(p[11]), p[3])
            else:
                for st in msg.status:
                    if st.name == "kite_gu/sim_node":
                        diag = {kv.key: kv.value for kv in st.values}
    stamps = sorted(set(truth) & set(ctrl))
    t = np.array(stamps, dtype=float) * 1e-9
    tr = np.array([truth[s] for s in stamps]).reshape(-1, 6)
    ph = [PHASES[ctrl[s][0]] for s in stamps]
    last_w = 0.0
    phi_w = []
    for s in stamps:
        last_w = wind.get(s, last_w)
        phi_w.append(last_w)
    return {
        "t": t,
        "phase": np.array(ph, dtype=object),
        "theta": tr[:, 0],
        "phi": tr[:, 1],
        "r": tr[:, 2],
        "force": tr[:, 3],
        "power": tr[:, 4],
        "theta_ref": np.array([ctrl[s][1] for s in stamps]),
        "phi_w": np.array(phi_w),
        "diagnostics": diag,
    }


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
    complete = [c for c in cycles if c.complete]
    safe = all(c.min_elevation > args.min_elevation for c in complete)
    enough = len(complete) >= args.cycles if args.cycles else bool(complete)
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
        "complete_cycles": len(complete),
        "within_safety_bounds": bool(safe),
        "cycles": [c.as_dict() for c in cycles],
    }
    if args.out:
        Path(args.out).write_text(json.dumps(summary, indent=2) + "\n")
    print(format_table(cycles))
    rt = f", {summary['real_time_factor']:.1f}x real time" if args.wall_time else ""
    print(
        f"{len(complete)} complete cycles in {t_end:.1f} s of sim time{rt}; missed deadlines "
        f"{summary['missed_deadlines']}"
    )
    for topic, lat in latency.items():
        print(
            f"control latency {topic}: p50 {lat['p50_ms']:.2f} ms, p99 {lat['p99_ms']:.2f} ms,"
            f" max {lat['max_ms']:.2f} ms over the last {int(min(lat['samples'], 60000))} steps"
        )
    return 0 if (enough and safe) else 1


if __name__ == "__main__":
    sys.exit(main())
