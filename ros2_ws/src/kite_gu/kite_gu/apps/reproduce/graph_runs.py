"""Through the node graph (:func:`kite_gu.graph.full_cycle.run`, what ``scripts/full_cycle.sh``
runs), each run analysed from its bag, and the scenario's claims computed again from those runs
(ids ``graph.*``)."""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from kite_gu.core import control as ctl
from kite_gu.core.metrics import cycle_metrics

from .claims_scenario import scenario_claims
from .paper import CONTROLLERS
from .plan import Plan

GRAPH_CYCLES = 1
GRAPH_FIGURES = ("path.png", "angles.png", "gamma.png", "force_model.png")


def run_graph(out: Path, controller: str, expected_s: float, bar) -> dict:
    """Fly :data:`GRAPH_CYCLES` cycle(s) with ``controller`` through the node graph
    (:func:`kite_gu.graph.full_cycle.run`) into ``out/graph_<controller>/`` (replaced if it
    exists), then analyse the bag (:mod:`kite_gu.analysis`) into its ``analysis/``.

    ``bar`` (:class:`~kite_gu.analysis.progress.Progress` in sim seconds) follows the monitor's
    sim time; ``expected_s`` is the sim time the run is expected to take. Returns
    ``exit_code``, ``wall_s``, ``dir``, ``log``, and after a successful analysis ``cycles``,
    ``series`` (for :func:`scenario_claims`), ``metrics`` (``full_cycle``'s metrics.json),
    ``report``, ``analysis_dir``, ``figures``, ``unavailable``; else ``error``.
    """
    from kite_gu.analysis import report as areport
    from kite_gu.analysis.series import load_run
    from kite_gu.graph import full_cycle

    d = out / f"graph_{controller}"
    if d.exists():
        shutil.rmtree(d)
    log_path = d / "full_cycle.log"
    argv = ["--cycles", str(GRAPH_CYCLES), "--out", str(d)]
    argv += ["--retraction", controller.replace("_", "-")]
    sc, d = full_cycle.resolve(full_cycle.parser().parse_args(argv))
    d = full_cycle.write_run(sc, d)
    start_cost = bar.done_cost
    t0 = time.perf_counter()
    with log_path.open("w") as log:

        def say(text: str) -> None:
            log.write(text + "\n")
            log.flush()

        def progress(p) -> None:
            bar.set(start_cost + min(p.sim_t, expected_s), f"{controller}: t = {p.sim_t:.0f} s sim")

        code = full_cycle.run(sc, d, full_cycle.Options(), on_progress=progress, say=say).code
    bar.set(start_cost + expected_s, f"{controller}: full_cycle exit {code}")
    res: dict = {
        "exit_code": code,
        "wall_s": time.perf_counter() - t0,
        "dir": str(d.relative_to(out.resolve())),
        "log": str(log_path.relative_to(out)),
        "cycles": [],
    }
    bag = d / "bag"
    if not bag.exists():
        res["error"] = f"full_cycle exit {code} left no bag (see {res['log']})"
        return res
    try:
        run = load_run(bag)
    except Exception as exc:  # noqa: BLE001 - reported in the report, not fatal
        res["error"] = f"the bag cannot be analysed: {exc}"
        return res
    adir = d / "analysis"
    areport.analyse_to(adir, run)
    mfile = d / "metrics.json"
    res.update(graph_result(run))
    res.update(
        metrics=json.loads(mfile.read_text()) if mfile.is_file() else {},
        report=str((adir / "report.md").relative_to(out)),
        analysis_dir=str(adir.relative_to(out)),
        figures=[f for f in GRAPH_FIGURES if (adir / f).is_file()],
        unavailable=run.unavailable,
    )
    return res


def graph_result(run) -> dict:
    """What :func:`scenario_claims` needs of a run (``cycles``, ``series``, ``ended``,
    ``t_end``, ``side``), from a bag's :class:`~kite_gu.analysis.series.Run`, and ``run``.

    The graph records on after ``done`` until its nodes are stopped: the series is cut after
    its first ``done`` sample, where the in-process loop stops, and the cycles are computed
    again on it (:func:`~kite_gu.core.metrics.cycle_metrics`), so both are measured alike.
    """
    s = run.series
    done = np.flatnonzero(s["phase"] == ctl.DONE)
    k = int(done[0]) + 1 if done.size else s["t"].size
    s = {name: v[:k] for name, v in s.items()}
    cycles = cycle_metrics(
        *(s[n] for n in ("t", "phase", "theta", "phi", "r", "force", "power", "theta_ref")),
        s["phi_w"],
        reel_in_speed=s.get("reel_in_speed"),
        reel_speed=s.get("reel_speed"),
    )
    return {
        "cycles": cycles,
        # what scenario_claims reads (phases as codes, as the in-process series has them)
        "series": {
            "t": s["t"],
            "phase": s["phase_code"],
            "phi": s["phi"],
            "phi_w": s["phi_w"],
            "force": s["force"],
            "r_dot": s["r_dot"],
        },
        "ended": "cycles" if done.size else "incomplete",
        "t_end": float(s["t"][-1]) if s["t"].size else 0.0,
        "side": {"left": 1.0, "right": -1.0}.get(run.params.control.retraction.side, math.nan),
        "run": run,
    }


def graph_claims(graph: dict, vmax: dict | None = None) -> list[dict]:
    """The scenario's claims (:func:`scenario_claims`) computed from the graph runs, with ids
    ``graph.*`` instead of ``scenario.*``; ``vmax`` (the in-process ``("vmax", W)`` results)
    names the wing's maximum reel-in speed in the timing claim's reason. The paper's
    velocity-angle law is not flown through the graph: the comparison is between the
    controllers as flown."""
    results = {("scenario", c): g for c, g in graph.items()}
    results.update(vmax or {})
    plan = Plan(GRAPH_CYCLES, (), (), (), GRAPH_CYCLES)
    out = []
    for c in scenario_claims(results, plan):
        c = dict(c)
        c["id"] = "graph." + c["id"].split(".", 1)[1]
        c["statement"] += " [through the node graph]"
        out.append(c)
    return out


def fly_graph(out: Path, results: dict, log: Callable[[str], None]) -> dict:
    """Both controllers through the node graph, one after the other (each run is five
    processes; running them beside each other or beside the sweeps would only slow the
    lockstep down), and their comparison (``out/graph_compare/compare.md``)."""
    from kite_gu.analysis import report as areport
    from kite_gu.analysis.progress import Progress

    expected = {}
    for c in CONTROLLERS:
        cyc = results[("scenario", c)]["cycles"]
        expected[c] = cyc[0].end + 5.0 if cyc else 200.0
    log(f"node graph: {GRAPH_CYCLES} cycle per controller (kite_gu.graph.full_cycle)")
    bar = Progress(sum(expected.values()), len(CONTROLLERS), prefix="[reproduce] graph ")
    graph = {}
    for c in CONTROLLERS:
        graph[c] = run_graph(out, c, expected[c], bar)
        bar.done += 1
        if "error" in graph[c]:
            log(f"graph run {c}: {graph[c]['error']}")
    bar.close()
    ok = [g for g in graph.values() if "run" in g]
    if len(ok) == 2:
        base = out / "graph_compare"
        base.mkdir(exist_ok=True)
        dirs = [os.path.relpath(out / g["analysis_dir"], base) for g in ok]
        areport.write_compare(base, [g["run"] for g in ok], dirs)
    return graph
