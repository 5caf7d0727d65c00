"""Vertex matrices of the closed loops over their uncertain coordinates (package docstring,
"Vertices").
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..params import ActuatorParams
from .bounds import ScheduledBounds, UncertaintyBounds, _check_interval
from .loops import (
    elevation_closed_loop,
    elevation_closed_loop_integral,
    scheduled_elevation_closed_loop,
    velocity_angle_closed_loop,
)


@dataclass(frozen=True)
class Vertices:
    """Vertex matrices and the parameter values (named) at which each was evaluated."""

    matrices: tuple[np.ndarray, ...]
    params: tuple[dict[str, float], ...]


def velocity_angle_vertices(
    k_c: float,
    k_theta: float,
    bounds: UncertaintyBounds,
    actuator: ActuatorParams | None = None,
) -> Vertices:
    """The 4 vertices of ``eqn:Lin_CL_Sys`` over ``(|W_a^p| / r, K)`` (package docstring)."""
    act = ActuatorParams() if actuator is None else actuator
    mats, pars = [], []
    for a, K in itertools.product(bounds.tangent_wind_over_r, bounds.steering_gain):
        mats.append(
            velocity_angle_closed_loop(
                k_c,
                k_theta,
                K,
                a,
                r=1.0,
                omega_cl=act.omega_cl,
                zeta_cl=act.zeta_cl,
                k_delta=act.k_delta,
            )
        )
        pars.append({"wa_p_over_r": a, "K": K})
    return Vertices(tuple(mats), tuple(pars))


def elevation_vertices(
    k1: float,
    k2: float,
    bounds: UncertaintyBounds,
    actuator: ActuatorParams | None = None,
    input_sign: float = 1.0,
    coords: str = "scaled",
) -> Vertices:
    """The 8 vertices of ``eqn:Lin_CL_Sys_Pos`` (``coords`` ``"scaled"`` or ``"box"``, see the
    package docstring)."""
    act = ActuatorParams() if actuator is None else actuator
    if coords == "scaled":
        corners = [
            (r, rd, cr / r) for r, rd, cr in itertools.product(bounds.r, bounds.r_dot, bounds.c_r)
        ]
    elif coords == "box":
        # independent intervals of 1/r, r_dot/r, C; evaluate A_cl with r = 1/inv_r and
        # r_dot = (r_dot/r) * r so that its entries take the corner values
        inv_r = (1.0 / bounds.r[1], 1.0 / bounds.r[0])
        rd_over_r = (bounds.r_dot[0] / bounds.r[0], bounds.r_dot[1] / bounds.r[1])
        corners = [
            (1.0 / ir, q / ir, c)
            for ir, q, c in itertools.product(inv_r, rd_over_r, bounds.c_theta)
        ]
    else:
        raise ValueError(f"coords: expected 'scaled' or 'box', got {coords!r}")
    mats, pars = [], []
    for r, rd, c in corners:
        mats.append(
            elevation_closed_loop(
                k1,
                k2,
                r,
                rd,
                c,
                bounds.theta_ref,
                omega_cl=act.omega_cl,
                zeta_cl=act.zeta_cl,
                k_delta=act.k_delta,
                g=bounds.g,
                input_sign=input_sign,
            )
        )
        pars.append({"inv_r": 1.0 / r, "r_dot_over_r": rd / r, "c_theta": c})
    return Vertices(tuple(mats), tuple(pars))


def scheduled_elevation_vertices(
    kappa1: float,
    kappa2: float,
    bounds: ScheduledBounds,
    actuator: ActuatorParams | None = None,
    kappa_i: float | None = None,
) -> Vertices:
    """The 8 vertices of :func:`scheduled_elevation_closed_loop` over ``(1/r, r_dot/r, rho)``:
    the corners of the box ``r x r_dot x rho`` mapped to these coordinates (package docstring).
    Each parameter record holds ``r``, ``r_dot``, ``rho`` and the coordinates."""
    _check_interval("r", *bounds.r)
    _check_interval("r_dot", *bounds.r_dot)
    _check_interval("rho", *bounds.rho)
    act = ActuatorParams() if actuator is None else actuator
    mats, pars = [], []
    for r, rd, rho in itertools.product(bounds.r, bounds.r_dot, bounds.rho):
        mats.append(
            scheduled_elevation_closed_loop(
                kappa1,
                kappa2,
                1.0 / r,
                rd / r,
                rho,
                bounds.theta_ref,
                kappa_i=kappa_i,
                omega_cl=act.omega_cl,
                zeta_cl=act.zeta_cl,
                k_delta=act.k_delta,
                g=bounds.g,
            )
        )
        pars.append({"r": r, "r_dot": rd, "rho": rho, "inv_r": 1.0 / r, "r_dot_over_r": rd / r})
    return Vertices(tuple(mats), tuple(pars))


def fixed_elevation_vertices(
    k1: float,
    k2: float,
    r: tuple[float, float],
    r_dot: tuple[float, float],
    c_r: tuple[float, float],
    theta_ref: float,
    *,
    actuator: ActuatorParams | None = None,
    g: float = 9.81,
    kappa_i: float | None = None,
    c_hat: tuple[float, float] | None = None,
) -> Vertices:
    """Vertices of the fixed-gain elevation loop (``input_sign = +1``) in the ``"scaled"``
    coordinates: corners of ``r x r_dot x c_r`` (``C = c_r / r``), 8 vertices.

    With ``kappa_i`` the integral state is added and ``1 / C_hat`` (``c_hat`` its interval
    [1/(m s^2)]) is a fourth, independent coordinate: ``A_cl`` is affine in it, so the hull of
    the product of the 8 points with the 2 ends of ``1 / C_hat`` covers the set (16 vertices).
    """
    act = ActuatorParams() if actuator is None else actuator
    kw = {"omega_cl": act.omega_cl, "zeta_cl": act.zeta_cl, "k_delta": act.k_delta, "g": g}
    mats, pars = [], []
    for rr, rd, cr in itertools.product(r, r_dot, c_r):
        base = {"r": rr, "r_dot": rd, "c_r": cr, "c_theta": cr / rr}
        if kappa_i is None:
            mats.append(elevation_closed_loop(k1, k2, rr, rd, cr / rr, theta_ref, **kw))
            pars.append(base)
            continue
        if c_hat is None:
            raise ValueError("kappa_i needs the interval of C_hat")
        for ch in c_hat:
            mats.append(
                elevation_closed_loop_integral(
                    k1, k2, rr, rd, cr / rr, theta_ref, kappa_i / ch, **kw
                )
            )
            pars.append({**base, "c_hat": ch})
    return Vertices(tuple(mats), tuple(pars))
