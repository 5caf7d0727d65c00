"""Find the controller settings that maximize the mean cycle power at one wind speed.

    python -m kite_gu.apps.optimize --wind-speed W [--out DIR] [--turbulence I] [--seeds N]
        [--cycles C] [--generations G] [--popsize P] [--jobs J | --scheduler ADDR] ...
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
from kite_gu.core.errors import ConfigError
from kite_gu.graph import rundir
from kite_gu.optimize import objective as obj
from kite_gu.optimize import search
from kite_gu.optimize import variables as var


def _say(text: str) -> None:
    print(f"[optimize] {text}", file=sys.stderr, flush=True)


_positive_int = scenario.int_at_least(1)
_float = scenario.finite_float


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="optimize.sh",
        description=__doc__.split("\n")[0],
        epilog="\n".join(__doc__.split("\n")[5:]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--wind-speed",
        type=_float,
        required=True,
        metavar="W",
        help="mean wind speed W0 [m/s] at the 5 m anemometer (the simulated world's)",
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


def setup_of(args: argparse.Namespace) -> search.Setup:
    """The search the options describe (``ConfigError`` naming a bad one)."""
    if args.turbulence < 0.0:
        raise ConfigError(f"--turbulence: expected >= 0, got {args.turbulence}")
    base = scenario.build(
        args.params,
        args.set,
        wind_speed=args.wind_speed,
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


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    if args.held_out < 0:
        ap.error(f"--held-out: expected an integer >= 0, got {args.held_out}")
    try:
        setup = setup_of(args)
        if args.out is not None and args.out.exists() and not (args.out / "journal.jsonl").exists():
            if any(args.out.iterdir()):
                raise ConfigError(f"--out: {args.out} exists and holds no journal of a search")
        out = args.out if args.out is not None else rundir.output_dir(None, args.default_out, "")
        t0 = time.perf_counter()
        res = search.optimize(
            setup, out / "journal.jsonl", jobs=args.jobs, scheduler=args.scheduler, say=_say
        )
    except ConfigError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    held: list[obj.Evaluation] = []
    if args.held_out > 0:
        seeds = tuple(range(args.seeds + 1, args.seeds + 1 + args.held_out))
        held = search.held_out(
            setup, [res.start.x, res.best.x], seeds, jobs=args.jobs, scheduler=args.scheduler
        )
    report = {
        "wind_speed": args.wind_speed,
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
    return 0 if best.feasible else 1


if __name__ == "__main__":
    sys.exit(main())
