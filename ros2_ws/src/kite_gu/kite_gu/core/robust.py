"""Robust (quadratic) stability of the two retraction controllers.

The paper checks robust stability of each retraction controller with a common quadratic
Lyapunov function over the vertices of its uncertain parameters (``eqn:QuadStabCrit``):
find ``P = P^T > 0`` with ``A_cl(Theta^i)^T P + P A_cl(Theta^i) < 0`` for every vertex.
This module builds the closed-loop matrices, the vertices, the default uncertainty bounds
(from the paper's operating ranges) and solves the LMI with cvxpy.

Closed loops
------------
*Velocity-angle controller* (``ssec:Velocity_Angle_Based_Retraction``), state
``x = [dtheta, dgamma_r, delta_m, delta_m_dot]`` with ``dtheta = theta_ref - theta`` and
``dgamma_r = gamma_ref - gamma_r`` (``eqn:Lin_CL_Sys``). Derivation with ``a = |W_a^p| / r``:
``theta_dot = a (pi/2 - gamma_r)`` (``eqn:TH_dyn_smpl``) and ``gamma_ref = K_theta dtheta + pi/2``
(``eqn:GA_Ref_Retract``) give ``pi/2 - gamma_r = dgamma_r - K_theta dtheta``, so
``dtheta_dot = a K_theta dtheta - a dgamma_r``; ``dgamma_r_dot = K_theta dtheta_dot - gamma_dot``
with ``gamma_dot = K K_delta delta_m + T`` (``eqn:GammaDotLaw``, ``K > 0``) gives row 2
``[a K_theta^2, -a K_theta, -K K_delta, 0]``; row 4 is the actuator loop ``eqn:Actuation_dyn`` with
``delta_ref = K_c dgamma_r`` (``eqn:VelocityAngleCtrlLaw``). This is exactly the printed matrix: no
sign discrepancy. (Two remarks: ``eqn:TH_dyn_smpl`` uses ``gamma``, identified with ``gamma_r``
at rest; the ``(dtheta, dgamma_r)`` block is nilpotent (rank 1, zero trace), so all damping of the
outer loop comes through the steering path ``K K_c``; the saturation of ``gamma_ref`` and the
offset ``T`` are left out, ``T`` goes into the paper's ``w``.)

*Elevation controller* (``ssec:Elevation_Dynamics_Based_Retraction``), state
``x'' = [dtheta, dtheta_dot, delta_m, delta_m_dot]`` with ``dtheta = theta_ref - theta`` and
``dtheta_dot = -theta_dot`` (``eqn:Lin_CL_Sys_Pos``). Proposition 1 (``eqn:TH_dyn_approx``),
``theta_ddot = -C delta - (g cos(theta) + 2 theta_dot r_dot) / r`` with ``C > 0``, gives
``d/dt(-theta_dot) = +C K_delta delta_m + (g sin(theta_ref) / r) dtheta - (2 r_dot / r)(-theta_dot)
+ const``: the input column is ``+C`` in these coordinates, while ``eqn:UncertainLinSystem`` and
``eqn:Lin_CL_Sys_Pos`` print ``-C``. The matrices here take ``input_sign`` (``+1``: derived from
Proposition 1, the default; ``-1``: as printed), ``A_cl[1, 2] = input_sign C K_delta``. Row 4 is
``[-w^2 k1, -w^2 k2, -w^2, -2 zeta w]`` from ``z = delta_ref = -K_SF x'`` (``eqn:K_statefeedback``).
The paper's negative gains ``[-1.4, -4.6]`` (``tab:control_params_Ctrl``) stabilize the printed
sign; with the derived sign the stabilizing gains are ``[+1.4, +4.6]``. The same sign follows from
the paper's own discussion (``eqn:THdd_dyn_smpl``: ``theta_ddot = -(a K) delta - ...`` with
``K > 0``), so the consistent convention is ``input_sign = +1`` together with the velocity-angle
law's ``K > 0``.

Vertices
--------
``A_cl`` must be affine in the uncertain coordinates for the vertex test to cover the convex hull.

* Velocity angle: the paper's ``Theta = [K, |W_a^p|]`` enters through ``K`` and ``a = |W_a^p| / r``
  only, and ``A_cl`` is affine (linear) in ``(a, K)``; ``r`` is uncertain too (50-150 m), so
  the coordinates are ``(a, K)`` with ``a`` in ``[|W_a^p|_min / r_max, |W_a^p|_max / r_min]``:
  4 vertices, exact for independent bounds.
* Elevation: the paper's ``Theta = [r, r_dot, C]`` enters through ``g sin(theta_ref) / r``,
  ``-2 r_dot / r`` and ``C``; ``A_cl`` is not affine in ``r`` but it is affine in the derived
  coordinates ``(1/r, r_dot/r, C)``. Two vertex sets (``coords``):

  - ``"scaled"`` (default): ``C = c_r / r`` where ``c_r = C r`` is the nearly length-independent
    part of ``eqn:C_gain`` (the paper: "remains roughly constant during the retraction"). With
    independent boxes on ``(r, r_dot, c_r)`` the image in ``(1/r, r_dot/r, C)`` is, for each
    ``1/r``, the box ``(1/r) [r_dot, c_r]``; since ``(l1 + l2 = 1)``
    ``(l1 s1 + l2 s2) v = l1 (s1 v) + l2 (s2 v)``, the set lies in the convex hull of the 8
    points ``(1/r_i, r_dot_j / r_i, c_r,k / r_i)``, i.e. ``A_cl`` evaluated at the 8 corners of
    the ``(r, r_dot, c_r)`` box. This keeps the physical coupling ``C ~ 1/r``.
  - ``"box"``: independent intervals on ``1/r``, ``r_dot/r`` and ``C`` (``C`` in
    ``[c_r,min / r_max, c_r,max / r_min]``): also 8 vertices, but it admits the non-physical
    combination "shortest line with the gain of the longest line" and is far more conservative.

Default bounds
--------------
:class:`RetractionUncertainty` (a settings record): ``r`` 50-150 m (``tab:system_params``),
reel-in speed 0.5-4 m/s (``r_dot < 0``), ``W0`` 4.5-8 m/s, ``C_L`` 0.6-0.85, ``E_eq`` 3-5, and the
wing within ``phi_offset_max = 0.3 rad`` of the border ``phi - phi_W = pi/2`` (``sin(phi - phi_W)``
in ``[cos(phi_offset_max), 1]``). A static wing at the border sees the wind tangentially and the
reel-in speed radially, so ``|W_a| = sqrt(W0^2 + r_dot^2)`` and ``|W_a^p| = W0 sin(phi - phi_W)``
(the paper's ``W_a^p ~ W0 sin(phi)``). ``K`` (``eqn:GammaDotLawCoeffs1``) and ``c_r = C r``
(``eqn:C_gain``) are monotone in every one of these, so their bounds are the extreme corners
(computed with :mod:`kite_gu.core.laws`); the correlation of ``K`` with ``|W_a^p|`` and of ``c_r``
with ``r_dot`` is dropped (conservative).

Result that shaped the defaults: the velocity-angle gains (0.28, -2.5) pass even for
``W0`` 3-8 m/s and ``C_L`` 0.5-0.85, but the elevation gains (1.4, 4.6) do not. Their weakest
vertex is the longest line with the lowest ``c_r``, where the stiffness ``C k1`` barely exceeds
the gravity term ``g sin(theta_ref) / r`` (``C r k1 > g sin(theta_ref)`` is necessary). With
``W0`` below about 3.46 m/s some vertices are not even Hurwitz; between about 3.46 and 4.21 m/s
(``c_r,min`` below about 8.7) every vertex is Hurwitz but no common ``P`` exists (the vertices
"r = 50 m, highest C" and "r = 150 m, lowest C" already have none). The lower wind bound is
therefore 4.5 m/s (the paper's experiments: 4.6-5 m/s); lower winds need gain scheduling or
other gains, and :func:`bounds_from_ranges` takes any ranges.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import matrix_balance

from . import design, laws
from .params import (
    PAPER_CTRL,
    PAPER_SYS,
    ActuatorParams,
    EnvironmentParams,
    WingParams,
    param,
    record,
)

_ACT = ActuatorParams()

# --------------------------------------------------------------------------------------------
# Closed-loop matrices
# --------------------------------------------------------------------------------------------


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
    derivation (module docstring).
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


# --------------------------------------------------------------------------------------------
# Uncertainty bounds
# --------------------------------------------------------------------------------------------


@record
class RetractionUncertainty:
    """Operating ranges of the retraction phase from which the vertex bounds are derived."""

    r_min: float = param(50.0, "m", "shortest line length", 0.0, lo_open=True, source=PAPER_SYS)
    r_max: float = param(150.0, "m", "longest line length", 0.0, lo_open=True, source=PAPER_SYS)
    reel_in_speed_min: float = param(
        0.5,
        "m/s",
        "slowest reel-in speed |r_dot| (r_dot = -speed)",
        0.0,
        source="chosen: a slow reel-in, below the paper's sweep (fig:TrackErr_PwrCycles_Rdot)",
    )
    reel_in_speed_max: float = param(
        4.0,
        "m/s",
        "fastest reel-in speed |r_dot|",
        0.0,
        source="chosen: upper end of the paper's reel-in speeds (2.5 m/s nominal)",
    )
    wind_speed_min: float = param(
        4.5,
        "m/s",
        "lowest wind speed W0",
        0.0,
        lo_open=True,
        source="chosen: paper's experiments 4.6-5 m/s; below about 4.2 m/s the table's elevation "
        "gains are not quadratically stable over r = 50-150 m (module docstring)",
    )
    wind_speed_max: float = param(
        8.0, "m/s", "highest wind speed W0", 0.0, lo_open=True, source="chosen (paper: 3-6 m/s)"
    )
    lift_coefficient_min: float = param(
        0.6,
        "-",
        "lowest lift coefficient C_L in retraction",
        0.0,
        lo_open=True,
        source="chosen around the paper's fit C_L = 0.8 and the aero table near 10-14 deg",
    )
    lift_coefficient_max: float = param(
        0.85, "-", "highest lift coefficient C_L", 0.0, lo_open=True, source="chosen"
    )
    efficiency_min: float = param(
        3.0,
        "-",
        "lowest equivalent efficiency E_eq",
        0.0,
        lo_open=True,
        source="chosen around the paper's fits E_eq = 3.2-3.7",
    )
    efficiency_max: float = param(
        5.0, "-", "highest equivalent efficiency E_eq", 0.0, lo_open=True, source="chosen"
    )
    phi_offset_max: float = param(
        0.3,
        "rad",
        "largest |phi - phi_W - pi/2| of the wing around the border of the wind window",
        0.0,
        math.pi / 2,
        hi_open=True,
        source="chosen: the wing passes the GU slightly upwind while reeling in (sec:results)",
    )
    theta_ref: float = param(
        1.0,
        "rad",
        "elevation reference",
        0.0,
        math.pi / 2,
        lo_open=True,
        hi_open=True,
        source=PAPER_CTRL,
    )


def _check_interval(name: str, lo: float, hi: float) -> None:
    if not lo <= hi:
        raise ValueError(f"{name}: lower bound {lo} is above the upper bound {hi}")


@dataclass(frozen=True)
class UncertaintyBounds:
    """Intervals ``(lo, hi)`` of the uncertain quantities (SI units)."""

    r: tuple[float, float]
    r_dot: tuple[float, float]  # negative when reeling in
    apparent_wind: tuple[float, float]  # |W_a|
    tangent_wind: tuple[float, float]  # |W_a^p|
    steering_gain: tuple[float, float]  # K of eqn:GammaDotLawCoeffs1 [1/(m s)]
    c_r: tuple[float, float]  # C r of eqn:C_gain [m/s^2 per m of delta]
    theta_ref: float = 1.0
    g: float = 9.81

    @property
    def c_theta(self) -> tuple[float, float]:
        """Interval of ``C`` over all line lengths (``c_r / r``), used by ``coords="box"``."""
        return (self.c_r[0] / self.r[1], self.c_r[1] / self.r[0])

    @property
    def tangent_wind_over_r(self) -> tuple[float, float]:
        """Interval of ``|W_a^p| / r``."""
        return (self.tangent_wind[0] / self.r[1], self.tangent_wind[1] / self.r[0])


def bounds_from_ranges(
    ranges: RetractionUncertainty | None = None,
    wing: WingParams | None = None,
    env: EnvironmentParams | None = None,
) -> UncertaintyBounds:
    """Bounds of ``K``, ``C r``, ``|W_a|``, ``|W_a^p|`` from the operating ranges (defaults:
    :class:`RetractionUncertainty`, the table's wing ``A = 9, d_s = 2.7, m = 2.45`` and
    ``rho = 1.2``). All gains are monotone in each range, so the extreme corners bound them."""
    u = RetractionUncertainty() if ranges is None else ranges
    wing = WingParams() if wing is None else wing
    env = EnvironmentParams() if env is None else env
    _check_interval("r", u.r_min, u.r_max)
    _check_interval("reel_in_speed", u.reel_in_speed_min, u.reel_in_speed_max)
    _check_interval("wind_speed", u.wind_speed_min, u.wind_speed_max)
    _check_interval("lift_coefficient", u.lift_coefficient_min, u.lift_coefficient_max)
    _check_interval("efficiency", u.efficiency_min, u.efficiency_max)
    sin_lo = math.cos(u.phi_offset_max)
    wa = (
        math.hypot(u.wind_speed_min, u.reel_in_speed_min),
        math.hypot(u.wind_speed_max, u.reel_in_speed_max),
    )
    wp = (u.wind_speed_min * sin_lo, u.wind_speed_max)

    def k_of(c_l: float, w_a: float, e_eq: float) -> float:
        rho, area, mass, span = env.air_density, wing.area, wing.mass, wing.span
        return laws.steering_gain(rho, c_l, area, w_a, mass, span, e_eq)

    def cr_of(c_l: float, e_eq: float, w0: float, s: float, w_a: float) -> float:
        # r = 1 m: C r of eqn:C_gain; phi_rel with sin(phi_rel) = s
        return laws.elevation_gain(
            env.air_density, wing.area, c_l, 1.0, wing.mass, wing.span, e_eq, w0, math.asin(s), w_a
        )

    return UncertaintyBounds(
        r=(u.r_min, u.r_max),
        r_dot=(-u.reel_in_speed_max, -u.reel_in_speed_min),
        apparent_wind=wa,
        tangent_wind=wp,
        steering_gain=(
            k_of(u.lift_coefficient_min, wa[0], u.efficiency_max),
            k_of(u.lift_coefficient_max, wa[1], u.efficiency_min),
        ),
        c_r=(
            cr_of(u.lift_coefficient_min, u.efficiency_max, u.wind_speed_min, sin_lo, wa[0]),
            cr_of(u.lift_coefficient_max, u.efficiency_min, u.wind_speed_max, 1.0, wa[1]),
        ),
        theta_ref=u.theta_ref,
        g=env.gravity,
    )


# --------------------------------------------------------------------------------------------
# Vertices
# --------------------------------------------------------------------------------------------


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
    """The 4 vertices of ``eqn:Lin_CL_Sys`` over ``(|W_a^p| / r, K)`` (module docstring)."""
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
    module docstring)."""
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


# --------------------------------------------------------------------------------------------
# LMI (eqn:QuadStabCrit)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LmiResult:
    """Outcome of the common-Lyapunov test.

    ``feasible`` needs the solver to succeed with ``margin > tol`` *and* the returned ``P`` to
    pass a numpy check in the original coordinates (``P`` positive definite, every
    ``A_i^T P + P A_i`` negative definite), so it does not rest on the solver status alone.
    ``margin`` is the optimal ``t`` of ``t I <= P' <= I``, ``A_i'^T P' + P' A_i' <= -t I`` in the
    balanced coordinates (``A' = T^-1 A T``, ``P = T^-T P' T^-1``); ``lyapunov_max_eig[i]`` is
    the largest eigenvalue of ``A_i^T P + P A_i`` (original coordinates, ``P`` as returned).
    """

    feasible: bool
    P: np.ndarray | None
    margin: float
    lyapunov_max_eig: tuple[float, ...]
    p_min_eig: float
    status: str
    solver: str
    spectral_abscissa: tuple[float, ...]
    all_hurwitz: bool
    scaling: np.ndarray = field(repr=False)


def _lyapunov_max_eigs(mats: Sequence[np.ndarray], p: np.ndarray) -> tuple[float, ...]:
    return tuple(float(np.max(np.linalg.eigvalsh(a.T @ p + p @ a))) for a in mats)


def verify_lyapunov(mats: Sequence[np.ndarray], p: np.ndarray) -> bool:
    """Solver-independent check: ``p`` symmetric positive definite and every
    ``A_i^T p + p A_i`` negative definite (numpy eigenvalues)."""
    p = np.asarray(p, dtype=float)
    if not np.allclose(p, p.T, rtol=1e-12, atol=1e-14 * np.max(np.abs(p))):
        return False
    if np.min(np.linalg.eigvalsh(p)) <= 0.0:
        return False
    return all(e < 0.0 for e in _lyapunov_max_eigs(mats, p))


def _pick_solver(solver: str | None) -> str:
    import cvxpy as cp

    installed = cp.installed_solvers()
    if solver is not None:
        if solver not in installed:
            raise ValueError(f"solver {solver!r} is not installed (installed: {installed})")
        return solver
    for name in ("CLARABEL", "SCS"):
        if name in installed:
            return name
    raise RuntimeError(f"no SDP solver (Clarabel or SCS) installed: {installed}")


def quadratic_stability(
    vertices: Vertices | Sequence[np.ndarray],
    tol: float = 1e-6,
    solver: str | None = None,
    balance: bool = True,
) -> LmiResult:
    """Common quadratic Lyapunov function for all vertex matrices (``eqn:QuadStabCrit``).

    Maximizes the margin ``t`` (see :class:`LmiResult`) with cvxpy (Clarabel, else SCS).
    ``balance`` applies one diagonal similarity (``scipy.linalg.matrix_balance`` of the sum of
    ``|A_i|``) to all vertices first: the actuator entries (``w^2 = 6084``) and the slow
    elevation entries (about 0.01-0.2) differ by five orders of magnitude, and quadratic
    stability is invariant under a common similarity.
    """
    import cvxpy as cp

    mats = tuple(
        np.asarray(a, dtype=float)
        for a in (vertices.matrices if isinstance(vertices, Vertices) else vertices)
    )
    if not mats:
        raise ValueError("no vertex matrices")
    n = mats[0].shape[0]
    absc = tuple(spectral_abscissa(a) for a in mats)
    hurwitz = all(s < 0.0 for s in absc)
    if balance:
        _, t_scale = matrix_balance(sum(np.abs(a) for a in mats), permute=False)
    else:
        t_scale = np.eye(n)
    t_inv = np.linalg.inv(t_scale)
    scaled = [t_inv @ a @ t_scale for a in mats]

    name = _pick_solver(solver)
    p = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    eye = np.eye(n)
    cons = [p >> t * eye, p << eye, t <= 1.0]
    for a in scaled:
        lyap = a.T @ p + p @ a
        cons.append(0.5 * (lyap + lyap.T) << -t * eye)
    prob = cp.Problem(cp.Maximize(t), cons)
    try:
        prob.solve(solver=name)
        status = str(prob.status)
    except cp.error.SolverError as exc:  # pragma: no cover - solver failure path
        status = f"solver error: {exc}"
    margin = float(t.value) if t.value is not None else float("nan")
    if p.value is None:
        return LmiResult(
            False, None, margin, (), float("nan"), status, name, absc, hurwitz, t_scale
        )
    p_scaled = 0.5 * (p.value + p.value.T)
    p_orig = t_inv.T @ p_scaled @ t_inv
    p_orig = 0.5 * (p_orig + p_orig.T)
    eigs = _lyapunov_max_eigs(mats, p_orig)
    ok = (
        status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
        and margin > tol
        and verify_lyapunov(mats, p_orig)
    )
    return LmiResult(
        bool(ok),
        p_orig,
        margin,
        eigs,
        float(np.min(np.linalg.eigvalsh(p_orig))),
        status,
        name,
        absc,
        hurwitz,
        t_scale,
    )


def velocity_angle_robust(
    k_c: float = 0.28,
    k_theta: float = -2.5,
    bounds: UncertaintyBounds | None = None,
    actuator: ActuatorParams | None = None,
    **kwargs,
) -> LmiResult:
    """LMI test of the velocity-angle controller (paper gains by default) over ``bounds``."""
    b = bounds_from_ranges() if bounds is None else bounds
    return quadratic_stability(velocity_angle_vertices(k_c, k_theta, b, actuator), **kwargs)


def elevation_robust(
    k1: float = 1.4,
    k2: float = 4.6,
    bounds: UncertaintyBounds | None = None,
    actuator: ActuatorParams | None = None,
    input_sign: float = 1.0,
    coords: str = "scaled",
    **kwargs,
) -> LmiResult:
    """LMI test of the elevation controller; defaults: the table's gain magnitudes with the
    sign that stabilizes the derived model (``input_sign = +1``)."""
    b = bounds_from_ranges() if bounds is None else bounds
    verts = elevation_vertices(k1, k2, b, actuator, input_sign=input_sign, coords=coords)
    return quadratic_stability(verts, **kwargs)
