"""The command line: ``python -m kite_gu.apps.reproduce --out DIR [--quick] [--jobs N]
[--graph]``."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from kite_gu.analysis.report import json_safe

from .graph_runs import fly_graph, graph_claims
from .outputs import format_claims, write_outputs
from .paper import CLAIM_IDS, CONTROLLERS, TURBULENCE_INTENSITY
from .plan import FULL, QUICK, make_tasks
from .runs import run_tasks


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="reproduce",
        description="Reproduce the simulation results of Zgraggen, Fagiano, Morari (sec:results) "
        "with the in-process closed loop (and with --graph through the node graph); writes "
        "report.md, claims.json, CSV and PNG files.",
    )
    ap.add_argument("--out", required=True, type=Path, help="output directory (created)")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="1 cycle per run, 3 sweep points each, 3 turbulence seeds",
    )
    ap.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="worker processes (default: os.cpu_count())",
    )
    ap.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster at ADDRESS (tcp://host:port of a `dask scheduler` whose "
        "workers have this environment); default: a local cluster of --jobs processes (none "
        "with --jobs 1)",
    )
    ap.add_argument(
        "--graph",
        action="store_true",
        help="also fly one cycle per controller through the node graph (kite_gu.graph.full_cycle) "
        "and analyse the bags (scripts/reproduce_paper.sh sets it)",
    )
    ap.add_argument("--no-graph", action="store_true", help="do not (overrides --graph)")
    args = ap.parse_args(argv)
    with_graph = args.graph and not args.no_graph
    if args.jobs < 1:
        ap.error(f"--jobs must be >= 1, got {args.jobs}")
    t0 = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[reproduce] {msg}", file=sys.stderr, flush=True)

    plan = QUICK if args.quick else FULL
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    tasks = make_tasks(plan)
    log(f"{'quick' if args.quick else 'full'} mode: {len(tasks)} runs on {args.jobs} processes")
    results, same_flight = run_tasks(tasks, args.jobs, log, args.scheduler)
    errors = {k: r["error"] for k, r in results.items() if "error" in r}
    if errors:
        for k, e in errors.items():
            log(f"error in {k}:\n{e}")
        log(f"{len(errors)} run(s) failed; no claims written")
        return 1
    graph = fly_graph(out, results, log) if with_graph else {}
    claims, files = write_outputs(out, results, plan)
    missing = set(CLAIM_IDS) - {c["id"] for c in claims}
    if missing:
        raise RuntimeError(f"claims not computed: {sorted(missing)}")
    analysed = {c: g for c, g in graph.items() if "run" in g}
    if len(analysed) == len(CONTROLLERS):
        claims += graph_claims(analysed, {k: r for k, r in results.items() if k[0] == "vmax"})
    meta = {
        "mode": "quick" if args.quick else "full",
        "plan": plan.__dict__,
        "turbulence_intensity": TURBULENCE_INTENSITY,
        "files": files,
        "runs": len(tasks),
        # tasks of equal parameters flown once (runs.distinct_flights): task -> the one flown
        "same_flight": {
            " ".join(map(str, k)): " ".join(map(str, f)) for k, f in same_flight.items()
        },
        "jobs": args.jobs,
        "wall_time_s": time.perf_counter() - t0,
        "run_wall_time_s": {" ".join(map(str, k)): r["wall"] for k, r in results.items()},
        "graph": {
            c: {k: v for k, v in g.items() if k not in ("run", "series", "cycles")}
            for c, g in graph.items()
        },
    }
    (out / "claims.json").write_text(json.dumps(json_safe(claims), indent=2) + "\n")
    (out / "run_info.json").write_text(json.dumps(json_safe(meta), indent=2) + "\n")
    from kite_gu.analysis.claims_report import write_claims_report

    first = {c: (results[("scenario", c)]["cycles"] or [None])[0] for c in CONTROLLERS}
    report_path = write_claims_report(out, claims, files, meta, graph or None, first)
    print(format_claims(claims))
    print(
        f"outputs in {out}: {report_path.name}, claims.json, run_info.json and {len(files)} "
        "CSV/PNG files"
        + (f"; node-graph runs in graph_*/ ({len(analysed)} analysed)" if graph else "")
    )
    print(f"total wall time {time.perf_counter() - t0:.1f} s")
    return 0 if len(analysed) == len(graph) else 1
