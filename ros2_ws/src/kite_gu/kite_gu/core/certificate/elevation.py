"""The elevation loop's certificate as flown (``eqn:Lin_CL_Sys_Pos``): its vertices over the
measured bounds (scheduled or fixed gains, with the integral when there is one), the smallest
``rho`` the gains still certify (:func:`rho_floor`) and the two-axis linearization of the
nonlinear model closed with the flown law (:func:`nonlinear_elevation_check`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import robust as rb
from ..params import ActuatorParams, SystemParams
from .summary import BISECTION_STEPS, _fmt_where, _summary, _where


def _design(params: SystemParams):
    from ..control import design_elevation

    return design_elevation(params)


def elevation_vertices_flown(
    params: SystemParams, meas: rb.BoxMeasurement
) -> tuple[rb.Vertices, list[str]]:
    """Vertices of the elevation loop ``params`` flies over the measured bounds, with labels
    naming each corner and where its measured extreme was found."""
    d = _design(params)
    act = params.actuator
    kappa_i = d.kappa_i if d.kappa_i > 0.0 else None
    if d.schedule == "scheduled":
        b = meas.scheduled_bounds()
        verts = rb.scheduled_elevation_vertices(d.kappa[0], d.kappa[1], b, act, kappa_i)
        lo, hi = meas.extremes("rho")
        labels = []
        for prm in verts.params:
            at = lo if prm["rho"] == b.rho[0] else hi
            tag = "min" if at is lo else "max"
            labels.append(
                f"r={prm['r']:g} m, v={0.0 - prm['r_dot']:.2f} m/s, rho={prm['rho']:.3f} "
                f"({tag} at {_fmt_where(at)})"
            )
        return verts, labels
    c_r = [p.c_theta * p.r for p in meas.points]
    c_hat = meas.range("c_hat")
    v = meas.reel_in_speeds
    verts = rb.fixed_elevation_vertices(
        d.k[0],
        d.k[1],
        (meas.lengths[0], meas.lengths[-1]),
        (-v[1], 0.0 - v[0]),
        (float(min(c_r)), float(max(c_r))),
        meas.theta_ref,
        actuator=act,
        g=meas.g,
        kappa_i=kappa_i,
        c_hat=c_hat,
    )
    labels = []
    for prm in verts.params:
        lab = f"r={prm['r']:g} m, v={0.0 - prm['r_dot']:.2f} m/s, C r={prm['c_r']:.3f} m/s^2"
        if "c_hat" in prm:
            lab += f", C_hat={prm['c_hat']:.4f}"
        labels.append(lab)
    return verts, labels


def rho_floor(
    params: SystemParams,
    meas: rb.BoxMeasurement,
    solver: str | None = None,
    steps: int = BISECTION_STEPS,
) -> float:
    """Smallest lower bound of ``rho`` [-] for which the flown scheduled gains are still
    certified, the rest of the box (``r``, ``r_dot``, the measured ``rho`` maximum) kept
    (bisection, to ``rho_max / 2^steps``); ``0`` if even ``rho`` down to 0 is certified,
    ``nan`` if not even ``rho = rho_max`` alone is, or if the gains are fixed."""
    d = _design(params)
    if d.schedule != "scheduled":
        return math.nan
    b = meas.scheduled_bounds()
    kappa_i = d.kappa_i if d.kappa_i > 0.0 else None

    def ok(lo: float) -> bool:
        bb = rb.ScheduledBounds(b.r, b.r_dot, (lo, b.rho[1]), b.theta_ref, b.g)
        verts = rb.scheduled_elevation_vertices(
            d.kappa[0], d.kappa[1], bb, params.actuator, kappa_i
        )
        return rb.quadratic_stability(verts, solver=solver).feasible

    if ok(0.0):
        return 0.0
    if not ok(b.rho[1]):
        return math.nan
    lo, hi = 0.0, b.rho[1]
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def nonlinear_elevation_check(
    params: SystemParams, meas: rb.BoxMeasurement, feedforward: bool = False
) -> list[tuple[rb.BoxPoint, float]]:
    """Spectral abscissa [1/s] of the nonlinear model's two-axis linearization at each measured
    static position, closed with the flown elevation law (left side).

    State ``[theta, phi, theta_dot, phi_dot, delta_m, delta_m_dot(, delta_I)(, F_f)]`` about the
    equilibrium; ``d(theta_ddot, phi_ddot)`` from :attr:`BoxPoint.plant_jacobian`, the actuator
    ``eqn:Actuation_dyn``, ``delta_ref = k1 dtheta + k2 dtheta_dot (+ delta_I) (+ d delta_ff)``
    with ``k = kappa / C_hat`` (``C_hat`` of the point, frozen) or the fixed gains, and
    ``delta_I' = (kappa_i / C_hat) dtheta``. With ``feedforward`` (and ``retraction.feedforward
    = "load"``) the load feed-forward's dependence on the force is kept: ``F_f`` is the
    estimator's first-order low-pass (``estimator.force_time_constant``) of the load cell's
    force (:attr:`BoxPoint.force_gradient`) and ``d delta_ff = (d delta_ff / dF) dF_f``
    (:func:`laws.load_feedforward`). Left out: the line length and the reeling (quasi-static),
    the estimator's other filters, saturations.
    """
    from .. import laws
    from ..control import NominalMasses

    d = _design(params)
    act: ActuatorParams = params.actuator
    w, z, kd = act.omega_cl, act.zeta_cl, act.k_delta
    integral = d.kappa_i > 0.0
    ff = feedforward and params.control.retraction.feedforward == "load"
    tau = params.estimator.force_time_constant
    masses = NominalMasses(params)
    theta_ref = params.control.theta_ref
    n = 6 + int(integral) + int(ff)
    out = []
    for p in meas.points:
        k1, k2 = (d.kappa[0] / p.c_hat, d.kappa[1] / p.c_hat) if d.schedule == "scheduled" else d.k
        jac = np.asarray(p.plant_jacobian)
        a = np.zeros((n, n))
        a[0, 2] = a[1, 3] = a[4, 5] = 1.0
        for row in (0, 1):
            a[2 + row, :4] = jac[row, :4]
            a[2 + row, 4] = jac[row, 4] * kd
        a[5, :6] = (w * w * k1, 0.0, w * w * k2, 0.0, -w * w, -2.0 * z * w)
        col = 6
        if integral:
            a[5, col] = w * w
            a[col, 0] = d.kappa_i / p.c_hat
            col += 1
        if ff:
            mg, h = masses.gravity(p.r), 1e-3 * max(p.line_force, 1.0)
            dff = (
                laws.load_feedforward(p.line_force + h, theta_ref, mg, masses.span, masses.g)
                - laws.load_feedforward(p.line_force - h, theta_ref, mg, masses.span, masses.g)
            ) / (2.0 * h)
            grad = np.asarray(p.force_gradient)
            a[5, col] = w * w * dff
            a[col, :4] = grad[:4] / tau
            a[col, 4] = grad[4] * kd / tau
            a[col, col] = -1.0 / tau
        out.append((p, rb.spectral_abscissa(a)))
    return out


def _nonlinear_summary(nl: list[tuple[rb.BoxPoint, float]]) -> dict[str, Any]:
    worst_p, worst = max(nl, key=lambda t: t[1])
    return {
        "max_spectral_abscissa": worst,
        "at": _where(worst_p),
        "n_unstable": sum(1 for _, s in nl if s >= 0.0),
        "n_points": len(nl),
        "unstable_at": [_where(p) | {"spectral_abscissa": s} for p, s in nl if s >= 0.0],
    }


def certify_elevation(
    params: SystemParams, meas: rb.BoxMeasurement, solver: str | None = None
) -> dict[str, Any]:
    """The elevation controller's certificate (see :mod:`kite_gu.core.certificate`)."""
    d = _design(params)
    verts, labels = elevation_vertices_flown(params, meas)
    out = _summary(verts, labels, solver)
    out["schedule"] = d.schedule
    out["gains"] = {
        "kappa": list(d.kappa) if d.schedule == "scheduled" else None,
        "k": list(d.k) if d.schedule == "fixed" else None,
        "kappa_i": d.kappa_i,
        "note": d.note,
    }
    out["integrator"] = d.kappa_i > 0.0
    v = meas.reel_in_speeds
    out["bounds"] = {"r": [meas.lengths[0], meas.lengths[-1]], "r_dot": [-v[1], 0.0 - v[0]]}
    if d.schedule == "scheduled":
        out["bounds"]["rho"] = list(meas.range("rho"))
    else:
        c_r = [p.c_theta * p.r for p in meas.points]
        out["bounds"]["c_r"] = [float(min(c_r)), float(max(c_r))]
        if d.kappa_i > 0.0:
            out["bounds"]["c_hat"] = list(meas.range("c_hat"))
    if d.schedule == "scheduled":
        floor = rho_floor(params, meas, solver)
        out["rho_floor"] = floor
        below = [p for p in meas.points if floor == floor and p.rho < floor]
        out["points_below_rho_floor"] = [_where(p) | {"rho": p.rho} for p in below]
    out["nonlinear_check"] = _nonlinear_summary(nonlinear_elevation_check(params, meas))
    if params.control.retraction.feedforward == "load":
        out["nonlinear_check_feedforward"] = _nonlinear_summary(
            nonlinear_elevation_check(params, meas, feedforward=True)
        )
    return out
