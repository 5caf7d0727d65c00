"""Scans of the certificates over gain grids, the rest of the parameters and the box kept, and
the certified runs of a grid (:func:`certified_intervals`).
"""

from __future__ import annotations

from collections.abc import Sequence

from .. import robust as rb
from ..params import SystemParams
from .velocity_angle import velocity_angle_vertices_flown


def scan_scheduled_gains(
    params: SystemParams,
    kappa1s: Sequence[float],
    kappa2s: Sequence[float],
    box: rb.OperatingBox | None = None,
    kappa_i: float | None = None,
    solver: str | None = None,
) -> list[dict[str, float]]:
    """The scheduled elevation certificate over a grid of ``kappa = [kappa_1, kappa_2]`` (and
    the integral gain ``kappa_i``, ``None`` for none), box and rest of ``params`` kept: rows of
    ``kappa1``, ``kappa2``, ``feasible``, ``margin`` and the largest vertex abscissa."""
    meas = rb.measure_box(params, box)
    b = meas.scheduled_bounds()
    rows = []
    for k1 in kappa1s:
        for k2 in kappa2s:
            verts = rb.scheduled_elevation_vertices(k1, k2, b, params.actuator, kappa_i)
            res = rb.quadratic_stability(verts, solver=solver)
            rows.append(
                {
                    "kappa1": float(k1),
                    "kappa2": float(k2),
                    "feasible": bool(res.feasible),
                    "margin": float(res.margin),
                    "max_spectral_abscissa": float(max(res.spectral_abscissa)),
                }
            )
    return rows


def scan_velocity_angle_gain(
    params: SystemParams,
    k_cs: Sequence[float],
    box: rb.OperatingBox | None = None,
    solver: str | None = None,
) -> list[dict[str, float]]:
    """The velocity-angle certificate over ``K_c`` values (``k_theta`` and box kept)."""
    meas = rb.measure_box(params, box)
    rows = []
    for kc in k_cs:
        verts, _ = velocity_angle_vertices_flown(params, meas, kc)
        res = rb.quadratic_stability(verts, solver=solver)
        rows.append(
            {
                "k_c": float(kc),
                "feasible": bool(res.feasible),
                "margin": float(res.margin),
                "max_spectral_abscissa": float(max(res.spectral_abscissa)),
            }
        )
    return rows


def certified_intervals(values: Sequence[float], ok: Sequence[bool]) -> list[tuple[float, float]]:
    """Runs of consecutive grid values that are certified, as ``(first, last)``."""
    out: list[tuple[float, float]] = []
    start = None
    for i, (v, good) in enumerate(zip(values, ok, strict=True)):
        if good and start is None:
            start = v
        if start is not None and (not good or i == len(values) - 1):
            out.append((start, v if good else values[i - 1]))
            start = None
    return out
