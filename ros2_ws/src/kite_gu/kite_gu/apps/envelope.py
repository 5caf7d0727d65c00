"""The operating envelope, measured: power cycles flown in-process over a grid of winds,
directions, retraction sides, turbulence and reel-in speeds with both retraction controllers;
each cell judged against the targets and, where it fails, given a physical reason in numbers.

Grid (each axis can be restricted, e.g. ``--wind-speeds 3,5``):

- ``W0`` {3, 3.5, 4, 4.6, 5, 6, 8, 10} m/s at the 5 m anemometer (``--wind-speed``),
- both retraction controllers (``--retraction``),
- ``phi_W`` {-0.5, 0, +0.5} rad (``--wind-direction``: the launch starts downwind),
- both sides, left and right (``--side``),
- turbulence {0, 0.1} (``--turbulence``),
- requested reel-in {1.5, 2.5, 3.5} m/s (``--reel-in-speed``; the supervisor may fly slower),

all with shear (``--shear 0.14``: the 1/7 power law over open land, ``W0`` at the anemometer) and
a direction error between the anemometer and the wing: ``--veer`` is chosen so that the wind at
``--veer-height`` (110 m, about where the retraction flies) is ``--direction-error`` (0.3 rad)
off the anemometer's, ``veer = s 0.3 / (110 m - wind.reference_height)``. The sign ``s``
alternates like a chessboard over the grid: ``s = +1`` when the sum of the cell's indices along
``W0``, ``phi_W``, side, turbulence and reel-in is even, else ``-1`` (both controllers fly the
same ``s``). So every side and every direction meets both signs (with the full grid 24 cells of
each per controller), and so does every ``W0``. Each cell flies ``--cycles`` (2) cycles from a
seed that is a hash of the cell's axes (the same for both controllers), with the parameters of
:func:`kite_gu.scenario.build` (the options of ``scripts/run.sh``; ``--params``/``--set`` as
there), through :func:`kite_gu.core.runner.run`.

Targets (cycle 1; the minimum elevation also over cycle 2's traction, the relaunch from the
border, which must fly to its end): the cycle completes, net energy > 0, mean retraction force
at most 0.5 of the traction's (``force_ratio``), minimum elevation >= 0.25 rad, mean
``|theta - theta_ref|`` in retraction <= 0.06 rad (elevation controller) or 0.10 rad (velocity
angle). Also reported: ``retraction_cost_share``, mean power, the reel-in speed flown and
scheduled. A failing target gets a reason computed from the run's series and the nominal
reel-in table (:func:`kite_gu.core.reel_limit.reel_in_table`); the true wind at the wing
(series ``wind_speed``) enters the report only, never the controllers.

Outputs in ``--out``: ``envelope.csv`` (one row per cell), ``heat_<metric>.png`` (rows ``W0``,
a panel per controller and reel-in speed, columns ``phi_W`` x side x turbulence; failing cells
crossed), ``envelope.md`` and ``envelope.json`` (with the sweep's wall time). Progress and the
time left go to stderr.

    python -m kite_gu.apps.envelope --out DIR [--quick] [--jobs N] [--wind-speeds 3,5] ...

Exit code 0 when every cell ran (whether or not it passes: the results are the product), 1 when
a cell could not be run, 2 on a bad option.
"""

from __future__ import annotations

import argparse
import csv
import functools
import itertools
import json
import math
import os
import sys
import time
import traceback
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from kite_gu import scenario
from kite_gu.analysis.report import json_safe
from kite_gu.core import control as ctl
from kite_gu.core.errors import ConfigError
from kite_gu.core.metrics import CycleMetrics
from kite_gu.core.params import SystemParams

# ----------------------------------------------------------------------------------- grid
CONTROLLERS = ("elevation", "velocity_angle")
WIND_SPEEDS = (3.0, 3.5, 4.0, 4.6, 5.0, 6.0, 8.0, 10.0)
DIRECTIONS = (-0.5, 0.0, 0.5)
SIDES = ("left", "right")
TURBULENCES = (0.0, 0.1)
REEL_IN_SPEEDS = (1.5, 2.5, 3.5)
SHEAR = 0.14  # 1/7 power law, open land
DIRECTION_ERROR = 0.3  # [rad] anemometer vs the wind at VEER_HEIGHT
VEER_HEIGHT = 110.0  # [m] typical height of the retraction
CYCLES = 2

#: the ``--quick`` cells (``W0``, ``phi_W``, side, turbulence, reel-in, veer sign), each flown
#: with both controllers
QUICK = (
    (3.0, 0.5, "left", 0.0, 2.5, 1),
    (5.0, -0.5, "right", 0.1, 2.5, -1),
    (8.0, 0.0, "left", 0.0, 3.5, -1),
)

# -------------------------------------------------------------------------------- targets
MIN_ELEVATION = 0.25  # [rad], cycle 1 and the relaunch
FORCE_RATIO_MAX = 0.5
TRACKING_MAX = {"elevation": 0.06, "velocity_angle": 0.10}  # [rad]
TARGETS = ("complete", "net_energy", "force_ratio", "min_elevation", "tracking")
TARGET_TEXT = {
    "complete": "cycle 1 completes and the relaunch (cycle 2's traction) flies to its end",
    "net_energy": "net energy of cycle 1 > 0",
    "force_ratio": f"mean retraction force <= {FORCE_RATIO_MAX} of the traction's",
    "min_elevation": f"minimum elevation >= {MIN_ELEVATION} rad (cycle 1 and the relaunch)",
    "tracking": "mean |theta - theta_ref| in retraction <= "
    + ", ".join(f"{v} rad ({k})" for k, v in TRACKING_MAX.items()),
}
#: share of the traction above which the drum's power (or torque) limit counts as capping it
CAP_SHARE = 0.1
CAP_LEVEL = 0.97

AXES = ("controller", "wind_speed", "wind_direction", "side", "turbulence", "reel_in_speed")


@dataclass(frozen=True)
class Cell:
    """One point of the grid (SI units, radians); ``veer_sign`` is ``+1`` or ``-1``."""

    controller: str
    wind_speed: float
    wind_direction: float
    side: str
    turbulence: float
    reel_in_speed: float
    veer_sign: int

    @property
    def seed(self) -> int:
        """Deterministic seed of the cell, the same for both controllers."""
        key = (
            f"{self.wind_speed:g}|{self.wind_direction:g}|{self.side}|{self.turbulence:g}|"
            f"{self.reel_in_speed:g}|{self.veer_sign:+d}"
        )
        return zlib.crc32(key.encode()) % 2**31

    def label(self) -> str:
        return (
            f"{self.controller} W0={self.wind_speed:g} phi_W={self.wind_direction:+g} "
            f"{self.side} I={self.turbulence:g} v_in={self.reel_in_speed:g} "
            f"veer{'+' if self.veer_sign > 0 else '-'}"
        )


@dataclass(frozen=True)
class Setup:
    """What every cell shares: the shear, the direction error, the cycles, the base."""

    shear: float = SHEAR
    direction_error: float = DIRECTION_ERROR
    veer_height: float = VEER_HEIGHT
    cycles: int = CYCLES
    params: str | None = None
    sets: tuple[str, ...] = ()
    duration: float | None = None


def make_cells(
    controllers: Sequence[str] = CONTROLLERS,
    wind_speeds: Sequence[float] = WIND_SPEEDS,
    directions: Sequence[float] = DIRECTIONS,
    sides: Sequence[str] = SIDES,
    turbulences: Sequence[float] = TURBULENCES,
    reel_in_speeds: Sequence[float] = REEL_IN_SPEEDS,
) -> list[Cell]:
    """Every cell of the grid, with the chessboard veer sign (module docstring)."""
    cells = []
    for c in controllers:
        for (iw, w), (id_, d), (is_, s), (it, ti), (ir, v) in itertools.product(
            enumerate(wind_speeds),
            enumerate(directions),
            enumerate(sides),
            enumerate(turbulences),
            enumerate(reel_in_speeds),
        ):
            sign = 1 if (iw + id_ + is_ + it + ir) % 2 == 0 else -1
            cells.append(Cell(c, float(w), float(d), s, float(ti), float(v), sign))
    return cells


def quick_cells(controllers: Sequence[str] = CONTROLLERS) -> list[Cell]:
    """The ``--quick`` subset: :data:`QUICK` with each controller."""
    return [Cell(c, *q) for c in controllers for q in QUICK]


def veer(cell: Cell, setup: Setup, reference_height: float) -> float:
    """``wind.veer`` [rad/m] of ``cell``: ``direction_error`` off at ``veer_height``."""
    span = setup.veer_height - reference_height
    if not span > 0.0:
        raise ConfigError(
            f"--veer-height {setup.veer_height:g} m must be above wind.reference_height "
            f"{reference_height:g} m (where W0 and phi_W are given)"
        )
    return cell.veer_sign * setup.direction_error / span


def cell_scenario(cell: Cell, setup: Setup) -> scenario.Scenario:
    """The validated parameters of ``cell`` (:func:`kite_gu.scenario.build`)."""
    # the reference height of W0 and phi_W, where the veer starts (a --set may move it)
    base = scenario.build(setup.params, sets=setup.sets)
    return scenario.build(
        setup.params,
        sets=setup.sets,
        retraction=cell.controller,
        cycles=setup.cycles,
        wind_speed=cell.wind_speed,
        wind_direction=cell.wind_direction,
        reel_in_speed=cell.reel_in_speed,
        turbulence=cell.turbulence,
        seed=cell.seed,
        side=cell.side,
        shear=setup.shear,
        veer=veer(cell, setup, base.params.wind.reference_height),
    )


def cell_duration(params: SystemParams) -> float:
    """Time limit [s] of a cell: generous for its cycles even at the slowest reel-in."""
    c = params.control
    slowest = min(-c.reeling.retraction_speed, max(c.reeling.min_reel_in_speed, 0.25))
    span = c.supervisor.max_length - c.supervisor.min_length
    return 300.0 + max(c.supervisor.cycles, 1) * (250.0 + span / slowest)


def cell_cost(cell: Cell, setup: Setup) -> float:
    """Expected sim time [s] of a cell, for the estimate of the time left only."""
    return setup.cycles * (150.0 + 100.0 / cell.reel_in_speed)


# ------------------------------------------------------------------------- judging a cell
class ReelInLimit(Protocol):
    def max_reel_in(self, wind_speed: float, r: float) -> float: ...


@dataclass(frozen=True)
class Limits:
    """What the judge needs of the parameters (SI units, radians)."""

    controller: str
    theta_ref: float
    requested_reel_in: float
    slowest_reel_in: float
    """the schedule never reels in slower than this (control.reeling.min_reel_in_speed)"""
    power_max: float
    torque_max: float
    max_length: float
    wind_direction: float

    @classmethod
    def of(cls, params: SystemParams) -> Limits:
        c = params.control
        req = -c.reeling.retraction_speed
        return cls(
            controller=c.retraction.controller,
            theta_ref=c.theta_ref,
            requested_reel_in=req,
            slowest_reel_in=min(req, c.reeling.min_reel_in_speed),
            power_max=params.main_drum.power_max,
            torque_max=c.reeling.torque_max,
            max_length=c.supervisor.max_length,
            wind_direction=params.wind.direction,
        )


def _nanmean(v: np.ndarray) -> float:
    v = v[np.isfinite(v)]
    return float(np.mean(v)) if v.size else math.nan


def _phase_names(series: dict) -> np.ndarray:
    codes = np.asarray(series["phase"]).astype(int)
    return np.asarray(ctl.PHASES)[codes]


def _fmt(v: float, f: str = "{:.2f}") -> str:
    return "nan" if not math.isfinite(v) else f.format(v)


def evaluate(
    series: dict[str, np.ndarray],
    cycles: list[CycleMetrics],
    limits: Limits,
    table: ReelInLimit,
    ended: str,
) -> dict[str, Any]:
    """The targets of one run and, for each that fails, a physical reason in numbers.

    Parameters
    ----------
    series : dict
        the runner's series (:data:`kite_gu.core.runner.SERIES`; ``phase`` as codes)
    cycles : list of CycleMetrics
        its per-cycle metrics
    limits : Limits
        the run's parameters the judge needs
    table : object with ``max_reel_in(wind_speed, r)``
        the nominal reel-in table (:func:`kite_gu.core.reel_limit.reel_in_table`)
    ended : str
        how the run ended (:attr:`kite_gu.core.runner.RunResult.ended`)

    Returns
    -------
    dict
        the metrics (cycle 1, relaunch), ``pass_<target>`` for each of :data:`TARGETS`,
        ``pass`` (all), ``reasons`` (target -> text) and ``reason`` (all of them)
    """
    t = np.asarray(series["t"], dtype=float)
    n = t.size
    ph = _phase_names(series) if n else np.zeros(0, dtype=str)
    theta = np.asarray(series["theta"], dtype=float)
    c1 = cycles[0] if cycles else None
    c2 = cycles[1] if len(cycles) > 1 else None
    i1 = int(np.searchsorted(t, c2.start)) if c2 is not None else n
    idx1 = np.arange(0, i1)
    re1 = idx1[ph[:i1] == ctl.RETRACTION]
    tr1 = idx1[ph[:i1] == ctl.TRACTION]
    # the relaunch: cycle 2's traction (with any safe interruption) until the phase moves on
    relaunch = np.zeros(0, dtype=int)
    relaunch_flown = False
    if c2 is not None:
        j = np.arange(i1, n)
        later = j[~np.isin(ph[i1:], (ctl.TRACTION, ctl.SAFE))]
        relaunch_flown = later.size > 0
        relaunch = j[: (later[0] - i1) if later.size else j.size]
    relaunch_min = float(np.min(theta[relaunch])) if relaunch.size else math.nan

    # where the wing flew: the true wind at the wing (for the report), the direction error
    where = re1 if re1.size else idx1[ph[:i1] == ctl.TRANSITION]
    if not where.size:
        where = idx1[t[idx1] >= (t[i1 - 1] - 20.0)] if i1 else idx1
    wing_wind = _nanmean(np.asarray(series["wind_speed"], dtype=float)[where])
    dphi = np.asarray(series["phi_w"], dtype=float)[re1] - limits.wind_direction
    dir_err = _nanmean(np.remainder(dphi + math.pi, 2 * math.pi) - math.pi)
    vmax = table.max_reel_in(wing_wind, limits.max_length) if math.isfinite(wing_wind) else math.nan
    power = np.asarray(series["power"], dtype=float)
    torque = np.asarray(series["motor_torque"], dtype=float)
    p_cap = float(np.mean(np.abs(power[tr1]) >= CAP_LEVEL * limits.power_max)) if tr1.size else 0.0
    t_cap = float(np.mean(torque[tr1] >= CAP_LEVEL * limits.torque_max)) if tr1.size else 0.0

    def get(name: str) -> float:
        return float(getattr(c1, name)) if c1 is not None else math.nan

    m: dict[str, Any] = {
        "complete": bool(c1 is not None and c1.complete and relaunch_flown),
        "net_energy": get("net_energy"),
        "force_ratio": get("force_ratio"),
        "min_elevation": get("min_elevation"),
        "relaunch_min_elevation": relaunch_min,
        "tracking_error": get("retraction_tracking_error"),
        "retraction_cost_share": get("retraction_cost_share"),
        "mean_power": get("mean_power"),
        "traction_energy": get("traction_energy"),
        "retraction_cost": get("retraction_cost"),
        "traction_mean_force": get("traction_mean_force"),
        "retraction_mean_force": get("retraction_mean_force"),
        "retraction_peak_force": get("retraction_peak_force"),
        "reel_in_speed_requested": limits.requested_reel_in,
        "reel_in_speed_set": get("reel_in_speed_set"),
        "reel_in_speed_mean": get("reel_in_speed_mean"),
        "wing_wind_retraction": wing_wind,
        "direction_error_retraction": dir_err,
        "max_feasible_reel_in": vmax,
        "power_capped_share": p_cap,
        "torque_capped_share": t_cap,
        "ended": ended,
        "t_end": float(t[-1]) if n else 0.0,
    }
    both_min = (
        min(m["min_elevation"], relaunch_min) if math.isfinite(relaunch_min) else m["min_elevation"]
    )
    m["min_elevation_all"] = both_min
    limit = TRACKING_MAX[limits.controller]
    passed = {
        "complete": m["complete"],
        "net_energy": m["net_energy"] > 0.0,
        "force_ratio": m["force_ratio"] <= FORCE_RATIO_MAX,
        "min_elevation": both_min >= MIN_ELEVATION and math.isfinite(relaunch_min),
        "tracking": m["tracking_error"] <= limit,
    }

    # --- reasons ------------------------------------------------------------------------
    def at_end() -> str:
        if not n:
            return f"the run ended ({ended}) before its first sample"
        k = len([c for c in cycles if c.start <= t[-1]])
        how = "time limit reached" if ended == "duration" else f"the run ended ({ended})"
        return f"{how} at t = {t[-1]:.1f} s in phase {ph[-1]} of cycle {max(k, 1)}"

    feas = ""
    if math.isfinite(vmax) and vmax < limits.slowest_reel_in:
        feas = (
            f"no static position at theta_ref = {limits.theta_ref:.2f} rad for the wing's wind "
            f"of {wing_wind:.1f} m/s even at the slowest reel-in (max feasible {vmax:.2f} m/s "
            f"< {limits.slowest_reel_in:.2f} m/s, kite_gu.core.reel_limit.reel_in_table)"
        )
    elif math.isfinite(vmax) and limits.requested_reel_in > vmax:
        feas = (
            f"requested reel-in {limits.requested_reel_in:.2f} m/s above the max feasible "
            f"{vmax:.2f} m/s for the wing's wind of {wing_wind:.1f} m/s "
            f"(scheduled {_fmt(m['reel_in_speed_set'])}, flown {_fmt(m['reel_in_speed_mean'])} "
            "m/s)"
        )
    cap = ""
    f_tr, f_re = m["traction_mean_force"], m["retraction_mean_force"]
    if p_cap > CAP_SHARE:
        cap = (
            f"traction force capped by the drum's {limits.power_max / 1e3:.0f} kW limit (at it "
            f"for {100 * p_cap:.0f} % of the traction): mean traction force {_fmt(f_tr, '{:.0f}')}"
            f" N vs retraction {_fmt(f_re, '{:.0f}')} N"
        )
    elif t_cap > CAP_SHARE:
        cap = (
            f"traction torque at its {limits.torque_max:.0f} N m bound for {100 * t_cap:.0f} % "
            f"of the traction: mean traction force {_fmt(f_tr, '{:.0f}')} N vs retraction "
            f"{_fmt(f_re, '{:.0f}')} N"
        )
    context = (
        f"wing wind {_fmt(wing_wind, '{:.1f}')} m/s, reel-in flown "
        f"{_fmt(m['reel_in_speed_mean'])} m/s of max feasible {_fmt(vmax)} m/s"
    )
    no_retraction = c1 is None or not re1.size
    reasons: dict[str, str] = {}
    if not passed["complete"]:
        if c1 is None or not c1.complete:
            text = f"cycle 1 did not complete: {at_end()}"
        else:
            text = f"the relaunch (cycle 2's traction) did not fly to its end: {at_end()}"
        if n and ph[-1] in (ctl.TRANSITION, ctl.RETRACTION):
            w_end = float(np.asarray(series["wind_speed"], dtype=float)[-1])
            v_end = -float(np.asarray(series["reel_speed"], dtype=float)[-1])
            text += f" (wing wind {w_end:.1f} m/s, reel-in {v_end:.2f} m/s there)"
        reasons["complete"] = text + (f"; {feas}" if feas and no_retraction else "")
    if not passed["net_energy"]:
        if no_retraction:
            reasons["net_energy"] = "no retraction in cycle 1"
        else:
            text = (
                f"net energy {m['net_energy'] / 1e3:.1f} kJ: traction out "
                f"{m['traction_energy'] / 1e3:.1f} kJ in {c1.traction_duration:.0f} s, retraction "
                f"cost {m['retraction_cost'] / 1e3:.1f} kJ over {c1.transition_duration:.0f} s of "
                f"transition and {c1.retraction_duration:.0f} s of retraction (mean retraction "
                f"force {f_re:.0f} N of the traction's {f_tr:.0f} N; {context})"
            )
            extra = [x for x in (cap, feas) if x]
            reasons["net_energy"] = "; ".join([text, *extra])
    if not passed["force_ratio"]:
        if no_retraction:
            reasons["force_ratio"] = "no retraction in cycle 1"
        elif cap:
            reasons["force_ratio"] = cap
        else:
            text = (
                f"mean retraction force {f_re:.0f} N is {m['force_ratio']:.2f} of the traction's "
                f"{f_tr:.0f} N (peak {m['retraction_peak_force']:.0f} N; {context})"
            )
            reasons["force_ratio"] = text + (f"; {feas}" if feas else "")
    if not passed["min_elevation"]:
        pool = np.concatenate([idx1, relaunch]).astype(int)
        if pool.size:
            k = int(pool[np.argmin(theta[pool])])
            cyc = 2 if k >= i1 else 1
            w = float(np.asarray(series["wind_speed"], dtype=float)[k])
            text = (
                f"min elevation {theta[k]:.2f} rad at t = {t[k]:.1f} s in phase {ph[k]} "
                f"(cycle {cyc}; wing wind {w:.1f} m/s there)"
            )
        else:
            text = "no samples"
        if not math.isfinite(relaunch_min):
            text += "; no relaunch flown"
        reasons["min_elevation"] = text
    if not passed["tracking"]:
        if no_retraction:
            reasons["tracking"] = "no retraction in cycle 1"
        else:
            err = np.abs(np.asarray(series["theta_ref"], dtype=float)[re1] - theta[re1])
            k = int(re1[np.argmax(err)])
            text = (
                f"mean |theta - theta_ref| {m['tracking_error']:.3f} rad > {limit} rad in "
                f"retraction (worst {float(np.max(err)):.2f} rad at t = {t[k]:.1f} s; {context})"
            )
            reasons["tracking"] = text + (f"; {feas}" if feas else "")
    for k in TARGETS:
        m[f"pass_{k}"] = bool(passed[k])
    m["pass"] = all(passed.values())
    m["reasons"] = reasons
    m["reason"] = " | ".join(f"{k}: {reasons[k]}" for k in TARGETS if k in reasons)
    return m


def fly_cell(cell: Cell, setup: Setup) -> dict[str, Any]:
    """Fly one cell (in a worker process) and judge it; exceptions come back as ``error``."""
    from kite_gu.core import runner
    from kite_gu.core.ground_view import ground_view
    from kite_gu.core.reel_limit import reel_in_table

    t0 = time.perf_counter()
    row: dict[str, Any] = {**asdict(cell), "seed": cell.seed}
    try:
        sc = cell_scenario(cell, setup)
        params = sc.params
        row["veer"] = params.wind.veer
        try:
            res = runner.run(params, duration=setup.duration or cell_duration(params))
        except ConfigError as exc:  # the design refused the point
            row.update(_refused(cell, str(exc)))
        else:
            table = reel_in_table(ground_view(params))
            row.update(evaluate(res.series, res.cycles, Limits.of(params), table, res.ended))
    except Exception:  # reported by the parent, which then exits non-zero
        row["error"] = traceback.format_exc()
    row["wall_s"] = time.perf_counter() - t0
    return row


def _refused(cell: Cell, why: str) -> dict[str, Any]:
    out: dict[str, Any] = {k: math.nan for k in _METRIC_COLUMNS}
    out.update({f"pass_{k}": False for k in TARGETS})
    out.update(ended="refused", complete=False, t_end=0.0)
    out["pass"] = False
    out["reasons"] = {k: f"refused at start: {why}" for k in TARGETS}
    out["reason"] = f"refused at start: {why}"
    return out


# --------------------------------------------------------------------------------- running
def run_cells(
    cells: list[Cell],
    setup: Setup,
    jobs: int,
    log: Callable[[str], None] | None = None,
    scheduler: str | None = None,
) -> list[dict]:
    """Fly ``cells`` on ``jobs`` processes (in this one if 1) with a progress bar and the time
    left on stderr; rows in the order of ``cells``."""
    from kite_gu.analysis.progress import Progress, run_parallel

    costs = [cell_cost(c, setup) for c in cells]
    bar = Progress(sum(costs) or 1.0, len(cells), prefix="[envelope] ")
    rows: dict[int, dict] = {}

    def done(i: int, row: dict) -> None:
        rows[i] = row
        status = "ERROR" if "error" in row else ("pass" if row.get("pass") else "fail")
        bar.advance(costs[i], f"{cells[i].label()}: {status}, {row['wall_s']:.1f} s")
        if "error" in row and log:
            log(f"{cells[i].label()}: {row['error']}")

    order = sorted(range(len(cells)), key=lambda i: -costs[i])  # longest first
    run_parallel(
        functools.partial(fly_cell, setup=setup),
        [cells[i] for i in order],
        jobs,
        lambda k, row: done(order[k], row),
        bar,
        scheduler=scheduler,
    )
    return [rows[i] for i in range(len(cells))]


# --------------------------------------------------------------------------------- outputs
_METRIC_COLUMNS = (
    "net_energy",
    "force_ratio",
    "min_elevation",
    "relaunch_min_elevation",
    "min_elevation_all",
    "tracking_error",
    "retraction_cost_share",
    "mean_power",
    "traction_energy",
    "retraction_cost",
    "traction_mean_force",
    "retraction_mean_force",
    "retraction_peak_force",
    "reel_in_speed_requested",
    "reel_in_speed_set",
    "reel_in_speed_mean",
    "wing_wind_retraction",
    "direction_error_retraction",
    "max_feasible_reel_in",
    "power_capped_share",
    "torque_capped_share",
    "t_end",
)
CSV_COLUMNS = (
    *AXES,
    "veer_sign",
    "veer",
    "seed",
    "complete",
    *_METRIC_COLUMNS,
    "ended",
    *(f"pass_{k}" for k in TARGETS),
    "pass",
    "reason",
    "wall_s",
)
#: heat maps: metric column, title, unit, scale, format, target it is judged by
HEAT_MAPS = (
    ("targets_passed", "targets passed", f"of {len(TARGETS)}", 1.0, "{:.0f}", "pass"),
    ("net_energy", "net energy, cycle 1", "kJ", 1e-3, "{:.0f}", "pass_net_energy"),
    ("force_ratio", "mean retraction / traction force", "-", 1.0, "{:.2f}", "pass_force_ratio"),
    ("min_elevation_all", "min elevation (cycle 1, relaunch)", "rad", 1.0, "{:.2f}",
     "pass_min_elevation"),
    ("tracking_error", "mean |theta - theta_ref| in retraction", "rad", 1.0, "{:.3f}",
     "pass_tracking"),
    ("retraction_cost_share", "retraction cost / traction energy", "-", 1.0, "{:.2f}", None),
    ("mean_power", "mean power, cycle 1", "W", 1.0, "{:.0f}", None),
    ("reel_in_speed_mean", "reel-in speed flown", "m/s", 1.0, "{:.1f}", None),
)  # fmt: skip


def _cell_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def write_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([_cell_text(r.get(c, "")) for c in CSV_COLUMNS])


def _values(rows: list[dict], key: str) -> list:
    seen: list = []
    for r in rows:
        if r[key] not in seen:
            seen.append(r[key])
    return sorted(seen) if key != "side" else [s for s in ("left", "right", "nearest") if s in seen]


def heat_maps(out: Path, rows: list[dict]) -> list[str]:
    """One PNG per metric of :data:`HEAT_MAPS`: a panel per controller (rows of panels) and
    reel-in speed (columns of panels); in each, rows ``W0``, columns ``phi_W`` x side x
    turbulence; the value written in each cell, cells failing the metric's target crossed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctrls = [c for c in CONTROLLERS if any(r["controller"] == c for r in rows)]
    winds = _values(rows, "wind_speed")
    reels = _values(rows, "reel_in_speed")
    index = {tuple(r[a] for a in AXES): r for r in rows}
    # the columns that hold a cell (a restricted or --quick grid leaves others empty)
    cols = [
        col
        for col in itertools.product(
            _values(rows, "wind_direction"), _values(rows, "side"), _values(rows, "turbulence")
        )
        if any((r["wind_direction"], r["side"], r["turbulence"]) == col for r in rows)
    ]
    files = []
    for key, title, unit, scale, fmt, target in HEAT_MAPS:
        fig, axes = plt.subplots(
            len(ctrls),
            len(reels),
            figsize=(1.2 + 0.62 * len(cols) * len(reels), 1.0 + 0.42 * len(winds) * len(ctrls)),
            squeeze=False,
            constrained_layout=True,
        )
        grids = []
        for ci, c in enumerate(ctrls):
            for vi, v in enumerate(reels):
                z = np.full((len(winds), len(cols)), np.nan)
                bad = np.zeros_like(z, dtype=bool)
                for wi, w in enumerate(winds):
                    for k, (d, s, ti) in enumerate(cols):
                        r = index.get((c, w, d, s, ti, v))
                        if r is None or "error" in r:
                            continue
                        val = r.get(key, math.nan)
                        z[wi, k] = float(val) * scale if val is not None else math.nan
                        bad[wi, k] = target is not None and not r.get(target, False)
                grids.append((ci, vi, z, bad))
        finite = np.concatenate([g[2][np.isfinite(g[2])] for g in grids] or [np.zeros(0)])
        # the colours span the 2nd to 98th percentile, so one outlier does not flatten the rest
        lo, hi = (
            (float(np.percentile(finite, 2)), float(np.percentile(finite, 98)))
            if finite.size
            else (0.0, 1.0)
        )
        if key == "targets_passed":
            lo, hi = 0.0, float(len(TARGETS))
        if hi <= lo:
            hi = lo + 1.0
        im = None
        for ci, vi, z, bad in grids:
            ax = axes[ci][vi]
            im = ax.imshow(
                np.ma.masked_invalid(z), cmap="viridis", vmin=lo, vmax=hi, aspect="auto",
                origin="lower",
            )  # fmt: skip
            for (wi, k), val in np.ndenumerate(z):
                if math.isfinite(val):
                    frac = min(max((val - lo) / (hi - lo), 0.0), 1.0)
                    ax.text(k, wi, fmt.format(val), ha="center", va="center", fontsize=6.5,
                            color="black" if frac > 0.6 else "white")  # fmt: skip
                else:
                    ax.text(k, wi, "-", ha="center", va="center", fontsize=6.5, color="grey")
                if bad[wi, k]:
                    ax.plot([k - 0.45, k + 0.45], [wi - 0.45, wi + 0.45], color="red", lw=0.8)
            ax.set_yticks(range(len(winds)), [f"{w:g}" for w in winds], fontsize=7)
            ax.set_xticks(
                range(len(cols)),
                [f"{d:+g}\n{s[0].upper()}\n{ti:g}" for d, s, ti in cols],
                fontsize=6.5,
            )
            ax.set_title(f"{ctrls[ci]}, reel-in {reels[vi]:g} m/s", fontsize=8)
            if vi == 0:
                ax.set_ylabel("W0 [m/s]", fontsize=8)
            if ci == len(ctrls) - 1:
                ax.set_xlabel("phi_W [rad] / side / turbulence", fontsize=7)
        if im is not None:
            fig.colorbar(im, ax=axes, shrink=0.8, extend="both", label=f"{title} [{unit}]")
        crossed = "; crossed: fails its target" if target else ""
        fig.suptitle(f"{title} [{unit}]{crossed}", fontsize=9)
        name = f"heat_{key}.png"
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        files.append(name)
    return files


def summary(rows: list[dict]) -> dict[str, Any]:
    """Passing cells per controller: all targets and each target."""
    out: dict[str, Any] = {}
    for c in CONTROLLERS:
        rs = [r for r in rows if r["controller"] == c and "error" not in r]
        if not rs:
            continue
        out[c] = {
            "cells": len(rs),
            "pass": sum(bool(r["pass"]) for r in rs),
            **{k: sum(bool(r[f"pass_{k}"]) for r in rs) for k in TARGETS},
        }
    return out


def write_markdown(
    path: Path, rows: list[dict], counts: dict, meta: dict, figures: list[str]
) -> None:
    lines = [
        "# Operating envelope, measured",
        "",
        f"{meta['cells']} cells, {meta['cycles']} cycles each, in-process "
        f"(`kite_gu.core.runner`), {meta['jobs']} jobs: wall time {meta['wall_time_s']:.0f} s. "
        f"Shear exponent {meta['shear']}, direction error {meta['direction_error']} rad at "
        f"{meta['veer_height']:g} m (veer +-{meta['veer']:.5f} rad/m, sign alternating over the "
        "grid), generated by `python -m kite_gu.apps.envelope`.",
        "",
        "Targets: " + "; ".join(f"{k}: {v}" for k, v in TARGET_TEXT.items()) + ".",
        "",
        "## Passing cells",
        "",
        "| controller | cells | all targets | " + " | ".join(TARGETS) + " |",
        "|---|" + "---|" * (len(TARGETS) + 2),
    ]
    for c, n in counts.items():
        lines.append(
            f"| {c} | {n['cells']} | {n['pass']} | " + " | ".join(str(n[k]) for k in TARGETS) + " |"
        )
    reels = _values(rows, "reel_in_speed")
    turbs = _values(rows, "turbulence")
    for c in counts:
        rs = [r for r in rows if r["controller"] == c and "error" not in r]
        lines += [
            "",
            f"## {c}: cells passing every target, of those flown (over phi_W and sides)",
            "",
            "| W0 m/s | "
            + " | ".join(f"reel-in {v:g}, I {ti:g}" for v in reels for ti in turbs)
            + " |",
            "|---|" + "---|" * (len(reels) * len(turbs)),
        ]
        for w in _values(rs, "wind_speed"):
            cells = []
            for v in reels:
                for ti in turbs:
                    sel = [
                        r
                        for r in rs
                        if r["wind_speed"] == w
                        and r["reel_in_speed"] == v
                        and r["turbulence"] == ti
                    ]
                    cells.append(f"{sum(bool(r['pass']) for r in sel)}/{len(sel)}" if sel else "-")
            lines.append(f"| {w:g} | " + " | ".join(cells) + " |")
    lines += ["", "## Figures", ""]
    lines += [f"![{f}]({f})" for f in figures]
    errors = [r for r in rows if "error" in r]
    if errors:
        lines += ["", "## Cells that could not be run", ""]
        for r in errors:
            last = r["error"].strip().splitlines()[-1]
            lines.append(
                f"- {Cell(**{k: r[k] for k in Cell.__dataclass_fields__}).label()}: {last}"
            )
    failing = [r for r in rows if "error" not in r and not r["pass"]]
    lines += [
        "",
        f"## Failing cells ({len(failing)})",
        "",
        "| controller | W0 | phi_W | side | I | reel-in | veer | failed | reason |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in failing:
        failed = ", ".join(k for k in TARGETS if not r[f"pass_{k}"])
        reason = r["reason"].replace("|", "\\|")  # a literal | inside a table cell
        lines.append(
            f"| {r['controller']} | {r['wind_speed']:g} | {r['wind_direction']:+g} | {r['side']} "
            f"| {r['turbulence']:g} | {r['reel_in_speed']:g} | {'+' if r['veer_sign'] > 0 else '-'}"
            f" | {failed} | {reason} |"
        )
    path.write_text("\n".join(lines) + "\n")


def write_outputs(out: Path, rows: list[dict], meta: dict) -> dict:
    """``envelope.csv``, the heat maps, ``envelope.md`` and ``envelope.json`` in ``out``."""
    for r in rows:
        if "error" not in r:
            r["targets_passed"] = sum(bool(r[f"pass_{k}"]) for k in TARGETS)
    write_csv(out / "envelope.csv", rows)
    ok = [r for r in rows if "error" not in r]
    figures = heat_maps(out, ok) if ok else []
    counts = summary(rows)
    write_markdown(out / "envelope.md", rows, counts, meta, figures)
    doc = {
        **meta,
        "targets": TARGET_TEXT,
        "passing": counts,
        "figures": figures,
        "rows": rows,
    }
    (out / "envelope.json").write_text(json.dumps(json_safe(doc), indent=1) + "\n")
    return counts


# ------------------------------------------------------------------------------ command line
def _list(kind: Callable[[str], Any], allowed: Iterable | None = None):
    def parse(text: str) -> tuple:
        try:
            vals = tuple(kind(x.strip()) for x in text.split(",") if x.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated list, got {text!r}"
            ) from None
        if not vals:
            raise argparse.ArgumentTypeError("expected at least one value")
        if allowed is not None and (bad := [v for v in vals if v not in allowed]):
            raise argparse.ArgumentTypeError(f"{bad[0]!r} is not one of {', '.join(allowed)}")
        if len(set(vals)) != len(vals):
            raise argparse.ArgumentTypeError(f"a value is given twice in {text!r}")
        return vals

    return parse


def _finite(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(text)
    return v


def _controller(text: str) -> str:
    if text not in scenario.RETRACTIONS:
        raise ValueError(text)
    return scenario.RETRACTIONS[text]


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="envelope",
        description=__doc__.split("\n\n")[0].replace("\n", " "),
        epilog="Exit code 0 when every cell ran (pass or fail), 1 when one could not be run, "
        "2 on a bad option.",
    )
    ap.add_argument("--out", required=True, metavar="DIR", help="output directory")
    ap.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="worker processes (default: cores)"
    )
    ap.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster at ADDRESS (tcp://host:port of a `dask scheduler` whose "
        "workers have this environment); default: a local cluster of --jobs processes (none "
        "with --jobs 1)",
    )
    ap.add_argument(
        "--quick",
        action="store_true",
        help=f"{len(QUICK)} cells with both controllers (W0 3, 5, 8 m/s; phi_W +-0.5, 0)",
    )
    g = ap.add_argument_group("axes (comma-separated lists; default: the full grid)")
    g.add_argument("--controllers", type=_list(_controller), metavar="LIST")
    g.add_argument("--wind-speeds", type=_list(_finite), metavar="LIST", help="W0 [m/s]")
    g.add_argument("--directions", type=_list(_finite), metavar="LIST", help="phi_W [rad]")
    g.add_argument("--sides", type=_list(str, ("left", "right", "nearest")), metavar="LIST")
    g.add_argument("--turbulences", type=_list(_finite), metavar="LIST")
    g.add_argument("--reel-in-speeds", type=_list(_finite), metavar="LIST", help="requested [m/s]")
    s = ap.add_argument_group("shared by every cell")
    s.add_argument("--shear", type=_finite, default=SHEAR, help=f"default {SHEAR}")
    s.add_argument(
        "--direction-error",
        type=_finite,
        default=DIRECTION_ERROR,
        metavar="RAD",
        help=f"anemometer vs wing wind direction at --veer-height (default {DIRECTION_ERROR})",
    )
    s.add_argument(
        "--veer-height", type=_finite, default=VEER_HEIGHT, metavar="M", help="default 110 m"
    )
    s.add_argument("--cycles", type=int, default=CYCLES, help=f"default {CYCLES} (>= 2)")
    s.add_argument("--duration", type=_finite, metavar="S", help="time limit per cell [s]")
    s.add_argument("--params", metavar="FILE", help="base parameter file")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="sets")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    ap = parser()
    args = ap.parse_args(argv)
    axes = {
        "controllers": args.controllers,
        "wind_speeds": args.wind_speeds,
        "directions": args.directions,
        "sides": args.sides,
        "turbulences": args.turbulences,
        "reel_in_speeds": args.reel_in_speeds,
    }
    given = {k: v for k, v in axes.items() if v is not None}
    if args.quick and set(given) - {"controllers"}:
        ap.error("--quick flies its own cells; restrict the axes without it")
    if args.jobs < 1:
        ap.error(f"--jobs: expected at least 1, got {args.jobs}")
    if args.cycles < 2:
        ap.error(f"--cycles: expected at least 2 (the relaunch is cycle 2), got {args.cycles}")
    if args.duration is not None and not args.duration > 0:
        ap.error(f"--duration: expected seconds > 0, got {args.duration:g}")
    setup = Setup(
        shear=args.shear,
        direction_error=args.direction_error,
        veer_height=args.veer_height,
        cycles=args.cycles,
        params=args.params,
        sets=tuple(args.sets),
        duration=args.duration,
    )
    if args.quick:
        cells = quick_cells(args.controllers or CONTROLLERS)
    else:
        cells = make_cells(**given)
    try:
        # every cell's parameters up front: a bad option fails now, not in a worker
        for c in cells:
            cell_scenario(c, setup)
        from kite_gu.core.ground_view import ground_view
        from kite_gu.core.reel_limit import reel_in_table

        first = cell_scenario(cells[0], setup).params
        reel_in_table(ground_view(first))  # solved once here, then cached for the workers
    except ConfigError as exc:
        print(f"envelope: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = min(args.jobs, len(cells))
    print(f"[envelope] {len(cells)} cells on {jobs} processes -> {out}", file=sys.stderr)
    t0 = time.perf_counter()
    rows = run_cells(cells, setup, jobs, lambda m: print(m, file=sys.stderr), args.scheduler)
    wall = time.perf_counter() - t0
    meta = {
        "cells": len(cells),
        "jobs": jobs,
        "cpu_count": os.cpu_count(),
        "wall_time_s": wall,
        "quick": bool(args.quick),
        "grid": {
            "controllers": sorted({c.controller for c in cells}),
            "wind_speeds": sorted({c.wind_speed for c in cells}),
            "directions": sorted({c.wind_direction for c in cells}),
            "sides": sorted({c.side for c in cells}),
            "turbulences": sorted({c.turbulence for c in cells}),
            "reel_in_speeds": sorted({c.reel_in_speed for c in cells}),
        },
        "cycles": setup.cycles,
        "shear": setup.shear,
        "direction_error": setup.direction_error,
        "veer_height": setup.veer_height,
        "veer": abs(veer(cells[0], setup, first.wind.reference_height)),
        "params": setup.params,
        "sets": list(setup.sets),
    }
    counts = write_outputs(out, rows, meta)
    print(f"envelope: {len(cells)} cells in {wall:.1f} s wall on {jobs} processes")
    for c, n in counts.items():
        per = ", ".join(f"{k} {n[k]}" for k in TARGETS)
        print(f"  {c}: {n['pass']}/{n['cells']} pass every target ({per})")
    print(f"outputs: {out / 'envelope.md'}, envelope.csv, envelope.json, heat_*.png")
    errors = [r for r in rows if "error" in r]
    if errors:
        print(f"envelope: {len(errors)} cells could not be run (see stderr)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
