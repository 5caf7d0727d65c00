#!/usr/bin/env python3
"""Closed-loop speed in-process: sim seconds per wall second (a benchmark, not a test).

Single run: simulator + estimator + supervisor + reeling + recording at 100 Hz on one core,
each retraction controller, the elevation design (equilibrium solves) done once beforehand and
reported separately. Batch: the same run in ``--jobs`` processes at once (scenario-seconds per
wall second over all of them). Each also per second of process CPU time, which varies less with
other load on the machine than wall time. Also a per-component split of one control period.

    python scripts/bench_closed_loop.py [--duration 300] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor

from kite_gu.core import control as ctl
from kite_gu.core import runner
from kite_gu.core.estimator import Estimator
from kite_gu.core.params import SystemParams, replace_path
from kite_gu.core.reeling import Reeling
from kite_gu.core.simulator import Commands, Simulator


def _one(args: tuple[str, float, int]) -> tuple[float, float, float]:
    """Sim seconds, wall seconds and process CPU seconds of one run."""
    controller, duration, seed = args
    p = replace_path(SystemParams(), "control.retraction.controller", controller)
    p = replace_path(p, "control.supervisor.cycles", 0)  # fly for the whole duration
    design = ctl.design_elevation(p)
    t0, c0 = time.perf_counter(), time.process_time()
    res = runner.run(p, duration=duration, seed=seed, design=design)
    return res.t_end, time.perf_counter() - t0, time.process_time() - c0


def components(n: int = 5000) -> dict[str, float]:
    """Mean wall time [us] of each part of a control period, in traction flight."""
    p = SystemParams()
    sim, est, reel = Simulator(p), Estimator(p.estimator), Reeling(p)
    sup = ctl.Supervisor(p)
    cmd = Commands(0.0, 20.0)
    acc = {"simulator": 0.0, "estimator": 0.0, "supervisor": 0.0, "reeling": 0.0}
    for _ in range(n):
        t0 = time.perf_counter()
        tr, meas = sim.step(cmd, 0.01)
        t1 = time.perf_counter()
        e = est.update(tr.t, meas, True)
        t2 = time.perf_counter()
        out = sup.update(tr.t, e)
        t3 = time.perf_counter()
        ro = reel.update(tr.t, out.phase, tr.reel_speed, tr.line_force)
        t4 = time.perf_counter()
        cmd = Commands(out.delta_ref, ro.torque)
        acc["simulator"] += t1 - t0
        acc["estimator"] += t2 - t1
        acc["supervisor"] += t3 - t2
        acc["reeling"] += t4 - t3
    return {k: v / n * 1e6 for k, v in acc.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=300.0, help="sim seconds per run")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="batch processes")
    args = ap.parse_args()
    _one(("elevation", 5.0, 0))  # warm-up (numba compile caches, imports)
    t0 = time.perf_counter()
    ctl.design_elevation(SystemParams())
    print(f"elevation design (5 equilibrium solves): {time.perf_counter() - t0:.3f} s")
    print(
        f"{'case':<28}{'runs':>5}{'sim s':>9}{'wall s':>9}{'x real time':>13}"
        f"{'CPU s':>9}{'x per CPU s':>13}"
    )
    for controller in ("elevation", "velocity_angle"):
        sim_s, wall, cpu = _one((controller, args.duration, 0))
        print(
            f"{'single ' + controller:<28}{1:>5}{sim_s:>9.0f}{wall:>9.2f}{sim_s / wall:>13.0f}"
            f"{cpu:>9.2f}{sim_s / cpu:>13.0f}"
        )
    jobs = [
        ("elevation" if i % 2 == 0 else "velocity_angle", args.duration, i)
        for i in range(2 * args.jobs)
    ]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(_one, jobs))
    wall = time.perf_counter() - t0
    sim_s = sum(r[0] for r in results)
    cpu = sum(r[2] for r in results)
    print(
        f"{f'batch, {args.jobs} processes':<28}{len(jobs):>5}{sim_s:>9.0f}{wall:>9.2f}"
        f"{sim_s / wall:>13.0f}{cpu:>9.2f}{sim_s / cpu:>13.0f}"
    )
    parts = components()
    total = sum(parts.values())
    print(
        "one control period (traction), us: "
        + ", ".join(f"{k} {v:.1f}" for k, v in parts.items())
        + f"; total {total:.1f} "
        f"({0.01 / (total * 1e-6):.0f}x real time without recording)"
    )


if __name__ == "__main__":
    main()
