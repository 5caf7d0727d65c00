"""Summary of a soak run (scripts/soak.sh): memory of every node, missed deadlines, and
whether the bag holds every message of every lockstep step.

    python -m kite_gu.apps.soak_report DIR [--cycles N] [--full-cycle-exit RC]

Memory: ``DIR/memory.csv`` (wall time, node, RSS); per node the median RSS of the first and of
the last quarter of the run (after the first 20 s of start-up) and the growth between them.
Completeness (:mod:`kite_gu.analysis.completeness`): every lockstep step's message on each
step topic exactly once, and every change of the latched reel-in topics the controller
published. Writes ``DIR/soak.json``; exit 0 when every check holds.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from kite_gu import bag as kbag
from kite_gu.analysis import completeness

MEMORY_GROWTH_LIMIT = 0.10  # relative, first quarter -> last quarter
WARMUP = 20.0  # [s] of wall time not counted (imports, discovery, first allocations)


def memory(path: Path) -> dict[str, dict[str, float]]:
    rows: dict[str, list[tuple[float, float]]] = {}
    with path.open() as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["node"], []).append((float(r["wall_s"]), float(r["rss_kb"])))
    out = {}
    for node, samples in sorted(rows.items()):
        a = np.array([s for s in samples if s[0] >= WARMUP]) if samples else np.zeros((0, 2))
        if len(a) < 8:
            out[node] = {"samples": len(a)}
            continue
        q = len(a) // 4
        first, last = float(np.median(a[:q, 1])), float(np.median(a[-q:, 1]))
        out[node] = {
            "samples": len(a),
            "first_quarter_kb": first,
            "last_quarter_kb": last,
            "max_kb": float(a[:, 1].max()),
            "growth": (last - first) / first,
        }
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="soak_report", description=__doc__.split("\n")[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--cycles", type=int, default=20)
    ap.add_argument("--full-cycle-exit", type=int, default=0)
    args = ap.parse_args(argv)
    d = args.dir
    try:
        metrics = json.loads((d / "metrics.json").read_text())
        mem = memory(d / "memory.csv")
        bag = completeness.check(d / "bag")
    except (kbag.BagError, OSError, ValueError, KeyError) as exc:
        print(f"soak_report: error: {exc}", file=sys.stderr)
        return 2
    flat = all(m.get("growth", 0.0) <= MEMORY_GROWTH_LIMIT for m in mem.values())
    checks = {
        "full_cycle_exit_0": args.full_cycle_exit == 0,
        "cycles_complete": metrics.get("complete_cycles", 0) >= args.cycles,
        "no_missed_deadlines": metrics.get("missed_deadlines") == 0,
        "bag_complete": bag["complete"],
        "memory_flat": flat,
    }
    report = {
        "checks": checks,
        "complete_cycles": metrics.get("complete_cycles"),
        "sim_time": metrics.get("sim_time"),
        "wall_time": metrics.get("wall_time"),
        "real_time_factor": metrics.get("real_time_factor"),
        "missed_deadlines": metrics.get("missed_deadlines"),
        "memory": mem,
        "bag": bag,
    }
    (d / "soak.json").write_text(json.dumps(report, indent=2) + "\n")
    print(
        f"soak: {report['complete_cycles']} cycles, {report['sim_time']:.0f} s sim time, "
        f"missed deadlines {report['missed_deadlines']}, {bag['steps']} steps checked"
    )
    for node, m in mem.items():
        if "growth" in m:
            print(
                f"  {node:16s} RSS {m['first_quarter_kb'] / 1024:7.1f} -> "
                f"{m['last_quarter_kb'] / 1024:7.1f} MiB ({100 * m['growth']:+.1f} %), "
                f"max {m['max_kb'] / 1024:.1f} MiB"
            )
    for topic, t in bag["topics"].items():
        print(
            f"  {topic:22s} {t['messages']:8d} messages, missing {t['missing_steps']}, "
            f"repeated {t['repeated_steps']}"
        )
    for topic, t in bag["latched"].items():
        print(
            f"  {topic:22s} {t['recorded']:8d} messages, {t['published']} changes published, "
            f"lost {t['lost']}, unexpected {t['unexpected']}"
        )
    for name, ok in checks.items():
        print(f"  {'ok  ' if ok else 'FAIL'} {name}")
    return 0 if all(checks.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
