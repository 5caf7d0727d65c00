"""Find the controller settings that maximize the mean cycle power at one wind speed, or a
schedule of them over wind speeds.

    python -m kite_gu.apps.optimize (--wind-speed W | --schedule [W,W,...]) [--out DIR]
        [--turbulence I] [--seeds N] [--cycles C] [--generations G] [--popsize P]
        [--jobs J | --scheduler ADDR] ...
    (what scripts/optimize.sh runs)

CMA-ES (:mod:`kite_gu.optimize.search`) over the decision variables
(:mod:`kite_gu.optimize.variables`), each setting flown in-process over ``--seeds`` turbulence
seeds (1..N) for ``--cycles`` whole cycles; the objective and its constraints:
:mod:`kite_gu.optimize.objective`. The simulated world is set by the scenario options
(``--wind-speed``, ``--turbulence``, ``--params``, ``--set``); the settings searched are the
ground unit's only.

Leaves DIR/journal.jsonl (every flown seed: started again with the same DIR and options, the
search goes on from it), DIR/best.json (the best setting, its power against the start's, the
constraints, the time taken) and DIR/best.params.yaml (the best setting as a parameter file for
``--params`` of scripts/run.sh and scripts/full_cycle.sh). Exit 0 when a feasible setting was
found, 1 if none was, 2 on a bad option.

``--schedule`` searches each wind speed (default 3, 4, ..., 10 m/s) the same way into
DIR/w<W>/ (each resumable), then writes DIR/schedule.yaml: the best feasible settings per wind,
the settings schedule the supervisor interpolates on its *estimated* wind (kite_gu.core.schedule;
``scripts/full_cycle.sh --schedule DIR/schedule.yaml``), and DIR/schedule.json (each wind's
result). A wind without a feasible setting is left out of the schedule and named. Exit 0 when
every wind has one, 1 if some has not, 2 on a bad option.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

from kite_gu import scenario
from kite_gu.core import schedule as sch
from kite_gu.core.errors import ConfigError
from kite_gu.core.schedule import load_schedule, write_schedule
from kite_gu.graph import rundir
from kite_gu.optimize import objective as obj
from kite_gu.optimize import search
from kite_gu.optimize import variables as var


def _say(text: str) -> None:
    print(f"[optimize] {text}", file=sys.stderr, flush=True)


_positive_int = scenario.int_at_least(1)
_float = scenario.finite_float
DEFAULT_WINDS = (3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0)
"""[m/s] the wind speeds of ``--schedule`` (the paper's system flies in 3-6 m/s)"""


def _winds(text: str) -> tuple[float, ...]:
    try:
        ws = tuple(float(w) for w in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected wind speeds W,W,... [m/s], got {text!r}"
        ) from None
    if not all(math.isfinite(w) and w > 0.0 for w in ws) or list(ws) != sorted(set(ws)):
        raise argparse.ArgumentTypeError(f"expected increasing wind speeds > 0 [m/s], got {text!r}")
    return ws


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="optimize.sh",
        description=__doc__.split("\n")[0],
        epilog="\n".join(__doc__.split("\n")[5:]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    which = ap.add_mutually_exclusive_group(required=True)
    which.add_argument(
        "--wind-speed",
        type=_float,
        metavar="W",
        help="mean wind speed W0 [m/s] at the 5 m anemometer (the simulated world's)",
    )
    which.add_argument(
        "--schedule",
        type=_winds,
        nargs="?",
        const=DEFAULT_WINDS,
        metavar="W,W,...",
        help="a search at each of these wind speeds W0 [m/s] (default "
        f"{','.join(f'{w:g}' for w in DEFAULT_WINDS)}) and the schedule of their bests",
    )
    ap.add_argument(
        "--out", type=Path, help="output directory (default: a new out/optimize/DATE-TIME)"
    )
    ap.add_argument("--default-out", default="out/optimize", help=argparse.SUPPRESS)
    ap.add_argument(
        "--turbulence", type=_float, default=0.1, metavar="I", help="turbulence intensity (0.1)"
    )
    ap.add_argument(
        "--seeds", type=_positive_int, default=3, metavar="N", help="turbulence seeds 1..N (3)"
    )
    ap.add_argument(
        "--cycles", type=_positive_int, default=2, metavar="C", help="cycles per flight (2)"
    )
    ap.add_argument("--generations", type=_positive_int, default=20, metavar="G", help="(20)")
    ap.add_argument(
        "--popsize", type=_positive_int, default=8, metavar="P", help="settings per generation (8)"
    )
    ap.add_argument(
        "--sigma0", type=_float, default=0.25, help="initial step in the unit cube (0.25)"
    )
    ap.add_argument("--cma-seed", type=_positive_int, default=1, help="the search's seed (1)")
    ap.add_argument(
        "--held-out",
        type=int,
        default=5,
        metavar="K",
        help="then fly the start and the best on K seeds the search did not use (N+1..N+K; "
        "default 5, 0: none)",
    )
    ap.add_argument(
        "--jobs",
        type=_positive_int,
        default=os.cpu_count() or 1,
        metavar="J",
        help="worker processes of the local Dask cluster (default: the cores; 1: no cluster)",
    )
    ap.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="run the flights on the Dask cluster at ADDR (tcp://host:port) instead",
    )
    ap.add_argument("--params", metavar="FILE", help="base parameter file (default: defaults)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="any parameter")
    return ap


def setup_of(args: argparse.Namespace, wind_speed: float | None = None) -> search.Setup:
    """The search the options describe, at ``wind_speed`` (default ``--wind-speed``;
    ``ConfigError`` naming a bad option)."""
    if args.turbulence < 0.0:
        raise ConfigError(f"--turbulence: expected >= 0, got {args.turbulence}")
    base = scenario.build(
        args.params,
        args.set,
        wind_speed=args.wind_speed if wind_speed is None else wind_speed,
        turbulence=args.turbulence,
        cycles=args.cycles,
    ).params
    return search.Setup(
        base,
        tuple(range(1, args.seeds + 1)),
        args.generations,
        args.popsize,
        sigma0=args.sigma0,
        cma_seed=args.cma_seed,
    )


def _summary(e: obj.Evaluation) -> dict:
    return {
        "power": e.power,
        "feasible": e.feasible,
        "violations": e.violations,
        "settings": var.as_dict(e.x),
        "per_seed": [
            {
                "seed": r["seed"],
                "power": r["energy"] / r["duration"] if r["duration"] > 0 else math.nan,
                "cycles": r["cycles"],
                "ended": r["ended"],
                "violations": {k: v for k, v in r["violations"].items() if v > 0.0},
                "min_elevation": r.get("min_elevation", math.nan),
            }
            for r in e.rows
        ],
    }


def _check_out(out: Path | None, *holds: str) -> None:
    """An existing ``--out`` must be a search's own directory (a file matching one of the
    glob patterns ``holds`` is in it: an interrupted schedule search has its winds' journals
    and no schedule.json yet)."""
    if out is None or not out.exists() or not any(out.iterdir()):
        return
    if not any(next(out.glob(h), None) is not None for h in holds):
        raise ConfigError(f"--out: {out} exists and holds no {' or '.join(holds)} of a search")


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    if args.held_out < 0:
        ap.error(f"--held-out: expected an integer >= 0, got {args.held_out}")
    try:
        if args.schedule is not None:
            setups = [setup_of(args, w) for w in args.schedule]  # every option checked first
            _check_out(args.out, "schedule.json", "w*/journal.jsonl")
        else:
            setups = [setup_of(args)]
            _check_out(args.out, "journal.jsonl")
    except ConfigError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    out = args.out if args.out is not None else rundir.output_dir(None, args.default_out, "")
    if args.schedule is None:
        report = search_one(args, setups[0], args.wind_speed, out)
        return 0 if report["best"]["feasible"] else 1
    return search_schedule(args, setups, out)


def search_schedule(args: argparse.Namespace, setups: list[search.Setup], out: Path) -> int:
    """One search per wind into ``out/w<W>``, then the schedule of the feasible bests."""
    t0 = time.perf_counter()
    reports = []
    for w, setup in zip(args.schedule, setups, strict=True):
        _say(f"wind speed {w:g} m/s ({len(reports) + 1} of {len(setups)})")
        reports.append(search_one(args, setup, w, out / f"w{w:g}"))
    wall = time.perf_counter() - t0
    ok = [r for r in reports if r["best"]["feasible"]]
    missing = [r["wind_speed"] for r in reports if not r["best"]["feasible"]]
    summary = {
        "wind_speeds": list(args.schedule),
        "without_feasible_settings": missing,
        "winds": reports,
        "wall_time_s": wall,
    }
    (out / "schedule.json").write_text(json.dumps(summary, indent=2, allow_nan=True) + "\n")
    if not ok:
        _say("no wind speed has a feasible setting: no schedule written")
        return 1
    sched = load_schedule(
        {
            "schedule": {
                "wind_speed": [r["wind_speed"] for r in ok],
                **{name: [r["best"]["settings"][path] for r in ok] for name, path in sch.SETTINGS},
            }
        },
        setups[0].base,
    )
    header = (
        f"settings schedule of scripts/optimize.sh --schedule: the best feasible settings per "
        f"wind speed W0 (turbulence {args.turbulence}, seeds 1..{args.seeds}, {args.cycles} "
        f"cycles per flight, {args.generations} generations of {args.popsize}); "
        f"{wall:.0f} s"
    )
    if missing:
        header += f"\nno feasible setting found at W0 = {', '.join(f'{w:g}' for w in missing)}"
    write_schedule(sched, out / "schedule.yaml", header)
    for r in reports:
        b = r["best"]
        _say(
            f"W0 {r['wind_speed']:g} m/s: start {r['start']['power']:.1f} W, best "
            f"{b['power']:.1f} W ({'feasible' if b['feasible'] else 'infeasible: left out'})"
        )
    _say(f"{out / 'schedule.yaml'}, {out / 'schedule.json'} ({wall:.0f} s)")
    return 1 if missing else 0


def search_one(args: argparse.Namespace, setup: search.Setup, wind: float, out: Path) -> dict:
    """The search of one wind speed into ``out`` (journal, best.json, best.params.yaml); its
    report (best.json's content)."""
    t0 = time.perf_counter()
    res = search.optimize(
        setup, out / "journal.jsonl", jobs=args.jobs, scheduler=args.scheduler, say=_say
    )
    wall = time.perf_counter() - t0
    held: list[obj.Evaluation] = []
    if args.held_out > 0:
        seeds = tuple(range(args.seeds + 1, args.seeds + 1 + args.held_out))
        held = search.held_out(
            setup, [res.start.x, res.best.x], seeds, jobs=args.jobs, scheduler=args.scheduler
        )
    report = {
        "wind_speed": wind,
        "turbulence": args.turbulence,
        "seeds": list(setup.seeds),
        "cycles": args.cycles,
        "generations": args.generations,
        "popsize": args.popsize,
        "start": _summary(res.start),
        "best": _summary(res.best),
        "improvement_w": search.improvement(res),
        "held_out": {
            "seeds": list(range(args.seeds + 1, args.seeds + 1 + args.held_out)),
            "start": _summary(held[0]) if held else None,
            "best": _summary(held[1]) if held else None,
        },
        "flown": res.flown,
        "from_journal": res.reused,
        "wall_time_s": wall,
    }
    (out / "best.json").write_text(json.dumps(report, indent=2, allow_nan=True) + "\n")
    best_params = var.apply(setup.base, res.best.x)
    (out / "best.params.yaml").write_text(scenario.params_yaml(best_params, "scripts/optimize.sh"))
    start, best = res.start, res.best
    _say(
        f"start {start.power:.1f} W ({'feasible' if start.feasible else start.why()}), "
        f"best {best.power:.1f} W ({'feasible' if best.feasible else best.why()}); "
        f"{res.flown} flights, {res.reused} from the journal, {wall:.0f} s"
    )
    if held:
        hs, hb = held
        _say(
            f"held-out seeds {report['held_out']['seeds']}: start {hs.power:.1f} W "
            f"({'feasible' if hs.feasible else hs.why()}), best {hb.power:.1f} W "
            f"({'feasible' if hb.feasible else hb.why()})"
        )
    for v, xi in zip(var.VARIABLES, best.x, strict=True):
        print(f"  {v.name:22s} {v.path:42s} {xi:9.4f}")
    _say(f"{out / 'best.json'}, {out / 'best.params.yaml'}, {out / 'journal.jsonl'}")
    return report


if __name__ == "__main__":
    sys.exit(main())
