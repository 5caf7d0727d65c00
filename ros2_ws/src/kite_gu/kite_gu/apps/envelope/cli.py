"""The command line: ``python -m kite_gu.apps.envelope --out DIR [--quick] [--jobs N] ...``."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from kite_gu import scenario
from kite_gu.core.errors import ConfigError

from .grid import (
    CONTROLLERS,
    CYCLES,
    DIRECTION_ERROR,
    QUICK,
    SHEAR,
    VEER_HEIGHT,
    Setup,
    cell_scenario,
    make_cells,
    quick_cells,
    veer,
)
from .judge import TARGETS
from .outputs import write_outputs
from .runs import run_cells


def _list(kind: Callable[[str], Any], allowed: Iterable | None = None):
    def parse(text: str) -> tuple:
        try:
            vals = tuple(kind(x.strip()) for x in text.split(",") if x.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated list, got {text!r}"
            ) from None
        if not vals:
            raise argparse.ArgumentTypeError("expected at least one value")
        if allowed is not None and (bad := [v for v in vals if v not in allowed]):
            raise argparse.ArgumentTypeError(f"{bad[0]!r} is not one of {', '.join(allowed)}")
        if len(set(vals)) != len(vals):
            raise argparse.ArgumentTypeError(f"a value is given twice in {text!r}")
        return vals

    return parse


def _finite(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(text)
    return v


def _controller(text: str) -> str:
    if text not in scenario.RETRACTIONS:
        raise ValueError(text)
    return scenario.RETRACTIONS[text]


def parser() -> argparse.ArgumentParser:
    from kite_gu.apps import envelope  # the package's docstring describes the sweep

    ap = argparse.ArgumentParser(
        prog="envelope",
        description=envelope.__doc__.split("\n\n")[0].replace("\n", " "),
        epilog="Exit code 0 when every cell ran (pass or fail), 1 when one could not be run, "
        "2 on a bad option.",
    )
    ap.add_argument("--out", required=True, metavar="DIR", help="output directory")
    ap.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="worker processes (default: cores)"
    )
    ap.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster at ADDRESS (tcp://host:port of a `dask scheduler` whose "
        "workers have this environment); default: a local cluster of --jobs processes (none "
        "with --jobs 1)",
    )
    ap.add_argument(
        "--quick",
        action="store_true",
        help=f"{len(QUICK)} cells with both controllers (W0 3, 5, 8 m/s; phi_W +-0.5, 0)",
    )
    g = ap.add_argument_group("axes (comma-separated lists; default: the full grid)")
    g.add_argument("--controllers", type=_list(_controller), metavar="LIST")
    g.add_argument("--wind-speeds", type=_list(_finite), metavar="LIST", help="W0 [m/s]")
    g.add_argument("--directions", type=_list(_finite), metavar="LIST", help="phi_W [rad]")
    g.add_argument("--sides", type=_list(str, ("left", "right", "nearest")), metavar="LIST")
    g.add_argument("--turbulences", type=_list(_finite), metavar="LIST")
    g.add_argument("--reel-in-speeds", type=_list(_finite), metavar="LIST", help="requested [m/s]")
    s = ap.add_argument_group("shared by every cell")
    s.add_argument("--shear", type=_finite, default=SHEAR, help=f"default {SHEAR}")
    s.add_argument(
        "--direction-error",
        type=_finite,
        default=DIRECTION_ERROR,
        metavar="RAD",
        help=f"anemometer vs wing wind direction at --veer-height (default {DIRECTION_ERROR})",
    )
    s.add_argument(
        "--veer-height", type=_finite, default=VEER_HEIGHT, metavar="M", help="default 110 m"
    )
    s.add_argument("--cycles", type=int, default=CYCLES, help=f"default {CYCLES} (>= 2)")
    s.add_argument("--duration", type=_finite, metavar="S", help="time limit per cell [s]")
    s.add_argument("--params", metavar="FILE", help="base parameter file")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="sets")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    axes = {
        "controllers": args.controllers,
        "wind_speeds": args.wind_speeds,
        "directions": args.directions,
        "sides": args.sides,
        "turbulences": args.turbulences,
        "reel_in_speeds": args.reel_in_speeds,
    }
    given = {k: v for k, v in axes.items() if v is not None}
    if args.quick and set(given) - {"controllers"}:
        ap.error("--quick flies its own cells; restrict the axes without it")
    if args.jobs < 1:
        ap.error(f"--jobs: expected at least 1, got {args.jobs}")
    if args.cycles < 2:
        ap.error(f"--cycles: expected at least 2 (the relaunch is cycle 2), got {args.cycles}")
    if args.duration is not None and not args.duration > 0:
        ap.error(f"--duration: expected seconds > 0, got {args.duration:g}")
    setup = Setup(
        shear=args.shear,
        direction_error=args.direction_error,
        veer_height=args.veer_height,
        cycles=args.cycles,
        params=args.params,
        sets=tuple(args.sets),
        duration=args.duration,
    )
    if args.quick:
        cells = quick_cells(args.controllers or CONTROLLERS)
    else:
        cells = make_cells(**given)
    try:
        # every cell's parameters up front: a bad option fails now, not in a worker
        for c in cells:
            cell_scenario(c, setup)
        from kite_gu.core.ground_view import ground_view
        from kite_gu.core.reel_limit import reel_in_table

        first = cell_scenario(cells[0], setup).params
        reel_in_table(ground_view(first))  # solved once here, then cached for the workers
    except ConfigError as exc:
        print(f"envelope: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = min(args.jobs, len(cells))
    print(f"[envelope] {len(cells)} cells on {jobs} processes -> {out}", file=sys.stderr)
    t0 = time.perf_counter()
    rows = run_cells(cells, setup, jobs, lambda m: print(m, file=sys.stderr), args.scheduler)
    wall = time.perf_counter() - t0
    meta = {
        "cells": len(cells),
        "jobs": jobs,
        "cpu_count": os.cpu_count(),
        "wall_time_s": wall,
        "quick": bool(args.quick),
        "grid": {
            "controllers": sorted({c.controller for c in cells}),
            "wind_speeds": sorted({c.wind_speed for c in cells}),
            "directions": sorted({c.wind_direction for c in cells}),
            "sides": sorted({c.side for c in cells}),
            "turbulences": sorted({c.turbulence for c in cells}),
            "reel_in_speeds": sorted({c.reel_in_speed for c in cells}),
        },
        "cycles": setup.cycles,
        "shear": setup.shear,
        "direction_error": setup.direction_error,
        "veer_height": setup.veer_height,
        "veer": abs(veer(cells[0], setup, first.wind.reference_height)),
        "params": setup.params,
        "sets": list(setup.sets),
    }
    counts = write_outputs(out, rows, meta)
    print(f"envelope: {len(cells)} cells in {wall:.1f} s wall on {jobs} processes")
    for c, n in counts.items():
        per = ", ".join(f"{k} {n[k]}" for k in TARGETS)
        print(f"  {c}: {n['pass']}/{n['cells']} pass every target ({per})")
    print(f"outputs: {out / 'envelope.md'}, envelope.csv, envelope.json, heat_*.png")
    errors = [r for r in rows if "error" in r]
    if errors:
        print(f"envelope: {len(errors)} cells could not be run (see stderr)", file=sys.stderr)
        return 1
    return 0
