"""The options of ``scripts/full_cycle.sh``: parsed, validated, and the run's directory made.

    python -m kite_gu.apps.full_cycle_args [OPTIONS]          (what scripts/full_cycle.sh runs)

Takes the scenario options of :mod:`kite_gu.scenario` (the same as ``scripts/run.sh``, with the
same mapping to parameters) and the graph's own ones (``--realtime``, ``--compression``,
``--compose``, ``--max-sim-time``); refuses an existing ``DIR/bag``; creates ``DIR/logs``;
writes ``DIR/params.yaml`` (validated as a whole) and ``DIR/process_faults.txt`` (the
``kill:``/``stop:`` faults, one per line, for the monitor); then prints shell assignments
(``shlex.quote``) of what the script needs: ``out`` (absolute), ``cycles``, ``compression``,
``compose`` (0/1), ``max_sim_time`` (empty: none), ``retraction``, ``reel_in_speed``.

With ``--shell`` (the script's call) everything printed is shell code to ``eval``: ``--help``
becomes a ``printf`` of the help text and ``exit 0``. A bad option or value exits with code 2
and a message naming it; nothing is written then.
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
from pathlib import Path

from kite_gu import scenario
from kite_gu.core.errors import ConfigError
from kite_gu.core.params import SystemParams, load_params, replace_path, to_mapping

DESCRIPTION = """\
Fly full power cycles through the ROS 2 node graph, each node its own process, and record
everything to a bag. No launch system: the script starts, watches and stops the processes.
"""
EPILOG = """\
--fault injects a fault (repeatable; syntax and designed reactions in docs/faults.md), e.g.
dropout:line_angles@60+5, gust@60+5=0.5, stuck:steering@70+3, kill:controller_node@60.

Leaves DIR/bag/ (rosbag2, MCAP), DIR/metrics.json, DIR/params.yaml, DIR/process_faults.txt,
DIR/logs/*.log. Exit code 0 only if every cycle completed within the safety bounds, 1 if not,
2 on a bad option. Discovery is restricted to localhost and a fresh ROS_DOMAIN_ID is used, so
parallel runs never see each other. The scenario options and their parameters are those of
scripts/run.sh (kite_gu.scenario).
"""


def _positive_seconds(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text!r}") from None
    if not (v > 0.0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {text!r}")
    return v


class _ShellHelp(argparse.Action):
    """``--help`` under ``--shell``: the help text as a ``printf`` for the script to eval."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        text = parser.format_help()
        if getattr(namespace, "shell", False):
            print(f"printf '%s' {shlex.quote(text)}; exit 0")
        else:
            print(text, end="")
        parser.exit(0)


def parser() -> argparse.ArgumentParser:
    """The parser of every option of ``scripts/full_cycle.sh``."""
    ap = argparse.ArgumentParser(
        prog="full_cycle.sh",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        add_help=False,
        allow_abbrev=False,  # exact option names, as the script's own parser had
    )
    ap.add_argument("-h", "--help", action=_ShellHelp, help="show this help and exit")
    # the script's own: first on its command line, so --help sees it
    ap.add_argument("--shell", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--default-out", default="out/full_cycle", help=argparse.SUPPRESS)
    scenario.add_arguments(ap, out_help="output directory (default: out/full_cycle of the repo)")
    g = ap.add_argument_group("node graph")
    g.add_argument(
        "--realtime",
        action="store_true",
        help="sim_node in real time (sim.mode = realtime) instead of lockstep",
    )
    g.add_argument(
        "--compression",
        choices=("none", "zstd"),
        default="none",
        help="bag compression (default none)",
    )
    g.add_argument(
        "--compose",
        action="store_true",
        help="estimator, controller and reeling in one process (a component container)",
    )
    g.add_argument(
        "--max-sim-time",
        type=_positive_seconds,
        metavar="S",
        help="stop the run after S seconds of sim time",
    )
    return ap


def resolve(args: argparse.Namespace) -> tuple[scenario.Scenario, Path]:
    """The validated scenario (``--realtime`` applied) and the output directory (not made).

    Raises
    ------
    ConfigError
        a bad value or combination, naming the option
    """
    sc = scenario.from_args(args)
    params: SystemParams = sc.params
    if args.realtime:
        params = load_params(to_mapping(replace_path(params, "sim.mode", "realtime")))
    if params.control.supervisor.cycles < 1:
        raise ConfigError(
            "control.supervisor.cycles = 0 (fly on forever) cannot be run by full_cycle.sh, "
            "which ends when the cycles are done: give --cycles N (N >= 1)"
        )
    if args.compose and sc.process_faults:
        raise ConfigError(
            f"--compose: process faults ({sc.process_faults[0].text()}) need the nodes as "
            "separate processes"
        )
    out = Path(args.out or args.default_out)
    if (out / "bag").exists():
        raise ConfigError(f"--out: {out / 'bag'} exists; choose another --out or remove it")
    return scenario.Scenario(params, sc.process_faults), out


def write_run(sc: scenario.Scenario, out: Path) -> Path:
    """Make ``out/logs``; write ``out/params.yaml`` and ``out/process_faults.txt``. Returns
    ``out`` as an absolute path."""
    (out / "logs").mkdir(parents=True, exist_ok=True)
    out = out.resolve()
    (out / "process_faults.txt").write_text("".join(f.text() + "\n" for f in sc.process_faults))
    (out / "params.yaml").write_text(scenario.params_yaml(sc.params, "scripts/full_cycle.sh"))
    return out


def assignments(sc: scenario.Scenario, out: Path, args: argparse.Namespace) -> str:
    """The shell assignments the script evals (one per line, values ``shlex.quote``d)."""
    p = sc.params
    values = {
        "out": str(out),
        "cycles": str(p.control.supervisor.cycles),
        "compression": args.compression,
        "compose": "1" if args.compose else "0",
        "max_sim_time": "" if args.max_sim_time is None else repr(args.max_sim_time),
        "retraction": p.control.retraction.controller,
        "reel_in_speed": repr(scenario.requested_reel_in_speed(p)),
    }
    return "".join(f"{k}={shlex.quote(v)}\n" for k, v in values.items())


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    try:
        sc, out = resolve(args)
    except ConfigError as exc:
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    out = write_run(sc, out)
    sys.stdout.write(assignments(sc, out, args))
    return 0


if __name__ == "__main__":
    sys.exit(main())
