"""Open-loop flight with constant steering at the side of the wind window.

The most complete thing the stack can fly before the closed loop exists: the equilibrium
solver finds the steering that holds the wing static at the border of the wind window at a
given elevation, then the simulator flies that constant steering with the line held by the
drum's speed control, starting slightly off the equilibrium. The summary sets the solver's
prediction (position, steering, force, eigenvalues of the linearized angular dynamics) beside
what the simulation did: whether the wing stayed, and the growth rate of its departure.

Run as ``ros2 run kite_gu open_loop`` (or ``scripts/run.sh``); ``--help`` lists the options.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass

import numpy as np

from kite_gu.core.equilibrium import Equilibrium, NoEquilibrium, steering_for_elevation
from kite_gu.core.errors import ConfigError, SimulationEnded
from kite_gu.core.params import InitialState, SystemParams, load_params, replace_path
from kite_gu.core.reeling import SpeedControl
from kite_gu.core.simulator import Commands, Simulator


@dataclass(frozen=True)
class OpenLoopResult:
    """What an open-loop flight did."""

    equilibrium: Equilibrium
    duration: float
    ended: str | None
    departed: bool
    max_deviation: float
    growth_rate: float | None
    times: np.ndarray
    deviations: np.ndarray


def fly(
    params: SystemParams,
    theta: float,
    r: float,
    side: str = "left",
    perturbation: float = 1e-3,
    duration: float = 60.0,
    dt: float = 0.01,
    departure: float = 0.2,
) -> OpenLoopResult:
    """Fly the constant steering that holds ``theta`` at the border, from ``theta +
    perturbation``; stop after ``duration`` [s] or once the angular deviation from the
    equilibrium exceeds ``departure`` [rad]."""
    eq = steering_for_elevation(params, theta, r, 0.0, side=side)
    sim = Simulator(params)
    sim.reset(
        InitialState(
            theta=eq.theta + perturbation, phi=eq.phi, r=r, delta=eq.delta / params.actuator.k_delta
        )
    )
    drum = SpeedControl(params.main_drum.radius, gain=2000.0)
    tr = sim.truth
    times, devs = [0.0], [abs(perturbation)]
    ended = None
    departed = False
    n = int(round(duration / dt))
    try:
        for _ in range(n):
            cmd = Commands(eq.delta, drum.torque(tr.reel_speed, 0.0, tr.line_force))
            tr, _meas = sim.step(cmd, dt)
            dev = math.hypot(tr.theta - eq.theta, math.cos(eq.theta) * (tr.phi - eq.phi))
            times.append(tr.t)
            devs.append(dev)
            if dev > departure:
                departed = True
                break
    except SimulationEnded as exc:
        ended = exc.reason
        departed = True
    t_arr, d_arr = np.array(times), np.array(devs)
    return OpenLoopResult(
        eq,
        float(t_arr[-1]),
        ended,
        departed,
        float(d_arr.max()),
        growth_rate(t_arr, d_arr, perturbation, departure),
        t_arr,
        d_arr,
    )


def growth_rate(t: np.ndarray, dev: np.ndarray, start: float, stop: float) -> float | None:
    """Exponential growth rate [1/s] of the deviation over its linear regime (from 10x the
    initial perturbation to a quarter of the departure threshold), by a log-linear fit."""
    sel = (dev > 10.0 * start) & (dev < 0.25 * stop)
    if sel.sum() < 20:
        return None
    slope, _ = np.polyfit(t[sel], np.log(dev[sel]), 1)
    return float(slope)


def summary(res: OpenLoopResult) -> str:
    eq = res.equilibrium
    unstable = max(ev.real for ev in eq.eigenvalues)
    lines = [
        "Open-loop flight with constant steering at the border of the wind window",
        f"  wind {eq.wind_speed:.1f} m/s, line {eq.r:.0f} m held by the drum",
        "  equilibrium (solver):",
        f"    theta {eq.theta:.3f} rad, phi - phi_W {eq.phi:.3f} rad "
        f"({math.degrees(eq.phi):.1f} deg), steering delta {eq.delta:+.3f} m",
        f"    line force {eq.line_force:.0f} N, alpha {math.degrees(eq.alpha):.1f} deg, "
        f"E_eq {eq.e_eq:.2f}, apparent wind {eq.apparent_wind:.2f} m/s",
        "    eigenvalues of the angular dynamics: "
        + ", ".join(f"{ev.real:+.3f}{ev.imag:+.3f}j" for ev in eq.eigenvalues),
        f"    open-loop {'stable' if eq.stable else 'UNSTABLE'}"
        + ("" if eq.stable else f": e-folding time {1.0 / unstable:.1f} s"),
        "  simulation:",
        f"    flown {res.duration:.1f} s, largest deviation {res.max_deviation:.3f} rad"
        + (f", ended: {res.ended}" if res.ended else ""),
    ]
    if res.growth_rate is not None:
        lines.append(
            f"    measured growth rate {res.growth_rate:+.3f} 1/s (predicted {unstable:+.3f} 1/s)"
        )
    verdict = (
        "the wing left the border: constant steering does not hold it here"
        if res.departed
        else "the wing stayed at the border"
    )
    lines.append(f"    result: {verdict}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="open_loop", description=__doc__.split("\n\n")[0])
    ap.add_argument("--params", help="parameter YAML file (defaults: the paper's values)")
    ap.add_argument("--theta", type=float, default=0.8, help="elevation to hold [rad]")
    ap.add_argument("--r", type=float, default=100.0, help="line length [m]")
    ap.add_argument("--wind-speed", type=float, help="wind speed [m/s] (default: params)")
    ap.add_argument("--side", choices=("left", "right"), default="left")
    ap.add_argument("--duration", type=float, default=60.0, help="longest flight [s]")
    ap.add_argument("--perturbation", type=float, default=1e-3, help="initial offset [rad]")
    args = ap.parse_args(argv)
    try:
        params = load_params(args.params)
        if args.wind_speed is not None:
            params = replace_path(params, "wind.speed", args.wind_speed)
        res = fly(params, args.theta, args.r, args.side, args.perturbation, args.duration)
    except (ConfigError, ValueError, NoEquilibrium) as exc:
        print(f"open_loop: {exc}", file=sys.stderr)
        return 2
    print(summary(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
