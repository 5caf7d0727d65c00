"""Write the parameter file of one run: a base file (or the defaults) with overrides, validated.

    python -m kite_gu.apps.run_params [--base FILE] [--set key=value ...] [--fault SPEC ...]
        --out params.yaml [--process-faults FILE]

Values are parsed as YAML scalars (``--set wind.speed=6``, ``--set control.retraction.side=right``).
``--fault`` takes the fault syntax of docs/faults.md: sensor and actuator faults go to
``sim.faults``, wind faults to the wind events; process faults (``kill:``, ``stop:``) are
written one per line to ``--process-faults`` for the script that runs them. A bad key, type,
value or fault exits with code 2 and a message naming it; nothing is written then. The
``--set`` and ``--fault`` handling is :func:`kite_gu.scenario.build`'s (the scenario options of
``scripts/full_cycle.sh`` and ``scripts/run.sh``, which :mod:`kite_gu.graph.full_cycle`
parses); ``scripts/netns_split.sh`` writes its parameter file with this tool.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from kite_gu import scenario
from kite_gu.core.errors import ConfigError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="run_params", description=__doc__.split("\n")[0])
    ap.add_argument("--base", help="SystemParams YAML file (default: the defaults)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--fault", action="append", default=[], metavar="SPEC")
    ap.add_argument("--out", required=True)
    ap.add_argument("--process-faults", metavar="FILE", help="where to write kill/stop faults")
    args = ap.parse_args(argv)
    try:
        sc = scenario.build(args.base, sets=args.set, faults=args.fault, base_option="--base")
        params, procs = sc.params, sc.process_faults
        if procs and not args.process_faults:
            raise ConfigError(
                f"--fault {procs[0].text()}: process faults need a script to run them"
            )
    except ConfigError as exc:
        print(f"run_params: error: {exc}", file=sys.stderr)
        return 2
    if args.process_faults:
        Path(args.process_faults).write_text("".join(f.text() + "\n" for f in procs))
    Path(args.out).write_text(scenario.params_yaml(params, "kite_gu.apps.run_params"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
