"""The LMI outcome of one certificate (``eqn:QuadStabCrit``): feasibility and margin, the
spectral abscissa per vertex, the best guaranteed decay rate (:func:`decay_rate`, bisection), the
rate at each vertex (:func:`vertex_rates`) and which vertices limit it; and how a measured box
point is named in the results.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import robust as rb

#: bisection steps of :func:`decay_rate` and :func:`rho_floor`
BISECTION_STEPS = 14


def decay_rate(
    mats: Sequence[np.ndarray], solver: str | None = None, steps: int = BISECTION_STEPS
) -> tuple[float, np.ndarray | None]:
    """Largest ``a`` [1/s] (bisection) for which all ``A_i + a I`` share a quadratic Lyapunov
    function, i.e. ``V = x^T P x`` decays at least as ``exp(-2 a t)`` at every vertex.

    Returns ``(a, P)`` with the ``P`` of the last certified ``a``; ``(nan, None)`` if the
    vertices themselves are not quadratically stable.
    """
    mats = [np.asarray(a, dtype=float) for a in mats]
    base = rb.quadratic_stability(mats, solver=solver)
    if not base.feasible:
        return math.nan, None
    n = mats[0].shape[0]
    lo, hi, p_best = 0.0, -max(base.spectral_abscissa), base.P
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        res = rb.quadratic_stability([a + mid * np.eye(n) for a in mats], solver=solver)
        if res.feasible:
            lo, p_best = mid, res.P
        else:
            hi = mid
    return lo, p_best


def vertex_rates(mats: Sequence[np.ndarray], p: np.ndarray) -> list[float]:
    """Decay rate [1/s] of ``sqrt(x^T P x)`` guaranteed at each vertex: ``-lambda_max(L^-1
    (A^T P + P A) L^-T) / 2`` with ``P = L L^T``."""
    chol = np.linalg.cholesky(p)
    inv = np.linalg.inv(chol)
    out = []
    for a in mats:
        m = inv @ (a.T @ p + p @ a) @ inv.T
        out.append(float(-0.5 * np.max(np.linalg.eigvalsh(0.5 * (m + m.T)))))
    return out


def _summary(verts: rb.Vertices, labels: list[str], solver: str | None) -> dict[str, Any]:
    """LMI outcome, spectral abscissae and the limiting vertices of one certificate."""
    mats = list(verts.matrices)
    res = rb.quadratic_stability(mats, solver=solver)
    out: dict[str, Any] = {
        "feasible": bool(res.feasible),
        "margin": float(res.margin),
        "status": res.status,
        "solver": res.solver,
        "all_hurwitz": bool(res.all_hurwitz),
        "n_vertices": len(mats),
        "n_states": int(mats[0].shape[0]),
        "vertices": [
            {**{k: float(v) for k, v in prm.items()}, "label": lab, "spectral_abscissa": float(s)}
            for prm, lab, s in zip(verts.params, labels, res.spectral_abscissa, strict=True)
        ],
        "spectral_abscissa": [float(s) for s in res.spectral_abscissa],
        "lyapunov_max_eig": [float(e) for e in res.lyapunov_max_eig],
    }
    if res.feasible:
        rate, p = decay_rate(mats, solver=solver)
        rates = vertex_rates(mats, p) if p is not None else [math.nan] * len(mats)
        worst = min(rates)
        out["decay_rate"] = float(rate)
        for v, q in zip(out["vertices"], rates, strict=True):
            v["decay_rate"] = q
        out["limiting"] = [
            i for i, q in enumerate(rates) if q <= worst + max(0.02 * abs(worst), 1e-6)
        ]
        out["limiting_reason"] = "bind the best common decay rate"
    else:
        out["decay_rate"] = math.nan
        unstable = [i for i, s in enumerate(res.spectral_abscissa) if s >= 0.0]
        if unstable:
            out["limiting"] = unstable
            out["limiting_reason"] = "not Hurwitz"
        else:
            critical = []
            for i in range(len(mats)):
                rest = mats[:i] + mats[i + 1 :]
                if rb.quadratic_stability(rest, solver=solver).feasible:
                    critical.append(i)
            out["limiting"] = critical
            out["limiting_reason"] = (
                "without it the rest is certified" if critical else "no single vertex"
            )
    return out


def _fmt_where(p: rb.BoxPoint) -> str:
    return f"W={p.wind_speed:g} m/s, r={p.r:g} m, v={p.reel_in_speed:.2f} m/s"


def _where(p: rb.BoxPoint) -> dict[str, float]:
    return {k: float(v) for k, v in p.where.items()}
