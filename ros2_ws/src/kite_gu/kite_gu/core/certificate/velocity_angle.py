"""The velocity-angle loop's certificate as flown (``eqn:Lin_CL_Sys``): its 4 vertices over the
measured ``(|W_a^p| / r, K)`` with ``K_c = retraction.gain`` and ``K_theta = retraction.k_theta``.
"""

from __future__ import annotations

from typing import Any

from .. import robust as rb
from ..params import SystemParams
from .summary import _fmt_where, _summary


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
    """The velocity-angle controller's certificate (see :mod:`kite_gu.core.certificate`)."""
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
