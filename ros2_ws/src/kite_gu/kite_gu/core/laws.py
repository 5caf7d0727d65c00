"""Control-oriented relations of the paper: velocity angles, steering gains, traction force.

Pure functions of their arguments (SI units, radians); each cites the equation it implements.
"""

from __future__ import annotations

import math


def velocity_angle(theta: float, theta_dot: float, phi_dot: float) -> float:
    """Velocity angle ``gamma`` (``eqn:Gamma``), four-quadrant, in ``(-pi, pi]`` [rad].

    ``gamma = 0``: moving towards the zenith; ``+pi/2``: towards local east (+phi).
    """
    return math.atan2(math.cos(theta) * phi_dot, theta_dot)


def regularized_velocity_angle(
    theta: float, phi: float, theta_dot: float, phi_dot: float, phi_w: float, c: float
) -> float:
    """Regularized velocity angle ``gamma_r`` (``eqn:Gamma_reg``) [rad], with ``c > 0`` [1/s]
    (about ``W0 / r``). At rest at the left border (``phi - phi_W = pi/2``) it is ``pi/2``."""
    d = phi - phi_w
    return math.atan2(
        math.cos(theta) * phi_dot + c * math.sin(d), theta_dot + c * math.sin(theta) * math.cos(d)
    )


def steering_gain(
    rho: float, c_l: float, area: float, apparent_wind: float, mass: float, span: float, e_eq: float
) -> float:
    """Gain ``K`` of ``gamma_dot = K delta + T`` (``eqn:GammaDotLawCoeffs1``) [1/(m s)]."""
    return rho * c_l * area * apparent_wind / (2.0 * mass * span) * (1.0 + 1.0 / e_eq**2) ** 2


def steering_offset(
    g: float, theta: float, gamma: float, apparent_wind: float, phi_dot: float
) -> float:
    """Term ``T`` of ``gamma_dot = K delta + T`` (``eqn:GammaDotLawCoeffs2``) [rad/s]."""
    return g * math.cos(theta) * math.sin(gamma) / apparent_wind + math.sin(theta) * phi_dot


def elevation_gain(
    rho: float,
    area: float,
    c_l: float,
    r: float,
    mass: float,
    span: float,
    e_eq: float,
    w0: float,
    phi_rel: float,
    apparent_wind: float,
) -> float:
    """Gain ``C`` of ``theta_ddot = -C delta - (g cos(theta) + 2 theta_dot r_dot)/r``
    (Proposition 1, ``eqn:C_gain``) [1/(m s^2)]; ``phi_rel = phi - phi_W``."""
    return (
        rho
        * area
        * c_l
        / (2.0 * r * mass * span)
        * (1.0 + 1.0 / e_eq**2)
        * w0
        * math.sin(phi_rel)
        * apparent_wind
    )


def traction_coefficient(rho: float, area: float, c_l: float, e_eq: float) -> float:
    """``Ccal`` of the traction force model ``F_c = Ccal |W_a^r|^2`` (``eqn:CWTFmodel``)
    [kg/m]."""
    return 0.5 * rho * area * c_l * e_eq**2 * (1.0 + 1.0 / e_eq**2) ** 1.5


def traction_force(ccal: float, wind_radial: float, r_dot: float) -> float:
    """Traction force model ``Ccal (W^r - r_dot)^2`` (``eqn:CWTFmodel``) [N]."""
    return ccal * (wind_radial - r_dot) ** 2


def loyd_optimum(ccal: float, wind_radial: float) -> tuple[float, float, float]:
    """Loyd's optimum: reel-out speed ``W^r/3`` [m/s], force ``4/9 Ccal W^r^2`` [N] and power
    ``4/27 Ccal W^r^3`` [W]."""
    return (
        wind_radial / 3.0,
        4.0 / 9.0 * ccal * wind_radial**2,
        4.0 / 27.0 * ccal * wind_radial**3,
    )


def line_mass(n_lines: int, density: float, diameter: float, r: float) -> float:
    """Mass of ``n_lines`` straight lines of length ``r`` [m] (``tab:system_params``) [kg]."""
    return n_lines * density * math.pi * diameter * diameter / 4.0 * r


def measured_elevation_gain(
    line_force: float,
    theta: float,
    r: float,
    inertia_mass: float,
    gravity_mass: float,
    span: float,
    g: float = 9.81,
) -> float:
    """Gain ``C`` of Proposition 1 (``eqn:C_gain``) with the aerodynamic load measured by the
    load cell instead of computed from the wind [1/(m s^2)].

    Near the border the aerodynamic force is nearly radial: it carries the line force ``F`` and
    the radial share of the weight, ``0.5 rho A C_L |W_a|^2 sqrt(1 + 1/E_eq^2) = F + m_g g
    sin(theta)``; and a wing aligned with the apparent wind sees ``W0 sin(phi) = |W_a| cos(Delta
    alpha)`` with ``tan(Delta alpha) = 1/E_eq`` (``eqn:APP_LoverDEq``). In ``eqn:C_gain`` the two
    factors of ``sqrt(1 + 1/E_eq^2)`` cancel::

        C = (F + m_g g sin(theta)) / (r m_i d_s)

    ``inertia_mass`` ``m_i`` is the mass of ``eqn:THdd_dyn`` (wing plus the lines' share),
    ``gravity_mass`` ``m_g`` the mass whose weight the wing carries. Neither the wind speed nor
    its direction enters: only the line force, the elevation and the line length, all measured.
    """
    return (max(line_force, 0.0) + gravity_mass * g * math.sin(theta)) / (r * inertia_mass * span)


def load_feedforward(
    line_force: float, theta: float, gravity_mass: float, span: float, g: float = 9.81
) -> float:
    """Steering that holds a static wing at elevation ``theta`` [rad] (left side) from the
    measured line force ``F`` [N] [m].

    Proposition 1 (``eqn:TH_dyn_approx``) at rest, ``0 = -C delta - g' cos(theta) / r`` with the
    gravity term of the model ``g' = m_g g / m_i`` and ``C`` of
    :func:`measured_elevation_gain`::

        delta_eq = -d_s m_g g cos(theta) / (F + m_g g sin(theta))

    The roll tilts the lift so that its tangential part carries the weight's tangential part;
    it is independent of the line length and of the wind, which enter only through ``F``.
    """
    w = gravity_mass * g
    return -span * w * math.cos(theta) / (max(line_force, 0.0) + w * math.sin(theta))
