"""Closed-loop matrices of the retraction controllers (package docstring, "Closed loops" and
"Scheduled elevation loop"): velocity angle, elevation with fixed gains (with the integral
too), the scheduled elevation loop, the LQ design at one operating point.
"""

from __future__ import annotations

import math

import numpy as np

from .. import design
from ..params import ActuatorParams

_ACT = ActuatorParams()


def velocity_angle_closed_loop(
    k_c: float,
    k_theta: float,
    K: float,
    wa_p: float,
    *,
    r: float,
    omega_cl: float = _ACT.omega_cl,
    zeta_cl: float = _ACT.zeta_cl,
    k_delta: float = _ACT.k_delta,
) -> np.ndarray:
    """``A_cl`` of ``eqn:Lin_CL_Sys``, state ``[dtheta, dgamma_r, delta_m, delta_m_dot]``.

    ``k_c`` [m/rad] and ``k_theta`` [-] are the gains of ``eqn:VelocityAngleCtrlLaw`` and
    ``eqn:GA_Ref_Retract``, ``K`` [1/(m s)] the steering gain (``eqn:GammaDotLawCoeffs1``, > 0),
    ``wa_p`` [m/s] the tangent-plane apparent wind ``|W_a^p|`` and ``r`` [m] the line length
    (keyword-only: the matrix holds ``|W_a^p| / r``). Signs as printed, which agree with the
    derivation (package docstring).
    """
    a = wa_p / r
    w2 = omega_cl**2
    return np.array(
        [
            [k_theta * a, -a, 0.0, 0.0],
            [k_theta**2 * a, -k_theta * a, -K * k_delta, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, k_c * w2, -w2, -2.0 * zeta_cl * omega_cl],
        ]
    )


def elevation_closed_loop(
    k1: float,
    k2: float,
    r: float,
    r_dot: float,
    c_theta: float,
    theta_ref: float,
    omega_cl: float = _ACT.omega_cl,
    zeta_cl: float = _ACT.zeta_cl,
    k_delta: float = _ACT.k_delta,
    g: float = 9.81,
    input_sign: float = 1.0,
) -> np.ndarray:
    """``A_cl`` of ``eqn:Lin_CL_Sys_Pos``, state ``[dtheta, dtheta_dot, delta_m, delta_m_dot]``.

    ``delta_ref = -[k1, k2] [dtheta, dtheta_dot]`` (``eqn:K_statefeedback``), ``c_theta`` the gain
    ``C`` of ``eqn:C_gain`` (> 0), ``r_dot < 0`` when reeling in. ``input_sign = +1`` (default)
    is the input column derived from Proposition 1 (``A_cl[1, 2] = +C K_delta``), ``-1`` the
    printed one (``-C K_delta``).
    """
    w2 = omega_cl**2
    return np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [g * math.sin(theta_ref) / r, -2.0 * r_dot / r, input_sign * c_theta * k_delta, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-w2 * k1, -w2 * k2, -w2, -2.0 * zeta_cl * omega_cl],
        ]
    )


def lq_design_at(
    theta_ref: float,
    r: float,
    r_dot: float,
    c_theta: float,
    g: float = 9.81,
    input_sign: float = 1.0,
) -> np.ndarray:
    """LQ gains ``[k1, k2]`` (identity weights, as in the paper) of ``delta_ref = -K_SF x'`` on
    ``eqn:UncertainLinSystem`` at one operating point (:func:`design.elevation_model`,
    :func:`design.lqr`)."""
    a, b = design.elevation_model(theta_ref, r, r_dot, c_theta, g=g, input_sign=input_sign)
    return design.lqr(a, b).ravel()


def spectral_abscissa(a: np.ndarray) -> float:
    """Largest real part of the eigenvalues of ``a`` (< 0: Hurwitz)."""
    return float(np.max(np.linalg.eigvals(a).real))


def scheduled_elevation_closed_loop(
    kappa1: float,
    kappa2: float,
    inv_r: float,
    r_dot_over_r: float,
    rho: float,
    theta_ref: float,
    *,
    kappa_i: float | None = None,
    omega_cl: float = _ACT.omega_cl,
    zeta_cl: float = _ACT.zeta_cl,
    k_delta: float = _ACT.k_delta,
    g: float = 9.81,
) -> np.ndarray:
    """``A_cl`` of the scheduled elevation loop in the normalized input ``u = C_hat delta``.

    State ``[dtheta, dtheta_dot, u_m, u_m_dot]`` (``dtheta = theta_ref - theta``,
    ``dtheta_dot = -theta_dot``, ``u_m = C_hat delta_m``), plus ``u_I = C_hat delta_I`` when
    ``kappa_i`` is given (``None``: no integrator state; ``0.0`` keeps the state with zero
    gain). Package docstring, section "Scheduled elevation loop".

    Parameters
    ----------
    kappa1, kappa2 : float
        Normalized gains ``kappa = C_hat K`` [1/s^2], [1/s] (``u_ref = u_I - kappa x'``).
    inv_r : float
        Inverse line length ``1/r`` [1/m].
    r_dot_over_r : float
        ``r_dot / r`` [1/s] (``< 0`` reeling in).
    rho : float
        ``C / C_hat`` [-]: true plant gain over the measured one.
    theta_ref : float
        Elevation reference [rad].
    kappa_i : float or None
        Normalized integral gain [1/s^3] of ``u_I' = -kappa_i dtheta``.
    omega_cl, zeta_cl, k_delta : float
        Actuator loop ``eqn:Actuation_dyn`` [rad/s], [-] and ``K_delta`` [-].
    g : float
        Gravitational acceleration [m/s^2].

    Returns
    -------
    numpy.ndarray
        ``(4, 4)`` or ``(5, 5)`` closed-loop matrix [1/s per state unit].
    """
    n = 4 if kappa_i is None else 5
    w2 = omega_cl**2
    a = np.zeros((n, n))
    a[0, 1] = 1.0
    a[1, 0] = g * math.sin(theta_ref) * inv_r
    a[1, 1] = -2.0 * r_dot_over_r
    a[1, 2] = rho * k_delta
    a[2, 3] = 1.0
    a[3, :4] = (-w2 * kappa1, -w2 * kappa2, -w2, -2.0 * zeta_cl * omega_cl)
    if kappa_i is not None:
        a[3, 4] = w2
        a[4, 0] = -kappa_i
    return a


def elevation_closed_loop_integral(
    k1: float,
    k2: float,
    r: float,
    r_dot: float,
    c_theta: float,
    theta_ref: float,
    ki_over_c_hat: float,
    *,
    omega_cl: float = _ACT.omega_cl,
    zeta_cl: float = _ACT.zeta_cl,
    k_delta: float = _ACT.k_delta,
    g: float = 9.81,
) -> np.ndarray:
    """:func:`elevation_closed_loop` (fixed gains, ``input_sign = +1``) with the integral
    ``delta_I' = -(kappa_i / C_hat) dtheta`` as a fifth state ``delta_I`` [m].

    ``ki_over_c_hat`` is ``kappa_i / C_hat`` [m/(rad s)]: the integral is normalized by the
    measured plant gain with either schedule (:class:`control.ElevationDesign`).
    """
    base = elevation_closed_loop(
        k1, k2, r, r_dot, c_theta, theta_ref, omega_cl, zeta_cl, k_delta, g, input_sign=1.0
    )
    a = np.zeros((5, 5))
    a[:4, :4] = base
    a[3, 4] = omega_cl**2
    a[4, 0] = -ki_over_c_hat
    return a
