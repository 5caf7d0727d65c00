"""Write the parameter file of one run: a base file (or the defaults) with overrides, validated.

    python -m kite_gu.apps.run_params [--base FILE] [--set key=value ...] [--fault SPEC ...]
        --out params.yaml [--process-faults FILE]

Values are parsed as YAML scalars (``--set wind.speed=6``, ``--set control.retraction.side=right``).
``--fault`` takes the fault syntax of docs/faults.md: sensor and actuator faults go to
``sim.faults``, wind faults to the wind events; process faults (``kill:``, ``stop:``) are
written one per line to ``--process-faults`` for the script that runs them. A bad key, type,
value or fault exits with code 2 and a message naming it; nothing is written then.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml

from kite_gu.core.errors import ConfigError
from kite_gu.core.faults import with_faults
from kite_gu.core.params import load_params, replace_path, to_mapping


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="run_params", description=__doc__.split("\n")[0])
    ap.add_argument("--base", help="SystemParams YAML file (default: the defaults)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--fault", action="append", default=[], metavar="SPEC")
    ap.add_argument("--out", required=True)
    ap.add_argument("--process-faults", metavar="FILE", help="where to write kill/stop faults")
    args = ap.parse_args(argv)
    try:
        params = load_params(args.base)
        for item in args.set:
            key, sep, text = item.partition("=")
            if not sep or not key:
                raise ConfigError(f"--set {item!r}: expected KEY=VALUE")
            value = yaml.safe_load(text)
            params = replace_path(params, key, value)
        params, procs = with_faults(params, args.fault)
        params = load_params(to_mapping(params))  # cross-field checks on the whole
        if procs and not args.process_faults:
            raise ConfigError(
                f"--fault {procs[0].text()}: process faults need a script to run them"
            )
    except ConfigError as exc:
        print(f"run_params: error: {exc}", file=sys.stderr)
        return 2
    if args.process_faults:
        Path(args.process_faults).write_text("".join(f.text() + "\n" for f in procs))
    Path(args.out).write_text(
        "# Parameters of this run (kite_gu SystemParams), written by kite_gu.apps.run_params\n"
        + yaml.safe_dump(to_mapping(params), sort_keys=False, default_flow_style=None, width=100)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
