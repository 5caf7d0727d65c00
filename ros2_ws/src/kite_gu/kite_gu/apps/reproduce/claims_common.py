"""What every claim family shares: the ``claims.json`` entry (:func:`claim`), formatting,
phase masks and the measures of the retraction several families use."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from kite_gu.core import control as ctl
from kite_gu.core import runner
from kite_gu.core.metrics import CycleMetrics


def claim(
    cid: str,
    label: str,
    statement: str,
    paper_value: Any,
    criterion: str,
    measured: Any,
    holds: bool,
    summary: str,
    note: str = "",
) -> dict:
    """One ``claims.json`` entry; ``holds`` must have been computed from ``measured``."""
    return {
        "id": cid,
        "paper_label": label,
        "statement": statement,
        "paper_value": paper_value,
        "criterion": criterion,
        "measured": measured,
        "holds": bool(holds),
        "summary": summary,
        "note": note,
    }


def _fmt(values: Iterable[float], fmt: str = "{:.3f}") -> str:
    return ", ".join("nan" if v != v else fmt.format(v) for v in values)


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.remainder(a + math.pi, 2.0 * math.pi) - math.pi


def _phase_mask(series: dict, name: str, c: CycleMetrics) -> np.ndarray:
    t = series["t"]
    in_cycle = (t >= c.start) & (t < c.end) if c.complete else (t >= c.start)
    return in_cycle & (series["phase"] == runner.PHASE_CODE[name])


def border_excursion(series: dict, cycles: list[CycleMetrics], side: float) -> list[float]:
    """Per cycle, ``max side (phi - phi_W)`` over the retraction samples [rad] (true angles).

    With an unknown configured side (``'nearest'``) the side of each retraction is the sign of
    its mean ``phi - phi_W``.
    """
    out = []
    rel = _wrap(series["phi"] - series["phi_w"])
    for c in cycles:
        m = _phase_mask(series, ctl.RETRACTION, c)
        if not m.any():
            out.append(math.nan)
            continue
        s = side if side == side else (1.0 if np.mean(rel[m]) >= 0.0 else -1.0)
        out.append(float(np.max(s * rel[m])))
    return out


def reel_in_forces(series: dict, cycles: list[CycleMetrics]) -> dict:
    """Per cycle, the line force over the whole reel-in (transition and retraction) relative
    to the mean traction force: time mean, and mean per metre of line reeled in (samples
    weighted by the reel-in speed); the line reeled in in each phase [m] and the azimuth from
    the wind at the hand-over to the retraction controller (true angles) [rad]."""
    f, rd = series["force"], series["r_dot"]
    rel = np.abs(_wrap(series["phi"] - series["phi_w"]))
    dt = np.diff(series["t"], prepend=series["t"][0])
    out: dict[str, list[float]] = {
        "transition_and_retraction_ratio": [],
        "reel_in_weighted_ratio": [],
        "transition_reel_in_m": [],
        "retraction_reel_in_m": [],
        "handover_azimuth_rad": [],
    }
    for c in cycles:
        tr, re = _phase_mask(series, ctl.TRANSITION, c), _phase_mask(series, ctl.RETRACTION, c)
        both = tr | re
        ftr = c.traction_mean_force
        w = np.where(both & (rd < 0.0), -rd, 0.0)
        out["transition_and_retraction_ratio"].append(
            float(np.mean(f[both])) / ftr if both.any() and ftr > 0 else math.nan
        )
        out["reel_in_weighted_ratio"].append(
            float(np.sum(f * w) / np.sum(w)) / ftr if np.sum(w) > 0 and ftr > 0 else math.nan
        )
        out["transition_reel_in_m"].append(float(np.sum(np.where(tr & (rd < 0), -rd, 0) * dt)))
        out["retraction_reel_in_m"].append(float(np.sum(np.where(re & (rd < 0), -rd, 0) * dt)))
        i = np.flatnonzero(re)
        out["handover_azimuth_rad"].append(float(rel[i[0]]) if i.size else math.nan)
    return out
