#!/usr/bin/env python3
"""The node graph's speed, this tree against another revision, side by side in one run.

    python scripts/bench_graph.py [--base REV] [--rounds N] [--out DIR] [--this-extra "OPTIONS"]
        [-- FULL_CYCLE_OPTIONS]

Checks REV (default: HEAD~1) out into a git worktree under DIR (its own colcon build, this
tree's venv), then flies ``scripts/full_cycle.sh`` of both trees alternately, N rounds each
(default 3; one power cycle of the default scenario unless options are given), and prints per
run the real-time factor (sim seconds per wall second, sim_node's own figure from the bag's
last diagnostics; with ``--no-record`` the same figure from the launcher's summary, or where a
tree's launcher does not print it the launcher's own, from sim_node's start), the missed
deadlines, the messages recorded and whether the run found its bag complete (its
``metrics.json``), then the median of each side and their ratio.
Alternating, so a change of the machine's load hits both alike. Only a benchmark: it prints
ratios, it asserts nothing. With ``-- --realtime ...`` each run's control latency (p50 and p99
of samples out to command in) is printed too, with the medians. ``--this-extra`` adds options
to this tree's runs only: with ``--base HEAD`` the effect of one option alone, e.g.
``--this-extra "--rt-priority 20"``, or ``--this-extra=--compose`` (with ``=`` where the value
starts with ``--``). Each tree's runs start without this tree's workspace in the environment
(a sourced ``env.sh``), as its own script sets up its own. The worktree is removed at the end.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shlex
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def sh(*cmd: str, cwd: Path | None = None, env: dict | None = None) -> str:
    return subprocess.run(
        cmd, cwd=cwd, env=env, check=True, capture_output=True, text=True
    ).stdout.strip()


WORKSPACE_VARS = (
    "PYTHONPATH",
    "AMENT_PREFIX_PATH",
    "COLCON_PREFIX_PATH",
    "CMAKE_PREFIX_PATH",
    "VIRTUAL_ENV",
    "VIRTUAL_ENV_PROMPT",
)
"""what a sourced ``env.sh`` (the venv's activate, colcon's setup) puts in the environment"""


def tree_env() -> dict[str, str]:
    """The environment a tree's scripts start from: this shell's, without this tree's workspace
    and venv if ``env.sh`` was sourced (each tree's script sets up its own; an inherited
    ``PYTHONPATH`` would make the base tree's nodes import this tree's package), with this
    tree's venv named for both (``KITE_VENV``)."""
    env = {k: v for k, v in os.environ.items() if k not in WORKSPACE_VARS}
    ours = (str(REPO), str(REPO) + os.sep)
    path = env.get("PATH", "").split(os.pathsep)
    env["PATH"] = os.pathsep.join(
        d for d in path if d and d != ours[0] and not d.startswith(ours[1])
    )
    env["KITE_VENV"] = str(REPO / ".venv")
    return env


def fly(tree: Path, out: Path, options: list[str]) -> dict:
    env = tree_env()
    env.pop("ROS_DOMAIN_ID", None)  # each run picks its own
    proc = subprocess.run(
        ["bash", str(tree / "scripts" / "full_cycle.sh"), "--out", str(out), *options],
        env=env,
        capture_output=True,
        text=True,
    )
    m = json.loads((out / "metrics.json").read_text()) if (out / "metrics.json").exists() else {}
    from kite_gu import bag as kbag

    counts = kbag.topic_counts(out / "bag") if (out / "bag").exists() else {}
    lat = m.get("control_latency", {})
    rtf = float(m.get("sim_node", {}).get("real_time_factor", "nan"))
    if not m:  # --no-record: no bag, no metrics; the launcher's summary line has the factor,
        # sim_node's own where the tree's launcher prints it (since 2026-12-25), else its own
        said = proc.stdout + proc.stderr
        found = re.findall(r"sim_node's own figure from its first step: ([0-9.]+)x", said)
        found = found or re.findall(r"([0-9.]+)x real time, not recorded", said)
        rtf = float(found[-1]) if found else math.nan
    return {
        "latency": {
            t.removesuffix("_cmd"): (v.get("p50_ms", math.nan), v.get("p99_ms", math.nan))
            for t, v in sorted(lat.items())
        },
        "exit": proc.returncode,
        "rtf": rtf,
        "missed": m.get("missed_deadlines"),
        "messages": sum(counts.values()),
        # the run's own check of its bag (trees since 2026-12-24; None: not there)
        "complete": m.get("bag_completeness", {}).get("complete"),
    }


def _complete(r: dict) -> str:
    """`` (complete)`` or `` (NOT complete)``: the run's check of its bag, where it has one."""
    return "" if r["complete"] is None else " (complete)" if r["complete"] else " (NOT complete)"


def _latency(r: dict) -> str:
    """``, steering p50/p99 ... ms`` of a real-time run (the sim's measured control latency)."""
    return "".join(
        f", {t} p50/p99 {p50:.2f}/{p99:.2f} ms" for t, (p50, p99) in r["latency"].items()
    )


def main() -> int:
    argv = sys.argv[1:]
    extra: list[str] = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default="HEAD~1", help="the revision to compare with")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, help="where the runs go (default: a temporary dir)")
    ap.add_argument(
        "--this-extra",
        default="",
        metavar="OPTIONS",
        help="options added to this tree's runs only (one string, split as by a shell)",
    )
    args = ap.parse_args(argv)
    options = extra or ["--cycles", "1"]
    this_extra = shlex.split(args.this_extra)
    out = args.out or Path(tempfile.mkdtemp(prefix="bench_graph_"))
    out.mkdir(parents=True, exist_ok=True)
    rev = sh("git", "rev-parse", "--short", args.base, cwd=REPO)
    base = out / f"tree_{rev}"
    sh("git", "worktree", "add", "--detach", str(base), rev, cwd=REPO)
    try:
        subprocess.run(["bash", str(base / "scripts" / "setup.sh")], env=tree_env(), check=True)
        rows: dict[str, list[dict]] = {"base": [], "this": []}
        for k in range(args.rounds):
            for side, tree in (("base", base), ("this", REPO)):
                own = this_extra if side == "this" else []
                r = fly(tree, out / f"{side}_{k}", [*options, *own])
                rows[side].append(r)
                print(
                    f"round {k + 1} {side:4} ({rev if side == 'base' else 'this tree'}): "
                    f"{r['rtf']:.2f}x real time, exit {r['exit']}, missed deadlines "
                    f"{r['missed']}, {r['messages']} messages{_complete(r)}{_latency(r)}",
                    flush=True,
                )
        med = {s: statistics.median(r["rtf"] for r in rows[s]) for s in rows}
        print(
            f"median: base {med['base']:.2f}x, this tree {med['this']:.2f}x, "
            f"ratio {med['this'] / med['base']:.2f} (options: {' '.join(options)}"
            + (f"; this tree also {' '.join(this_extra)})" if this_extra else ")")
        )
        for topic in rows["this"][0]["latency"]:  # real time: the control latency's medians
            p = {
                s: [statistics.median(r["latency"][topic][i] for r in rows[s]) for i in (0, 1)]
                for s in rows
            }
            print(
                f"median {topic} latency p50 / p99: base {p['base'][0]:.2f} / "
                f"{p['base'][1]:.2f} ms, this tree {p['this'][0]:.2f} / {p['this'][1]:.2f} ms"
            )
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=REPO, check=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
