"""Per-cycle metrics of a power-cycle time series: the one definition used by the in-process
runner and by the bag analysis.

Input: equally or unequally spaced samples (time [s], phase text, true elevation and azimuth
[rad], line length [m], line force [N], mechanical power at the drum [W], elevation reference
[rad] and wind direction [rad]; optionally the reel-in speed the supervisor scheduled [m/s] and
the drum's reel-out speed [m/s]). A *cycle* starts where a traction phase starts and ends where
the next traction phase starts, where ``done`` starts (the samples after it are the tail of the
run, as long as the run happened to go on), or at the end of the data; traction resumed after a
``safe``
interruption of traction continues its cycle. A cycle without a retraction phase is
*incomplete*. Energies integrate the drum's mechanical power ``P = T_m l_dot / r_d`` (``> 0``
generated) with the trapezoidal rule over the samples of each phase.

Signs: ``traction_energy`` and ``transition_energy`` are energies *out* (> 0 generated; the
transition's is usually negative), ``retraction_energy`` is an energy *in* (> 0 consumed), so
the cost of getting back to the next traction is ``retraction_energy - transition_energy`` (> 0
spent) and ``net_energy`` is about ``traction_energy - retraction_cost``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

PHASE_NAMES = ("traction", "transition", "retraction", "safe", "done")


@dataclass(frozen=True)
class CycleMetrics:
    """Metrics of one power cycle (SI units, radians; energies in J, powers in W)."""

    cycle: int
    start: float
    end: float
    complete: bool
    traction_duration: float
    transition_duration: float
    retraction_duration: float
    traction_energy: float
    """mechanical energy generated in traction (> 0: out)"""
    transition_energy: float
    retraction_energy: float
    """mechanical energy spent in retraction (> 0: in, i.e. consumed)"""
    net_energy: float
    mean_power: float
    traction_mean_force: float
    traction_peak_force: float
    retraction_mean_force: float
    retraction_peak_force: float
    retraction_tracking_error: float
    """mean |theta_ref - theta| over the retraction phase"""
    min_elevation: float
    max_azimuth_from_wind: float
    """max |phi - phi_W| over the cycle"""
    traction_start_time: float
    retraction_start_time: float
    traction_end_time: float
    force_ratio: float = math.nan
    """retraction_mean_force / traction_mean_force"""
    retraction_cost: float = math.nan
    """energy spent from the end of traction to the next traction [J] (> 0 spent):
    retraction_energy - transition_energy (NaN without a retraction phase)"""
    retraction_cost_share: float = math.nan
    """retraction_cost / traction_energy"""
    reel_in_speed_set: float = math.nan
    """mean over the retraction phase of the reel-in speed the supervisor scheduled [m/s]
    (> 0 reeling in; NaN when that series is not given)"""
    reel_in_speed_mean: float = math.nan
    """mean measured reel-in speed over the retraction phase, minus the drum's reel-out speed
    [m/s] (> 0 reeling in; NaN when that series is not given)"""

    def as_dict(self) -> dict:
        return asdict(self)


def _integrate(t: np.ndarray, y: np.ndarray) -> float:
    if t.size < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def _mean(v: np.ndarray) -> float:
    """Mean of the finite values of ``v`` (NaN when there are none)."""
    v = v[np.isfinite(v)]
    return float(np.mean(v)) if v.size else math.nan


def _ratio(a: float, b: float) -> float:
    return a / b if (math.isfinite(a) and math.isfinite(b) and b != 0.0) else math.nan


def _segments(phase: np.ndarray) -> list[tuple[str, int, int]]:
    """Runs ``(name, i0, i1)`` (``i1`` exclusive) of equal phase."""
    out = []
    n = len(phase)
    if n == 0:
        return out
    change = np.flatnonzero(phase[1:] != phase[:-1]) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [n]))
    for a, b in zip(starts, ends, strict=True):
        out.append((str(phase[a]), int(a), int(b)))
    return out


def cycle_metrics(
    t: np.ndarray,
    phase: np.ndarray,
    theta: np.ndarray,
    phi: np.ndarray,
    r: np.ndarray,
    force: np.ndarray,
    power: np.ndarray,
    theta_ref: np.ndarray | float,
    phi_w: np.ndarray | float,
    reel_in_speed: np.ndarray | None = None,
    reel_speed: np.ndarray | None = None,
) -> list[CycleMetrics]:
    """Metrics of every cycle in the series (see the module docstring).

    Parameters
    ----------
    t : array
        sample times [s]
    phase : array of str
        phase names (:data:`PHASE_NAMES`)
    theta, phi : array
        elevation and azimuth [rad]
    r : array
        line length [m]
    force : array
        line force [N]
    power : array
        mechanical power at the drum [W] (> 0 generated)
    theta_ref : array or float
        elevation reference [rad]
    phi_w : array or float
        wind direction [rad]
    reel_in_speed : array, optional
        the retraction reel-in speed the supervisor scheduled [m/s] (> 0 reeling in); without
        it ``reel_in_speed_set`` is NaN
    reel_speed : array, optional
        the main drum's reel-out speed [m/s] (> 0 paying out); without it
        ``reel_in_speed_mean`` is NaN
    """
    t = np.asarray(t, dtype=float)
    n = t.size
    phase = np.asarray(phase).astype(str)
    nan = np.full(n, np.nan)
    v_set = nan if reel_in_speed is None else np.asarray(reel_in_speed, dtype=float)
    v_reel = nan if reel_speed is None else np.asarray(reel_speed, dtype=float)
    arrays = [np.asarray(a, dtype=float) for a in (theta, phi, r, force, power, v_set, v_reel)]
    if any(a.shape != (n,) for a in arrays) or phase.shape != (n,):
        raise ValueError("all series must have the same length as t")
    theta, phi, r, force, power, v_set, v_reel = arrays
    theta_ref = np.broadcast_to(np.asarray(theta_ref, dtype=float), (n,))
    phi_w = np.broadcast_to(np.asarray(phi_w, dtype=float), (n,))
    segs = _segments(phase)
    # cycle boundaries: starts of traction runs (the data start counts as one), except a
    # traction run resumed after a 'safe' interruption of traction (the same cycle goes on)
    starts = []
    before = ""  # the last phase other than safe
    for name, a, _ in segs:
        if name == "traction" and before != "traction":
            starts.append(a)
        if name != "safe":
            before = name
    done = [a for name, a, _ in segs if name == "done"]
    n_end = done[0] if done else n  # the last cycle ends where 'done' begins
    starts = [a for a in starts if a < n_end]
    if not starts:
        return []
    bounds = starts + [n_end]
    out: list[CycleMetrics] = []
    for k in range(len(starts)):
        i0, i1 = bounds[k], bounds[k + 1]
        # include the first sample of the next cycle so the integrals join up
        j1 = min(i1 + 1, n)
        sl = slice(i0, j1)
        ph = phase[i0:i1]
        tt = t[sl]
        durations, energies, masks = {}, {}, {}
        for name in ("traction", "transition", "retraction"):
            m = ph == name
            masks[name] = m
            idx = np.flatnonzero(m) + i0
            if idx.size:
                a, b = idx[0], min(idx[-1] + 2, n)  # through the first sample after the run
                durations[name] = float(t[b - 1] - t[a])
                energies[name] = _integrate(t[a:b], power[a:b])
            else:
                durations[name] = 0.0
                energies[name] = 0.0

        def fmean(mask, arr=force, i0=i0, i1=i1):
            v = arr[i0:i1][mask]
            return float(np.mean(v)) if v.size else math.nan

        def fmax(mask, arr=force, i0=i0, i1=i1):
            v = arr[i0:i1][mask]
            return float(np.max(v)) if v.size else math.nan

        m_re = masks["retraction"]
        err = np.abs(theta_ref[i0:i1] - theta[i0:i1])[m_re]
        dphi = np.abs(np.remainder(phi[i0:i1] - phi_w[i0:i1] + math.pi, 2 * math.pi) - math.pi)
        total = _integrate(tt, power[sl])

        def first(name, ph=ph, i0=i0):
            idx = np.flatnonzero(ph == name)
            return float(t[i0 + idx[0]]) if idx.size else math.nan

        def last_end(name, ph=ph, i0=i0):
            idx = np.flatnonzero(ph == name)
            return float(t[min(i0 + idx[-1] + 1, n - 1)]) if idx.size else math.nan

        duration = float(tt[-1] - tt[0]) if tt.size > 1 else 0.0
        f_tr, f_re = fmean(masks["traction"]), fmean(m_re)
        # retraction_energy (in) - transition_energy (out): > 0 spent
        cost = -energies["retraction"] - energies["transition"] if m_re.any() else math.nan
        out.append(
            CycleMetrics(
                cycle=k + 1,
                start=float(t[i0]),
                end=float(tt[-1]),
                complete=bool(m_re.any()) and (i1 < n or phase[-1] == "done"),
                traction_duration=durations["traction"],
                transition_duration=durations["transition"],
                retraction_duration=durations["retraction"],
                traction_energy=energies["traction"],
                transition_energy=energies["transition"],
                retraction_energy=-energies["retraction"],
                net_energy=total,
                mean_power=total / duration if duration > 0 else math.nan,
                traction_mean_force=f_tr,
                traction_peak_force=fmax(masks["traction"]),
                retraction_mean_force=f_re,
                retraction_peak_force=fmax(m_re),
                retraction_tracking_error=float(np.mean(err)) if err.size else math.nan,
                min_elevation=float(np.min(theta[i0:i1])),
                max_azimuth_from_wind=float(np.max(dphi)),
                traction_start_time=float(t[i0]),
                retraction_start_time=first("retraction"),
                traction_end_time=last_end("traction"),
                force_ratio=_ratio(f_re, f_tr),
                retraction_cost=cost,
                retraction_cost_share=_ratio(cost, energies["traction"]),
                reel_in_speed_set=_mean(v_set[i0:i1][m_re]),
                reel_in_speed_mean=_mean(-v_reel[i0:i1][m_re]),
            )
        )
    return out


TABLE_COLUMNS = (
    ("cycle", "cycle", "{:d}", 1.0),
    ("traction_duration", "trac s", "{:.1f}", 1.0),
    ("transition_duration", "trans s", "{:.1f}", 1.0),
    ("retraction_duration", "retr s", "{:.1f}", 1.0),
    ("traction_energy", "E_out kJ", "{:.1f}", 1e-3),
    ("retraction_energy", "E_in kJ", "{:.1f}", 1e-3),
    ("net_energy", "net kJ", "{:.1f}", 1e-3),
    ("mean_power", "P W", "{:.0f}", 1.0),
    ("traction_mean_force", "F_tr N", "{:.0f}", 1.0),
    ("traction_peak_force", "Fmax_tr", "{:.0f}", 1.0),
    ("retraction_mean_force", "F_re N", "{:.0f}", 1.0),
    ("retraction_peak_force", "Fmax_re", "{:.0f}", 1.0),
    ("force_ratio", "F_re/F_tr", "{:.2f}", 1.0),
    ("reel_in_speed_mean", "v_in m/s", "{:.2f}", 1.0),
    ("retraction_cost_share", "cost/E_out", "{:.2f}", 1.0),
    ("retraction_tracking_error", "|dth| rad", "{:.3f}", 1.0),
    ("min_elevation", "th_min", "{:.2f}", 1.0),
    ("max_azimuth_from_wind", "|dphi|max", "{:.2f}", 1.0),
)


def format_table(cycles: list[CycleMetrics]) -> str:
    """Fixed-width text table of the per-cycle metrics."""
    heads = [h for _, h, _, _ in TABLE_COLUMNS]
    rows = []
    for c in cycles:
        d = c.as_dict()
        cells = []
        for key, _, fmt, scale in TABLE_COLUMNS:
            v = d[key]
            if isinstance(v, float):
                cells.append("nan" if v != v else fmt.format(v * scale))
            else:
                cells.append(fmt.format(v))
        if not c.complete:
            cells[0] += "*"
        rows.append(cells)
    widths = [
        max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(heads)
    ]
    lines = ["  ".join(h.rjust(w) for h, w in zip(heads, widths, strict=True))]
    for r in rows:
        lines.append("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)))
    if any(not c.complete for c in cycles):
        lines.append("* incomplete cycle (no retraction, or the run ended within it)")
    return "\n".join(lines)
