#!/usr/bin/env python3
"""Throughput of the plant alone: simulated seconds per wall-clock second.

Three ways to run the same plant (default parameters, RK4 step ``sim.step`` = 2 ms, control
step 10 ms, constant commands):

(a) ``Simulator.step`` (wind, sensors and Truth records included: what a closed loop uses);
(b) the raw numba kernel ``model.step`` called directly, once per 10 ms control step (b1) and
    once per 10 s of simulated time (b2, no Python in the loop at all);
(c) ``model.step_batch`` for N scenarios at once, with one numba thread and with all threads.

The kite starts at theta 0.6, phi 0, r 50 m in 8 m/s wind with delta_ref = 0 and a constant
motor torque that holds the line against the initial force. It may still crash eventually: a
crashed run (or batch row) is reset to its start and the count of resets is printed. What is
measured is the throughput, not the flight.

Usage: source env.sh && scripts/bench_plant.py [--duration 20] [--batch-sizes 1 64 1024]
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np

from kite_gu.core import model as m
from kite_gu.core.errors import SimulationEnded
from kite_gu.core.params import InitialState, SystemParams, replace_path
from kite_gu.core.simulator import Commands, Simulator, state_from_initial

CONTROL_DT = 0.01


def make_params() -> tuple[SystemParams, InitialState]:
    params = replace_path(SystemParams(), "wind.speed", 8.0)
    return params, InitialState(theta=0.6, phi=0.0, r=50.0)


def holding_torque(params: SystemParams, init: InitialState) -> float:
    """Motor torque equal to r_d times the line force at the start (holds the line)."""
    sim = Simulator(params)
    sim.reset(init)
    return params.main_drum.radius * sim.aux["line_force"]


def bench_simulator(params, init, torque, duration):
    sim = Simulator(params)
    sim.reset(init)
    cmd = Commands(0.0, torque)
    steps = round(duration / CONTROL_DT)
    resets = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        try:
            sim.step(cmd, CONTROL_DT)
        except SimulationEnded:
            resets += 1
            sim.reset(init)
    wall = time.perf_counter() - t0
    return steps * CONTROL_DT, wall, resets


def _kernel_args(params):
    p, ta, tcl, tcd = m.pack(params)
    sim = params.sim
    n_sub = max(1, math.ceil(CONTROL_DT / sim.step - 1e-9))
    h = CONTROL_DT / n_sub
    w = Simulator(params).wind.vector.copy()  # no turbulence by default: constant
    return p, ta, tcl, tcd, h, n_sub, sim.min_tether_length, sim.max_elevation, w


def bench_kernel(params, init, torque, duration, chunk_seconds):
    """model.step called directly; each call covers ``chunk_seconds`` of simulated time."""
    p, ta, tcl, tcd, h, _, min_r, max_th, w = _kernel_args(params)
    subs_per_call = round(chunk_seconds / h)
    calls = max(1, round(duration / chunk_seconds))
    x0 = state_from_initial(init)
    x = x0.copy()
    aux = np.zeros(m.N_AUX)
    resets = 0
    t0 = time.perf_counter()
    for _ in range(calls):
        code = m.step(x, 0.0, torque, w, p, ta, tcl, tcd, h, subs_per_call, min_r, max_th, aux)
        if code != m.OK:
            resets += 1
            x[:] = x0
    wall = time.perf_counter() - t0
    return calls * subs_per_call * h, wall, resets


def bench_batch(params, init, torque, duration, n, threads):
    p, ta, tcl, tcd, h, n_sub, min_r, max_th, w = _kernel_args(params)
    numba.set_num_threads(threads)
    x0 = np.tile(state_from_initial(init), (n, 1))
    x0[:, m.PH] = np.linspace(-0.2, 0.2, n)  # not all the same scenario
    xs = x0.copy()
    ws = np.tile(w, (n, 1))
    auxs = np.zeros((n, m.N_AUX))
    status = np.zeros(n, dtype=np.int64)
    d_ref = np.zeros(n)
    t_cmd = np.full(n, torque)
    steps = max(1, round(duration / CONTROL_DT))
    resets = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        m.step_batch(xs, d_ref, t_cmd, ws, p, ta, tcl, tcd, h, n_sub, min_r, max_th, auxs, status)
        bad = status != m.OK
        if bad.any():
            resets += int(bad.sum())
            xs[bad] = x0[bad]
            status[bad] = m.OK
    wall = time.perf_counter() - t0
    return steps * CONTROL_DT, wall, resets


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--duration", type=float, default=20.0, help="sim seconds per run [s]")
    ap.add_argument("--batch-sizes", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument(
        "--batch-work",
        type=float,
        default=2000.0,
        help="scenario-seconds simulated per batch measurement (duration = work / N, "
        "at most --duration) [s]",
    )
    ap.add_argument("--repeat", type=int, default=3, help="best of this many measurements")
    args = ap.parse_args()

    params, init = make_params()
    torque = holding_torque(params, init)
    all_threads = numba.config.NUMBA_NUM_THREADS

    # Warm-up: compile (or load from the numba cache) every kernel before timing.
    bench_simulator(params, init, torque, 0.1)
    bench_kernel(params, init, torque, 0.1, CONTROL_DT)
    for threads in sorted({1, all_threads}):
        bench_batch(params, init, torque, 0.02, 2, threads)

    def best(fn, *a):
        runs = [fn(*a) for _ in range(args.repeat)]
        return min(runs, key=lambda r: r[1] / r[0])

    rows = []  # (label, N, threads, scenario-sim-seconds, wall, resets)
    sim_s, wall, res = best(bench_simulator, params, init, torque, args.duration)
    rows.append(("(a) Simulator.step", 1, 1, sim_s, wall, res))
    sim_s, wall, res = best(bench_kernel, params, init, torque, args.duration, CONTROL_DT)
    rows.append(("(b1) model.step per 10 ms", 1, 1, sim_s, wall, res))
    sim_s, wall, res = best(bench_kernel, params, init, torque, max(args.duration, 10.0), 10.0)
    rows.append(("(b2) model.step per 10 s", 1, 1, sim_s, wall, res))
    for threads in sorted({1, all_threads}):
        for n in args.batch_sizes:
            duration = min(args.duration, max(CONTROL_DT, args.batch_work / n))
            sim_s, wall, res = best(bench_batch, params, init, torque, duration, n, threads)
            rows.append(("(c) model.step_batch", n, threads, n * sim_s, wall, res))
    numba.set_num_threads(all_threads)

    single = rows[0][3] / rows[0][4]
    kernel = rows[1][3] / rows[1][4]
    print(
        f"plant throughput: sim.step {params.sim.step * 1e3:g} ms RK4, control dt "
        f"{CONTROL_DT * 1e3:g} ms, wind 8 m/s, constant torque {torque:.1f} N m; "
        f"numba {numba.__version__}, {all_threads} threads available"
    )
    head = (
        f"{'mode':<27}{'N':>6}{'thr':>5}{'sim-s/wall-s':>14}{'x real time':>13}"
        f"{'gain vs (a)':>13}{'gain vs (b1)':>14}{'resets':>8}"
    )
    print(head)
    print("-" * len(head))
    for label, n, threads, sim_s, wall, res in rows:
        rate = sim_s / wall  # scenario-seconds simulated per wall second, all N together
        print(
            f"{label:<27}{n:>6}{threads:>5}{rate:>14.1f}{rate / n:>12.1f}x"
            f"{rate / single:>13.2f}{rate / kernel:>14.2f}{res:>8}"
        )
    print(
        "sim-s/wall-s: simulated seconds of all N scenarios together per wall second; "
        "x real time: how much faster than real time each scenario runs (sim-s/wall-s / N);\n"
        "gain: throughput per scenario-second over one Simulator.step run (a) or one raw "
        "model.step run called every 10 ms (b1); resets: crashed runs restarted."
    )


if __name__ == "__main__":
    main()
