"""Soak run: many power cycles in lockstep with turbulence through the node graph, sampling the
memory (RSS) of every node process, then checking that the bag is complete.

    python -m kite_gu.graph.soak [--cycles N] [--turbulence I] [--seed S] [--out DIR]
        [-- FULL_CYCLE_OPTIONS...]                        (what scripts/soak.sh runs)

Defaults: 20 cycles of the paper's scenario, turbulence 0.1, seed 1. Leaves DIR/ as
full_cycle does plus DIR/memory.csv (wall time [s], node, RSS [kB]) and DIR/soak.json (memory
growth per node, missed deadlines, bag completeness: :mod:`kite_gu.apps.soak_report`), and
prints the summary. Exit 0 when every cycle completed, no deadline was missed, the bag holds
every message the nodes say they sent and no node's memory grew by more than 10 % between the
first and the last quarter of the run.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from kite_gu.apps import soak_report
from kite_gu.core.errors import ConfigError
from kite_gu.graph import full_cycle, rundir
from kite_gu.graph.processes import Graph, Interrupted, interrupt_on_signals

SAMPLE_EVERY_S = 5.0


def rss_kb(pid: int) -> int | None:
    """Resident memory of a process [kB] (``VmRSS`` of /proc), None if it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


class MemorySampler:
    """Appends ``wall_s,node,rss_kb`` rows for every running process every ``every`` s."""

    def __init__(self, path: Path, every: float = SAMPLE_EVERY_S):
        self.path = path
        self.every = every
        self.t0 = time.monotonic()
        self.next = self.t0
        path.write_text("wall_s,node,rss_kb\n")

    def __call__(self, g: Graph) -> None:
        now = time.monotonic()
        if now < self.next:
            return
        self.next = now + self.every
        rows = []
        for name, pid in g.pids().items():
            kb = rss_kb(pid)
            if kb is not None:
                rows.append(f"{round(now - self.t0, 1)},{name},{kb}\n")
        with open(self.path, "a") as fh:
            fh.writelines(rows)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra: list[str] = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    ap = argparse.ArgumentParser(prog="soak.sh", description=__doc__.split("\n\n")[0])
    ap.add_argument("--cycles", type=int, default=20, help="power cycles (default 20)")
    ap.add_argument("--turbulence", type=float, default=0.1, help="intensity (default 0.1)")
    ap.add_argument("--seed", type=int, default=1, help="seed (default 1)")
    ap.add_argument(
        "--out", type=Path, help="output directory (default: a new out/soak/YYYY_MM_DD-HH_MM_SS)"
    )
    ap.add_argument("--default-out", default="out/soak", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    try:
        out = rundir.output_dir(args.out, args.default_out, "bag")
    except ConfigError as exc:
        print(f"soak.sh: error: {exc}", file=sys.stderr)
        return 2
    fc = full_cycle.parser()
    fargs = fc.parse_args(
        [
            "--cycles",
            str(args.cycles),
            "--turbulence",
            repr(args.turbulence),
            "--seed",
            str(args.seed),
            "--out",
            str(out),
            *extra,
        ]
    )
    try:
        if fargs.no_record:
            raise ConfigError("--no-record: the soak checks the bag; it flies recorded")
        sc, out = full_cycle.resolve(fargs)
    except ConfigError as exc:
        print(f"soak.sh: error: {exc}", file=sys.stderr)
        return 2
    out = full_cycle.write_run(sc, out)
    opts = full_cycle.Options.from_args(fargs)
    sampler = MemorySampler(out / "memory.csv")
    try:
        with interrupt_on_signals():
            res = full_cycle.run(sc, out, opts, on_tick=sampler)
    except Interrupted as exc:
        return exc.exit_code
    return soak_report.main(
        [str(out), "--cycles", str(args.cycles), "--full-cycle-exit", str(res.code)]
    )


if __name__ == "__main__":
    sys.exit(main())
