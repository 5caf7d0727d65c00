"""Judging a cell: the targets, and for each that fails a physical reason in numbers
(:func:`evaluate`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from kite_gu.core import control as ctl
from kite_gu.core.metrics import CycleMetrics
from kite_gu.core.params import SystemParams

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
