"""Replay regression: the ground-unit sensor topics of a recorded run into a live estimator_node
and controller_node (no simulator), their outputs compared with the recorded ones, stamp by
stamp.

    python -m kite_gu.graph.replay BAG [--params FILE] [--rate R] [--out DIR] [--tol T]
                                                         (what scripts/replay.sh runs)

BAG is a bag written by scripts/full_cycle.sh (its params.yaml beside it is used unless
--params is given). The replay runs in lockstep with the controller's answers
(``/gu/steering_cmd``), as the simulator ran the recorded graph. Exit 0 when every recorded
/gu/steering_cmd and /estimator/estimate is reproduced within T (default 1e-9); 1 when they
differ; 2 on bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from kite_gu.apps import replay_check
from kite_gu.core.errors import ConfigError
from kite_gu.graph import rundir, topology
from kite_gu.graph.observe import NotConnected, Observer
from kite_gu.graph.processes import Graph, Interrupted, interrupt_on_signals, isolated_env, join
from kite_gu.ros import interface as itf

RECORDED = (itf.ESTIMATE, itf.STEERING_CMD, itf.CONTROLLER_STATE, itf.PHASE, itf.CLOCK)
REPLAYED = (itf.LINE_ANGLES, itf.DRUMS, itf.WIND)


def _say(text: str) -> None:
    print(f"replay: {text}", file=sys.stderr, flush=True)


def _rate(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v >= 0.0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="replay.sh",
        description=__doc__.split("\n\n")[0].replace("\n", " "),
        epilog="Exit 0: reproduced within --tol; 1: outputs differ; 2: bad input.",
    )
    ap.add_argument("bag", type=Path, help="bag directory (or .mcap) of a recorded run")
    ap.add_argument("--params", type=Path, help="parameter file (default: BAG/../params.yaml)")
    ap.add_argument("--rate", type=_rate, default=1.0, help="playback rate (0: unpaced)")
    ap.add_argument(
        "--out", type=Path, help="output directory (default: a new out/replay/YYYY_MM_DD-HH_MM_SS)"
    )
    ap.add_argument("--tol", type=float, default=1e-9, help="largest difference allowed")
    ap.add_argument("--default-out", default="out/replay", help=argparse.SUPPRESS)
    return ap


def run(bag: Path, params: Path, out: Path, rate: float, env: dict | None = None) -> int:
    """Replay ``bag`` into the live nodes, recording to ``out/replayed``; replay_node's exit
    code (0: every sample went out), or 2 when the graph does not come up."""
    config = f"config:={params}"
    topics = "[" + ", ".join(f'"{t}"' for t in RECORDED) + "]"
    env = isolated_env(env=env)
    join(env)
    with Graph(out / "logs", env=env, say=_say) as g:
        rec = ["-p", f"output:={out / 'replayed'}", "-p", f"topics:={topics}"]
        g.start_node("recorder_node", rec)
        for n in ("estimator_node", "controller_node"):
            g.start_node(n, ["-p", config, *topology.LOCKSTEP_ARGS[n]])
        try:
            with Observer("replay_observer") as obs:
                obs.wait_connected(
                    ["recorder_node", "estimator_node", "controller_node"],
                    30.0,
                    subscribes={"recorder_node": RECORDED},
                )
        except NotConnected as exc:
            _say(f"the graph did not come up: {exc}")
            return 2
        sources = "[" + ", ".join(f'"{t}"' for t in REPLAYED) + "]"
        g.start_node(
            "replay_node",
            [
                "-p",
                f"bag:={bag}",
                "-p",
                f"rate:={rate!r}",
                "-p",
                "wait_for_subscribers:=20.0",
                "-p",
                f"lockstep:={itf.STEERING_CMD}",
                "-p",
                f"topics:={sources}",
            ],
        )
        rc = g.wait("replay_node")
        g.stop(last=["recorder_node"])
    if rc != 0:
        _say(f"replay_node failed (exit {rc}), see {out / 'logs' / 'replay_node.log'}")
    return rc


def main(argv: list[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    bag = args.bag
    if not bag.exists():
        ap.error(f"no such bag '{bag}'")
    bag = bag.resolve()
    params = args.params or bag.parent / "params.yaml"
    if not params.is_file():
        ap.error(
            f"--params: no such file '{params}'"
            if args.params
            else "no params.yaml beside the bag; pass --params"
        )
    try:
        out = rundir.output_dir(args.out, args.default_out, "replayed")
    except ConfigError as exc:
        ap.error(str(exc))
    (out / "logs").mkdir(parents=True, exist_ok=True)
    out = out.resolve()
    try:
        with interrupt_on_signals():
            rc = run(bag, params.resolve(), out, args.rate)
    except Interrupted as exc:
        return exc.exit_code
    if rc != 0:
        return 2
    return replay_check.main([str(bag), str(out / "replayed"), "--tol", repr(args.tol)])


if __name__ == "__main__":
    sys.exit(main())
