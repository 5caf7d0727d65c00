"""Both certificates of the retraction loops a run flies over one measured operating box
(:func:`certify`), with the summary of that measurement (:func:`measurement_summary`).
"""

from __future__ import annotations

from typing import Any

from .. import robust as rb
from ..params import SystemParams
from .elevation import certify_elevation
from .summary import _where
from .velocity_angle import certify_velocity_angle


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
