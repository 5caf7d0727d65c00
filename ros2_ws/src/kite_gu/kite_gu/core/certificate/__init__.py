"""Robust-stability certificates (``eqn:QuadStabCrit``) of the retraction loops as they are flown.

:func:`certify` takes the :class:`~kite_gu.core.params.SystemParams` a run flies and checks both
retraction controllers with the gains in ``control.retraction`` (never hard-coded) over the
operating envelope :class:`~kite_gu.core.robust.OperatingBox`, with bounds *measured* on the
nominal nonlinear model (:func:`~kite_gu.core.robust.measure_box`):

* **Elevation** (``eqn:Lin_CL_Sys_Pos``): with ``elevation_gains = "scheduled"`` the loop in the
  normalized input ``u = C_hat delta`` (:func:`~kite_gu.core.robust.scheduled_elevation_vertices`,
  8 vertices over ``(1/r, r_dot/r, rho)``, the integral state included when
  ``integral_gain > 0``); with ``"fixed"`` the paper's loop with ``C = c_r / r`` (8 vertices,
  16 with the integral).
* **Velocity angle** (``eqn:Lin_CL_Sys``): ``K_c = retraction.gain``, ``K_theta =
  retraction.k_theta``, 4 vertices over ``(|W_a^p| / r, K)`` from the equilibria.

Each certificate reports the LMI outcome (:func:`~kite_gu.core.robust.quadratic_stability`),
the spectral abscissa per vertex, and which vertices limit it: not Hurwitz, the ones without
which the rest would be certified, or (when it holds) the ones that bind the best guaranteed
decay rate of a common Lyapunov function (:func:`decay_rate`). For the elevation loop it adds
two cross-checks on the measured points: the smallest ``rho`` the gains still certify with
the rest of the box kept (:func:`rho_floor`), and the eigenvalues of the two-axis
linearization of the nonlinear model closed with the flown law (:func:`nonlinear_elevation_check`;
``C_hat`` frozen, the feed-forward held constant, the line length quasi-static).

The velocity-angle bounds come from the equilibria (``C_L``, ``E_eq``, ``|W_a|`` of each static
position, ``|W_a^p|`` its tangential wind), not from the laws
(:func:`~kite_gu.core.robust.bounds_from_ranges`): these need ranges of ``C_L``, ``E_eq`` and
the azimuth that are guesses, and they take the paper's border approximation ``|W_a^p| = W0
sin(phi - phi_W)``, which vanishes for a static wing deep in the window although its
tangential wind at ``theta_ref`` is most of the wind (default box: 0.46 m/s by the laws
against 2.54 m/s measured, at 3 m/s). ``K`` covers both readings of the mass in
``eqn:GammaDotLawCoeffs1``: the wing's (the paper) and ``m_i(r)`` (the model's inertia, lines
included).

Result for the defaults (see tests/test_certificate.py), over winds of 3-16 m/s at the wing
and 50-150 m of line:

* Over the speeds the schedule flies (:class:`~kite_gu.core.robust.OperatingBox` ``speeds =
  "schedule"``, the default: requested 1.5-3.5 m/s, flown 0.80-3.50 m/s, one speed per point
  in light wind where the schedule flies ``0.8 vmax`` whatever is requested) both loops are
  certified: ``rho`` 0.957-1.130 (the static wing is within 0.35 rad of the border at every
  point), the scheduled elevation loop ``kappa = [0.3, 1.5]`` with margin 0.094 and decay rate
  0.093 1/s (limited at ``r = 50 m`` with ``rho_min``), the velocity-angle loop ``K_c = 0.6``
  with margin 0.100 and decay rate 0.050 1/s (limited at ``|W_a^p|_min / r_max``); the paper's
  ``K_c = 0.28`` is not (every vertex Hurwitz, no common ``P``).
* Over the first certificate's box (``speeds = "box"``: from holding the line up to
  ``min(3.5, 0.8 vmax)``) the elevation loop is not certified, because ``rho`` collapses to
  0.181 at the slowest reel-in speeds in light wind (the static wing deep in the window, where
  ``C ~ sin(phi - phi_W)`` vanishes but the force-based ``C_hat`` does not); the schedule never
  flies those speeds.
* Not covered by either: the heading (azimuth) mode, which the elevation law does not steer.
  The two-axis linearization of the nonlinear model closed with the flown law
  (:func:`nonlinear_elevation_check`) is unstable at 9 of the 146 scheduled-speed points (at
  3-4.5 m/s and one at 6 m/s, ``r = 150 m``), 8 with the feed-forward's force dependence; over
  the old box at 40 of 200. Nor covered: the time variation of ``C_hat``, the saturations, the
  reel-in's transients (the ramp at the hand-over, the overfly protection's slow-down) and a
  wind estimate that differs from the wind at the wing (the schedule picks the speed from the
  estimate).

Solving is deterministic (Clarabel, else SCS; fixed grid, fixed bisection counts).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import robust as rb
from ..params import ActuatorParams, SystemParams

#: bisection steps of :func:`decay_rate` and :func:`rho_floor`
BISECTION_STEPS = 14


# --------------------------------------------------------------------------------------------
# LMI helpers
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Elevation loop
# --------------------------------------------------------------------------------------------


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
    """The elevation controller's certificate (see the module docstring)."""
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


# --------------------------------------------------------------------------------------------
# Velocity-angle loop
# --------------------------------------------------------------------------------------------


def velocity_angle_vertices_flown(
    params: SystemParams, meas: rb.BoxMeasurement, k_c: float | None = None
) -> tuple[rb.Vertices, list[str]]:
    """Vertices of ``eqn:Lin_CL_Sys`` with ``K_c`` (default ``retraction.gain``) and
    ``retraction.k_theta`` over the measured ``(|W_a^p| / r, K)``, with labels."""
    rp = params.control.retraction
    kc = rp.gain if k_c is None else k_c
    b = meas.velocity_angle_bounds()
    verts = rb.velocity_angle_vertices(kc, rp.k_theta, b, params.actuator)
    wp_lo, wp_hi = meas.extremes("tangent_wind")
    k_pts = {
        "lo": min(meas.points, key=lambda p: min(p.k_wing, p.k_inertia)),
        "hi": max(meas.points, key=lambda p: max(p.k_wing, p.k_inertia)),
    }
    labels = []
    for prm in verts.params:
        a_lo = prm["wa_p_over_r"] == b.tangent_wind_over_r[0]
        if a_lo:
            a_txt = (
                f"|W_a^p|/r={prm['wa_p_over_r']:.4f} 1/s (min |W_a^p| {b.tangent_wind[0]:.2f} "
                f"m/s at {_fmt_where(wp_lo)}, over r={b.r[1]:g} m)"
            )
        else:
            a_txt = (
                f"|W_a^p|/r={prm['wa_p_over_r']:.4f} 1/s (max |W_a^p| {b.tangent_wind[1]:.2f} "
                f"m/s at {_fmt_where(wp_hi)}, over r={b.r[0]:g} m)"
            )
        k_lo = prm["K"] == b.steering_gain[0]
        k_at = k_pts["lo" if k_lo else "hi"]
        labels.append(
            f"{a_txt}, K={prm['K']:.3f} 1/(m s) ({'min' if k_lo else 'max'} at {_fmt_where(k_at)})"
        )
    return verts, labels


def certify_velocity_angle(
    params: SystemParams, meas: rb.BoxMeasurement, solver: str | None = None
) -> dict[str, Any]:
    """The velocity-angle controller's certificate (see the module docstring)."""
    rp = params.control.retraction
    verts, labels = velocity_angle_vertices_flown(params, meas)
    out = _summary(verts, labels, solver)
    out["gains"] = {"k_c": rp.gain, "k_theta": rp.k_theta}
    b = meas.velocity_angle_bounds()
    out["bounds"] = {
        "r": list(b.r),
        "tangent_wind": list(b.tangent_wind),
        "wa_p_over_r": list(b.tangent_wind_over_r),
        "K": list(b.steering_gain),
    }
    return out


# --------------------------------------------------------------------------------------------
# The certificate
# --------------------------------------------------------------------------------------------


def measurement_summary(meas: rb.BoxMeasurement) -> dict[str, Any]:
    """The measured bounds and where their extremes lie (plain numbers, JSON-ready)."""

    def ext(key: str) -> dict[str, Any]:
        lo, hi = meas.extremes(key)
        return {
            "min": float(getattr(lo, key)),
            "max": float(getattr(hi, key)),
            "min_at": _where(lo),
            "max_at": _where(hi),
        }

    vb = meas.velocity_angle_bounds()
    return {
        "grid": {
            "wind_speeds": list(meas.box.wind_speeds),
            "lengths": list(meas.lengths),
            "n_speeds": meas.box.n_speeds,
            "speeds": meas.box.speeds,
            "requested_speed_min": meas.box.requested_speed_min,
            "reel_in_speed_min": meas.box.reel_in_speed_min,
            "reel_in_speed_max": meas.box.reel_in_speed_max,
            "speed_tops": [list(t) for t in meas.speed_tops],
            "speed_ranges": [list(t) for t in meas.speed_ranges],
        },
        "n_points": len(meas.points),
        "missing": [list(t) for t in meas.missing],
        "reel_in_speeds": list(meas.reel_in_speeds),
        "rho": ext("rho"),
        "c_theta": ext("c_theta"),
        "c_hat": ext("c_hat"),
        "stiffness_ratio": ext("stiffness_ratio"),
        "phi_rel": ext("phi_rel"),
        "tangent_wind": ext("tangent_wind"),
        "apparent_wind": ext("apparent_wind"),
        "k_wing": ext("k_wing"),
        "k_inertia": ext("k_inertia"),
        "steering_gain": list(vb.steering_gain),
        "tangent_wind_over_r": list(vb.tangent_wind_over_r),
    }


def certify(
    params: SystemParams, box: rb.OperatingBox | None = None, solver: str | None = None
) -> dict[str, Any]:
    """Certificates of both retraction controllers with the gains ``params`` flies.

    Parameters
    ----------
    params : SystemParams
        The run's parameters (or a ground view); gains from ``control.retraction``.
    box : OperatingBox, optional
        The envelope (default :class:`~kite_gu.core.robust.OperatingBox`).
    solver : str, optional
        cvxpy SDP solver (default Clarabel, else SCS).

    Returns
    -------
    dict
        ``certified`` (both hold), ``controller`` (the one configured), ``measurement``
        (:func:`measurement_summary`), ``elevation`` and ``velocity_angle`` (each with
        ``feasible``, ``margin``, ``decay_rate`` [1/s], ``gains``, ``bounds`` (the intervals the
        vertices span), ``vertices`` with their parameters and ``spectral_abscissa`` [1/s],
        ``limiting``); JSON-ready.
    """
    meas = rb.measure_box(params, box)
    elev = certify_elevation(params, meas, solver)
    va = certify_velocity_angle(params, meas, solver)
    return {
        "certified": bool(elev["feasible"] and va["feasible"]),
        "controller": params.control.retraction.controller,
        "theta_ref": meas.theta_ref,
        "actuator": {
            "omega_cl": params.actuator.omega_cl,
            "zeta_cl": params.actuator.zeta_cl,
            "k_delta": params.actuator.k_delta,
        },
        "measurement": measurement_summary(meas),
        "elevation": elev,
        "velocity_angle": va,
    }


# --------------------------------------------------------------------------------------------
# Gain scans
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Text
# --------------------------------------------------------------------------------------------


def _yes(flag: bool) -> str:
    return "yes" if flag else "NO"


def format_report(cert: dict[str, Any]) -> str:
    """A readable table of :func:`certify`'s result."""
    m = cert["measurement"]
    g = m["grid"]
    e, va = cert["elevation"], cert["velocity_angle"]
    if g["speeds"] == "schedule":
        reel = (
            "reel-in at the speeds the schedule flies for requested {:g}-{:g} m/s (up to {} "
            "per point)".format(g["requested_speed_min"], g["reel_in_speed_max"], g["n_speeds"])
        )
    else:
        reel = "reel-in {:g} m/s up to min({:g} m/s, the schedule's limit), {} per point".format(
            g["reel_in_speed_min"], g["reel_in_speed_max"], g["n_speeds"]
        )
    lines = [
        "Robust stability of the retraction loops (eqn:QuadStabCrit)",
        "",
        "Box: wind at the wing {:g}-{:g} m/s ({} speeds), line {:g}-{:g} m ({} lengths), "
        "{} [speeds = {}]".format(
            g["wind_speeds"][0],
            g["wind_speeds"][-1],
            len(g["wind_speeds"]),
            g["lengths"][0],
            g["lengths"][-1],
            len(g["lengths"]),
            reel,
            g["speeds"],
        ),
        f"     static positions at theta_ref = {cert['theta_ref']:g} rad: {m['n_points']} "
        f"(grid points without one: {len(m['missing'])})",
        "",
    ]

    def ext(name: str, key: str, fmt: str = ".3f", unit: str = "") -> str:
        x = m[key]

        def at(w: dict[str, float]) -> str:
            return (
                f"W={w['wind_speed']:g}, r={w['r']:g}, v={w['reel_in_speed']:.2f}, "
                f"phi-phi_W={w['phi_rel']:.2f}"
            )

        return (
            f"  {name:<22} {x['min']:{fmt}} .. {x['max']:{fmt}} {unit:<11} "
            f"min at {at(x['min_at'])}; max at {at(x['max_at'])}"
        )

    lines += [
        "Measured on the nonlinear model (static positions):",
        ext("rho = C / C_hat", "rho"),
        ext("C [1/(m s^2)]", "c_theta", ".4f"),
        ext("C_hat [1/(m s^2)]", "c_hat", ".4f"),
        ext("stiffness / Prop. 1", "stiffness_ratio", ".2f"),
        ext("|W_a^p| [m/s]", "tangent_wind", ".2f"),
        ext("K, wing mass", "k_wing", ".3f", "[1/(m s)]"),
        ext("K, inertia m_i(r)", "k_inertia", ".3f", "[1/(m s)]"),
        "",
    ]
    rows = [("controller", "elevation", "velocity angle")]
    if e["schedule"] == "scheduled":
        eg = f"kappa = {e['gains']['kappa']}, kappa_i = {e['gains']['kappa_i']:g}"
        ebox = "rho {:.3f}..{:.3f}".format(m["rho"]["min"], m["rho"]["max"])
    else:
        eg = f"k = {e['gains']['k']} (fixed), kappa_i = {e['gains']['kappa_i']:g}"
        ebox = "C r from the equilibria"
    vg = f"K_c = {va['gains']['k_c']:g}, K_theta = {va['gains']['k_theta']:g}"
    vbox = "K {:.3f}..{:.3f}, |W_a^p|/r {:.4f}..{:.4f}".format(
        *m["steering_gain"], *m["tangent_wind_over_r"]
    )
    v_lo, v_hi = m["reel_in_speeds"]
    rbox = f"r {g['lengths'][0]:g}..{g['lengths'][-1]:g} m, v {v_lo:.2f}..{v_hi:.2f} m/s"
    rows += [
        (
            "flown",
            "yes" if cert["controller"] == "elevation" else "no",
            "yes" if cert["controller"] == "velocity_angle" else "no",
        ),
        ("gains", eg, vg),
        ("box", f"{rbox}, {ebox}", vbox),
        (
            "vertices / states",
            f"{e['n_vertices']} / {e['n_states']}",
            f"{va['n_vertices']} / {va['n_states']}",
        ),
        ("all vertices Hurwitz", _yes(e["all_hurwitz"]), _yes(va["all_hurwitz"])),
        (
            "max spectral abscissa",
            f"{max(e['spectral_abscissa']):.4f} 1/s",
            f"{max(va['spectral_abscissa']):.4f} 1/s",
        ),
        ("certified (feasible)", _yes(e["feasible"]), _yes(va["feasible"])),
        ("LMI margin t", f"{e['margin']:.3e}", f"{va['margin']:.3e}"),
        ("decay rate", f"{e['decay_rate']:.4f} 1/s", f"{va['decay_rate']:.4f} 1/s"),
    ]
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    for r in rows:
        lines.append(f"  {r[0]:<{w0}}  {r[1]:<{w1}}  {r[2]}")
    for name, c in (("elevation", e), ("velocity angle", va)):
        lines.append("")
        lines.append(f"{name}: limiting vertices ({c['limiting_reason']}):")
        for i in c["limiting"]:
            v = c["vertices"][i]
            lines.append(f"  #{i}: {v['label']}; abscissa {v['spectral_abscissa']:.4f} 1/s")
        if not c["limiting"]:
            lines.append("  (none singled out)")
    if "rho_floor" in e:
        f = e["rho_floor"]
        n_below = len(e["points_below_rho_floor"])
        lines += [
            "",
            f"elevation: certified down to rho = {f:.3f} with the rest of the box kept; "
            f"{n_below} of {m['n_points']} measured points lie below it",
        ]
        for w in e["points_below_rho_floor"][:8]:
            lines.append(
                f"  W={w['wind_speed']:g} m/s, r={w['r']:g} m, v={w['reel_in_speed']:.2f} m/s, "
                f"phi-phi_W={w['phi_rel']:.2f} rad: rho={w['rho']:.3f}"
            )
        if n_below > 8:
            lines.append(f"  ... and {n_below - 8} more")
    lines += ["", "elevation, two-axis linearization of the nonlinear model with the flown law:"]
    for key, what in (
        ("nonlinear_check", "feed-forward held"),
        ("nonlinear_check_feedforward", "feed-forward on the low-passed force"),
    ):
        if key not in e:
            continue
        nl = e[key]
        lines.append(
            f"  {what}: {nl['n_unstable']} of {nl['n_points']} points unstable, largest "
            f"abscissa {nl['max_spectral_abscissa']:.4f} 1/s at W={nl['at']['wind_speed']:g} m/s, "
            f"r={nl['at']['r']:g} m, v={nl['at']['reel_in_speed']:.2f} m/s"
        )
        if nl["unstable_at"]:
            winds = sorted({u["wind_speed"] for u in nl["unstable_at"]})
            lines.append(f"    unstable points at W = {', '.join(f'{x:g}' for x in winds)} m/s")
    lines += ["", f"both certificates hold: {_yes(cert['certified'])}"]
    return "\n".join(lines)
