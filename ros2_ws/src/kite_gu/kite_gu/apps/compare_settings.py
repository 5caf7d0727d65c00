"""Fly an optimized settings schedule against the paper's settings and today's defaults.

    python -m kite_gu.apps.compare_settings --schedule FILE [--winds W,W,...] [--seeds S,S,...]
        [--turbulence I] [--cycles C] [--in-process] [--set KEY=VALUE] [--out DIR]
    (what scripts/compare_settings.sh runs)

Each setting (kite_gu.optimize.compare: ``optimized`` = the defaults with the schedule,
``paper``, ``defaults``) at every wind speed and seed, through the node graph (each flight a
full_cycle run with its bag) or ``--in-process``. Use seeds the optimization did not use
(it used 1..N). Leaves DIR/compare.md (mean power per wind and setting, the complete cycles),
DIR/compare.json (pooled and per flight, the time taken), DIR/power_per_wind.png, and per
flight DIR/<setting>_w<W>_s<S>/ (graph runs). Started again with the same DIR, the flights
in DIR/rows.jsonl are not flown again; a flight there flown with another plan (turbulence,
cycles, --set, graph or in-process, the schedule's content for ``optimized``) is refused.
SIGINT or SIGTERM stops a graph flight's nodes; the flights done stay in DIR/rows.jsonl.
Exit 0, 2 on a bad option or another plan's journal, 128+N on signal N.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from kite_gu import scenario
from kite_gu.core.errors import ConfigError
from kite_gu.graph import rundir
from kite_gu.graph.processes import Interrupted, interrupt_on_signals
from kite_gu.optimize import compare


def _say(text: str) -> None:
    print(f"[compare] {text}", file=sys.stderr, flush=True)


def _list(kind):
    def parse(text: str):
        try:
            xs = tuple(kind(x) for x in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a list X,X,..., got {text!r}") from None
        if not xs or list(xs) != sorted(set(xs)) or not all(x > 0 for x in xs):
            raise argparse.ArgumentTypeError(f"expected increasing values > 0, got {text!r}")
        return xs

    return parse


def _names(text: str) -> tuple[str, ...]:
    names = tuple(text.split(","))
    bad = [n for n in names if n not in compare.SETTINGS]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"{bad[0] if bad else text!r}: not one of {', '.join(compare.SETTINGS)}"
        )
    return tuple(n for n in compare.SETTINGS if n in names)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="compare_settings.sh",
        description=__doc__.split("\n")[0],
        epilog="\n".join(__doc__.split("\n")[5:]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--schedule", required=True, metavar="FILE", help="the optimized schedule")
    ap.add_argument("--winds", type=_list(float), default=(4.6, 5.0, 6.0), metavar="W,W,...")
    ap.add_argument("--seeds", type=_list(int), default=(5, 6), metavar="S,S,...")
    ap.add_argument("--turbulence", type=scenario.finite_float, default=0.1, metavar="I")
    ap.add_argument("--cycles", type=scenario.int_at_least(1), default=2, metavar="C")
    ap.add_argument(
        "--settings",
        type=_names,
        default=tuple(compare.SETTINGS),
        metavar="S,S,...",
        help=f"which of {','.join(compare.SETTINGS)} to fly (default: all)",
    )
    ap.add_argument("--in-process", action="store_true", help="fly the core, not the graph")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="sets")
    ap.add_argument("--out", type=Path, help="output directory (default: out/compare/DATE)")
    ap.add_argument("--default-out", default="out/compare", help=argparse.SUPPRESS)
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    plan = compare.Plan(
        Path(args.schedule).resolve(),
        args.winds,
        args.seeds,
        args.turbulence,
        args.cycles,
        settings=args.settings,
        sets=tuple(args.sets),
    )
    try:
        if args.turbulence < 0.0:
            raise ConfigError(f"--turbulence: expected >= 0, got {args.turbulence}")
        for s in plan.settings:  # every flight's scenario checked before the first flies
            for w in plan.winds:
                plan.scenario(s, w, plan.seeds[0])
    except ConfigError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    out = args.out if args.out is not None else rundir.output_dir(None, args.default_out, "")
    fly = compare.fly_in_process if args.in_process else compare.fly_graph
    try:
        with interrupt_on_signals():  # a graph flight's nodes stopped on SIGINT and SIGTERM
            compare.run(plan, out, fly, say=_say)
    except ConfigError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    except Interrupted as exc:
        _say(f"interrupted ({exc}); the flights done are in {out / 'rows.jsonl'}")
        return exc.exit_code
    print((out / "compare.md").read_text(), end="")
    print(f"{out / 'compare.md'}, {out / 'compare.json'}, {out / 'power_per_wind.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
