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

Scheduled elevation loop (as flown)
-----------------------------------
The elevation controller flies ``K = kappa / C_hat`` (``control.retraction.elevation_gains =
"scheduled"``) with ``C_hat = (F + m_g g sin(theta)) / (r m_i d_s)`` the plant gain of
Proposition 1 from the measured line force (:func:`laws.measured_elevation_gain`), and an
optional integral ``delta_I' = -(kappa_i / C_hat) dtheta``. With ``C_hat`` frozen, the
normalized input ``u = C_hat delta`` turns ``eqn:Lin_CL_Sys_Pos`` into
(:func:`scheduled_elevation_closed_loop`, state ``[dtheta, dtheta_dot, u_m, u_m_dot(, u_I)]``)::

    [ 0                    1               0          0        (0)  ]
    [ g sin(theta_ref)/r   -2 r_dot/r      rho K_d    0        (0)  ]
    [ 0                    0               0          1        (0)  ]
    [ -w^2 kappa_1         -w^2 kappa_2    -w^2       -2 z w   (w^2)]
    [(-kappa_i              0               0          0         0) ]

with ``rho = C / C_hat``: the only uncertain parameters are ``1/r``, ``r_dot/r`` and ``rho``,
and ``A_cl`` is affine in them. The ``(1/r, r_dot/r)`` pairs of the box ``r x r_dot`` lie in
the convex hull of the 4 corner images (argument of ``coords="scaled"`` above), ``rho`` is an
independent interval: 8 vertices (:func:`scheduled_elevation_vertices`), with the integrator
too (5 states). ``C_hat`` varying in time adds ``(C_hat'/C_hat) u`` terms that this frozen
normalization leaves out. The load feed-forward ``delta_ff`` is a disturbance compensation, not
part of the linear loop.

``rho`` is measured, not assumed (:func:`measure_box`): at the static positions at
``theta_ref`` of the nominal plant in a uniform wind (:func:`equilibrium.steering_for_elevation`
on :func:`ground_view.design_plant`) over a grid of wind speed at the wing, line length and
reel-in speed, ``C = -d theta_ddot / d delta`` by central differences and ``C_hat`` from the
equilibrium's line force with the masses of :class:`control.NominalMasses`. The reel-in speeds
of each ``(W, r)`` are those the supervisor's schedule flies there for the envelope's requested
speeds (:class:`OperatingBox` ``speeds = "schedule"``, :func:`scheduled_reel_in_speed`), or the
first certificate's box from holding the line up to the schedule's ceiling (``"box"``). The
same points give the velocity-angle loop's ``K`` (``eqn:GammaDotLawCoeffs1`` with the
equilibrium's ``C_L``, ``E_eq`` and ``|W_a|``) and ``|W_a^p|`` (the tangential part of the
apparent wind at the equilibrium). :mod:`kite_gu.core.certificate` builds the certificates
from them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import laws
from ..params import SystemParams, choice, param, record
from .bounds import (
    RetractionUncertainty,
    ScheduledBounds,
    UncertaintyBounds,
    _check_interval,
    bounds_from_ranges,
)
from .lmi import (
    LmiResult,
    elevation_robust,
    quadratic_stability,
    velocity_angle_robust,
    verify_lyapunov,
)
from .loops import (
    elevation_closed_loop,
    elevation_closed_loop_integral,
    lq_design_at,
    scheduled_elevation_closed_loop,
    spectral_abscissa,
    velocity_angle_closed_loop,
)
from .vertices import (
    Vertices,
    elevation_vertices,
    fixed_elevation_vertices,
    scheduled_elevation_vertices,
    velocity_angle_vertices,
)

__all__ = [
    "BoxMeasurement",
    "BoxPoint",
    "LmiResult",
    "MEASUREMENT_VERSION",
    "OperatingBox",
    "RetractionUncertainty",
    "ScheduledBounds",
    "UncertaintyBounds",
    "Vertices",
    "bounds_from_ranges",
    "box_lengths",
    "box_speeds",
    "elevation_closed_loop",
    "elevation_closed_loop_integral",
    "elevation_robust",
    "elevation_vertices",
    "fixed_elevation_vertices",
    "lq_design_at",
    "measure_box",
    "measure_point",
    "quadratic_stability",
    "scheduled_elevation_closed_loop",
    "scheduled_elevation_vertices",
    "scheduled_reel_in_speed",
    "spectral_abscissa",
    "velocity_angle_closed_loop",
    "velocity_angle_robust",
    "velocity_angle_vertices",
    "verify_lyapunov",
]


# --------------------------------------------------------------------------------------------
# Measured bounds: static positions of the nominal plant over the operating box
# --------------------------------------------------------------------------------------------


@record
class OperatingBox:
    """The retraction's operating envelope the certificate must cover, and its measurement grid.

    Static positions at ``control.theta_ref`` of the nominal plant in a *uniform* wind of each
    of ``wind_speeds`` (the wind at the wing), at ``n_lengths`` line lengths from
    ``control.supervisor.min_length`` to ``max_length``, and at the reel-in speeds of
    ``speeds``:

    * ``"schedule"`` (default): the speeds the supervisor's reel-in schedule flies there for a
      requested speed from ``requested_speed_min`` to ``reel_in_speed_max``
      (:func:`scheduled_reel_in_speed`: with ``control.reeling.reel_in_schedule = "wind"`` the
      requested speed, at most ``reel_in_margin`` times the largest speed with a static
      position and at most the speed whose static wing sits ``max_static_azimuth`` from the
      wind, not below ``min_reel_in_speed``; with ``"fixed"`` the requested speed);
      ``n_speeds`` evenly over that range (one where it is a single speed).
    * ``"box"`` (the first certificate's box, kept for comparison): ``n_speeds`` from
      ``reel_in_speed_min`` up to ``reel_in_speed_max``, with the ``"wind"`` schedule at most
      ``reel_in_margin`` times the largest speed with a static position. It contains slow
      reel-in speeds in light wind that the schedule never flies (the static wing deep in the
      wind window).

    Grid points without a static position are not flown and are left out (and listed).
    """

    wind_speeds: tuple[float, ...] = param(
        (3.0, 3.5, 4.0, 4.5, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 16.0),
        "m/s",
        "wind speeds at the wing of the grid (increasing)",
        0.0,
        40.0,
        lo_open=True,
        source="chosen: ground winds 3-10 m/s at 5 m with shear exponent 0.14 give 4-16 m/s at "
        "42-126 m, plus uniform-wind scenarios down to 3 m/s; denser below 5 m/s, where the "
        "static positions change fastest",
    )
    n_lengths: int = param(
        3, "-", "line lengths of the grid, evenly from min_length to max_length", 2, 50
    )
    speeds: str = choice(
        "schedule",
        ("schedule", "box"),
        "reel-in speeds of each grid point: schedule = those the supervisor's reel-in schedule "
        "flies there for the requested speeds requested_speed_min..reel_in_speed_max; box = "
        "reel_in_speed_min up to min(reel_in_speed_max, the schedule's ceiling)",
        source="chosen: the certificate covers the speeds that are flown (Supervisor."
        "_schedule_reel_in); box is the first certificate's range",
    )
    requested_speed_min: float = param(
        1.5,
        "m/s",
        "slowest requested reel-in speed of the envelope (speeds = schedule)",
        0.0,
        20.0,
        source="chosen: the envelope's scenarios request 1.5-3.5 m/s (2.5 m/s by default)",
    )
    reel_in_speed_min: float = param(
        0.0,
        "m/s",
        "slowest reel-in speed of the box (speeds = box)",
        0.0,
        source="chosen: holding the line",
    )
    reel_in_speed_max: float = param(
        3.5,
        "m/s",
        "fastest requested reel-in speed of the envelope (both speed ranges)",
        0.0,
        20.0,
        lo_open=True,
        source="chosen: the fastest reel-in of the envelope's scenarios",
    )
    n_speeds: int = param(
        6, "-", "reel-in speeds of the grid, evenly over the range flown at each point", 2, 50
    )


def scheduled_reel_in_speed(
    params: SystemParams, table, wind_speed: float, r: float, requested: float
) -> float:
    """The retraction reel-in speed [m/s, > 0] the supervisor schedules for the requested speed
    ``requested`` [m/s, > 0] at the estimated wind speed at the wing ``wind_speed`` [m/s] and
    line length ``r`` [m] (``control.reeling.reel_in_schedule``).

    The supervisor's rule, :func:`kite_gu.core.reel_limit.scheduled_speed`: ``"wind"``:
    ``min(requested, max(min(requested, margin vmax(W, r), v_az(W, r)),
    min_reel_in_speed))`` with ``vmax`` the largest speed with a static position at
    ``theta_ref`` and ``v_az`` the speed whose static wing sits ``max_static_azimuth`` from the
    wind (``table``: :class:`~kite_gu.core.reel_limit.ReelInTable`); ``"fixed"``: ``requested``.
    NaN where the table has no value (the supervisor then holds its last speed).
    """
    from ..reel_limit import scheduled_speed

    reel = params.control.reeling
    if reel.reel_in_schedule != "wind":
        return float(requested)
    return float(
        scheduled_speed(
            table,
            requested,
            wind_speed,
            r,
            reel.reel_in_margin,
            reel.max_static_azimuth,
            reel.min_reel_in_speed,
        )
    )


def box_speeds(
    params: SystemParams, box: OperatingBox, table, wind_speed: float, r: float
) -> tuple[float, float, tuple[float, ...]]:
    """Reel-in speeds [m/s] of the grid point ``(wind_speed, r)``: ``(slowest, fastest,
    speeds)`` by ``box.speeds`` (:class:`OperatingBox`; ``table`` as for
    :func:`scheduled_reel_in_speed`, ``None`` with the ``"fixed"`` schedule). ``speeds`` is
    empty where the range is empty (``fastest < slowest``)."""
    reel = params.control.reeling
    if box.speeds == "schedule":
        lo = scheduled_reel_in_speed(params, table, wind_speed, r, box.requested_speed_min)
        hi = scheduled_reel_in_speed(params, table, wind_speed, r, box.reel_in_speed_max)
    else:
        lo, hi = box.reel_in_speed_min, box.reel_in_speed_max
        if table is not None:
            hi = min(hi, reel.reel_in_margin * table.max_reel_in(wind_speed, r))
    if not hi >= lo:
        return float(lo), float(hi), ()
    if hi - lo <= 1e-9 * max(1.0, hi):
        return float(lo), float(hi), (float(lo),)
    return float(lo), float(hi), tuple(float(v) for v in np.linspace(lo, hi, box.n_speeds))


@dataclass(frozen=True)
class BoxPoint:
    """One static position of the nominal plant and what the certificates need of it.

    ``c_theta`` is the model's ``C = -d theta_ddot / d delta`` and ``c_hat`` the one the
    controller computes from the line force the load cell would read; ``rho = c_theta /
    c_hat``. ``k_wing`` and ``k_inertia`` are ``K`` of ``eqn:GammaDotLawCoeffs1`` with the
    wing mass and with the inertia mass ``m_i(r)``; ``tangent_wind`` is ``|W_a^p|``.
    ``stiffness_ratio`` is the model's ``d theta_ddot / d theta`` over Proposition 1's
    ``g sin(theta) / r``; ``plant_jacobian`` the rows ``d(theta_ddot, phi_ddot) / d(theta, phi,
    theta_dot, phi_dot, delta)`` for a closed-loop check on the two-axis linearization, and
    ``force_gradient`` the same derivatives of the load cell's force (reel speed held).
    """

    wind_speed: float  # [m/s] at the wing
    r: float  # [m]
    reel_in_speed: float  # [m/s], > 0 reeling in
    phi_rel: float  # [rad] azimuth from the wind (left side)
    delta: float  # [m] steering that holds the position
    line_force: float  # [N] as the load cell reads it
    alpha: float  # [rad] angle of attack
    c_l: float  # [-]
    e_eq: float  # [-]
    apparent_wind: float  # [m/s] |W_a|
    tangent_wind: float  # [m/s] |W_a^p|
    c_theta: float  # [1/(m s^2)]
    c_hat: float  # [1/(m s^2)]
    k_wing: float  # [1/(m s)]
    k_inertia: float  # [1/(m s)]
    stiffness_ratio: float  # [-]
    plant_jacobian: tuple[tuple[float, ...], ...]
    force_gradient: tuple[float, ...]  # d F / d(theta, phi, theta_dot, phi_dot, delta) [N/...]

    @property
    def rho(self) -> float:
        """``C / C_hat`` [-]."""
        return self.c_theta / self.c_hat

    @property
    def where(self) -> dict[str, float]:
        """Where the point lies: wind speed, line length, reel-in speed, azimuth from the wind."""
        return {
            "wind_speed": self.wind_speed,
            "r": self.r,
            "reel_in_speed": self.reel_in_speed,
            "phi_rel": self.phi_rel,
        }


@dataclass(frozen=True)
class BoxMeasurement:
    """Static positions measured over an :class:`OperatingBox` (:func:`measure_box`)."""

    box: OperatingBox
    theta_ref: float
    g: float
    lengths: tuple[float, ...]
    points: tuple[BoxPoint, ...]
    missing: tuple[tuple[float, float, float], ...]  # (W, r, v) without a static position
    speed_tops: tuple[tuple[float, float, float], ...]  # (W, r, fastest speed flown there)
    speed_ranges: tuple[tuple[float, float, float, float], ...] = ()  # (W, r, slowest, fastest)

    def extremes(self, key: str) -> tuple[BoxPoint, BoxPoint]:
        """The points with the smallest and the largest value of ``key`` (a point attribute
        or property, such as ``"rho"``)."""
        if not self.points:
            raise ValueError("no static position in the box")
        lo = min(self.points, key=lambda p: getattr(p, key))
        hi = max(self.points, key=lambda p: getattr(p, key))
        return lo, hi

    def range(self, key: str) -> tuple[float, float]:
        """``(min, max)`` of ``key`` over the points."""
        lo, hi = self.extremes(key)
        return (float(getattr(lo, key)), float(getattr(hi, key)))

    @property
    def reel_in_speeds(self) -> tuple[float, float]:
        """Slowest and fastest reel-in speed [m/s] of the measured points."""
        return self.range("reel_in_speed")

    def steering_gain_range(self) -> tuple[float, float]:
        """``K`` interval covering both readings of the mass (wing, inertia) [1/(m s)]."""
        lo = min(min(p.k_wing, p.k_inertia) for p in self.points)
        hi = max(max(p.k_wing, p.k_inertia) for p in self.points)
        return (float(lo), float(hi))

    def scheduled_bounds(self) -> ScheduledBounds:
        """Bounds of the scheduled elevation loop: the lengths of the grid, the reel speeds
        measured and the ``rho`` range measured."""
        v = self.reel_in_speeds
        return ScheduledBounds(
            r=(self.lengths[0], self.lengths[-1]),
            r_dot=(-v[1], 0.0 - v[0]),
            rho=self.range("rho"),
            theta_ref=self.theta_ref,
            g=self.g,
        )

    def velocity_angle_bounds(self) -> UncertaintyBounds:
        """Bounds for :func:`velocity_angle_vertices` from the equilibria: ``K``
        (:meth:`steering_gain_range`), ``|W_a^p|``, ``|W_a|`` and ``C r`` as measured."""
        v = self.reel_in_speeds
        c_r = [p.c_theta * p.r for p in self.points]
        return UncertaintyBounds(
            r=(self.lengths[0], self.lengths[-1]),
            r_dot=(-v[1], 0.0 - v[0]),
            apparent_wind=self.range("apparent_wind"),
            tangent_wind=self.range("tangent_wind"),
            steering_gain=self.steering_gain_range(),
            c_r=(float(min(c_r)), float(max(c_r))),
            theta_ref=self.theta_ref,
            g=self.g,
        )


def box_lengths(params: SystemParams, box: OperatingBox) -> tuple[float, ...]:
    """Line lengths of the grid [m]: ``n_lengths`` from the supervisor's ``min_length`` to its
    ``max_length``."""
    sup = params.control.supervisor
    _check_interval("line length", sup.min_length, sup.max_length)
    return tuple(float(x) for x in np.linspace(sup.min_length, sup.max_length, box.n_lengths))


def _point(
    plant: SystemParams, masses, params: SystemParams, theta: float, r: float, v: float, w: float
) -> BoxPoint:
    """Measure one static position (raises ``NoEquilibrium`` where there is none)."""
    from .. import model as m
    from ..equilibrium import _Problem, steering_for_elevation
    from ..frames import to_local

    eq = steering_for_elevation(plant, theta, r, -v, w)
    pb = _Problem(plant, r, -v, w)
    main_share = 1.0 - 2.0 * params.steering_drums.tension_fraction

    def quasi_static_force(aux: np.ndarray) -> float:
        # the load cell's share of the line force with the reel speed held (as Equilibrium)
        return main_share * (aux[m.A_FC] + aux[m.A_MI] * aux[m.A_RDD])

    h = 1e-4
    z0 = np.array([eq.theta, eq.phi, 0.0, 0.0, eq.delta])
    jac = np.zeros((2, 5))
    grad = np.zeros(5)
    for j in range(5):
        zp, zm = z0.copy(), z0.copy()
        zp[j] += h
        zm[j] -= h
        fp = pb.accel(zp[0], zp[1], zp[4], zp[2], zp[3])
        fm = pb.accel(zm[0], zm[1], zm[4], zm[2], zm[3])
        jac[0, j] = (fp[0] - fm[0]) / (2.0 * h)
        jac[1, j] = (fp[1] - fm[1]) / (2.0 * h)
        grad[j] = (quasi_static_force(fp[2]) - quasi_static_force(fm[2])) / (2.0 * h)
    aux = pb.accel(eq.theta, eq.phi, eq.delta)[2]
    wn, we, _ = to_local(eq.theta, eq.phi, aux[m.A_WX], aux[m.A_WY], aux[m.A_WZ])
    tangent = math.hypot(wn, we)  # a static wing moves radially only: W_a^p = W^p
    force = main_share * eq.line_force
    mi, mg = masses.inertia(r), masses.gravity(r)
    c_hat = laws.measured_elevation_gain(force, eq.theta, r, mi, mg, masses.span, masses.g)
    env, wing = params.environment, params.wing

    def k_of(mass: float) -> float:
        return laws.steering_gain(
            env.air_density, eq.c_l, wing.area, eq.apparent_wind, mass, wing.span, eq.e_eq
        )

    return BoxPoint(
        wind_speed=float(w),
        r=float(r),
        reel_in_speed=float(v),
        phi_rel=float(eq.phi - plant.wind.direction),
        delta=eq.delta,
        line_force=float(force),
        alpha=eq.alpha,
        c_l=eq.c_l,
        e_eq=eq.e_eq,
        apparent_wind=eq.apparent_wind,
        tangent_wind=float(tangent),
        c_theta=float(-jac[0, 4]),
        c_hat=float(c_hat),
        k_wing=float(k_of(wing.mass)),
        k_inertia=float(k_of(mi)),
        stiffness_ratio=float(jac[0, 0] / (env.gravity * math.sin(eq.theta) / r)),
        plant_jacobian=tuple(tuple(float(x) for x in row) for row in jac),
        force_gradient=tuple(float(x) for x in grad),
    )


_MEASURED: dict[str, BoxMeasurement] = {}
#: bump when the measurement changes meaning (invalidates the in-process memo)
MEASUREMENT_VERSION = 3


def _measure_key(params: SystemParams, box: OperatingBox) -> str:
    import hashlib
    import json

    from ..params import to_mapping

    sections = ("wing", "tether", "environment", "actuator", "main_drum", "steering_drums")
    data = {s: to_mapping(getattr(params, s)) for s in sections}
    c = params.control
    data["control"] = {
        "theta_ref": c.theta_ref,
        "supervisor": [c.supervisor.min_length, c.supervisor.max_length],
        "reeling": [
            c.reeling.reel_in_schedule,
            c.reeling.reel_in_margin,
            c.reeling.max_static_azimuth,
            c.reeling.min_reel_in_speed,
        ],
    }
    data["box"] = to_mapping(box)
    data["version"] = MEASUREMENT_VERSION
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def measure_box(params: SystemParams, box: OperatingBox | None = None) -> BoxMeasurement:
    """Measure ``rho = C / C_hat``, ``K`` and ``|W_a^p|`` on the nonlinear model over ``box``.

    At every grid point (:class:`OperatingBox`) the static position at ``control.theta_ref`` is
    solved on the nominal plant in a uniform wind (:func:`ground_view.design_plant`,
    :func:`equilibrium.steering_for_elevation`); ``C`` is ``-d theta_ddot / d delta`` there
    (central differences of ``equilibrium._Problem.accel``) and ``C_hat`` is
    :func:`laws.measured_elevation_gain` of the line force the load cell reads (the main line's
    share, ``1 - 2 steering_drums.tension_fraction``) with the masses of
    :class:`control.NominalMasses`. Results are kept per process (keyed by the ground unit's
    parameters and the box).

    Parameters
    ----------
    params : SystemParams
        Full parameters or a :func:`ground_view.ground_view` (nothing of the simulated world
        is read).
    box : OperatingBox, optional
        The envelope and its grid (default :class:`OperatingBox`).

    Returns
    -------
    BoxMeasurement
    """
    from ..control import NominalMasses
    from ..equilibrium import NoEquilibrium
    from ..ground_view import design_plant
    from ..reel_limit import reel_in_table

    box = OperatingBox() if box is None else box
    winds = box.wind_speeds
    if any(b <= a for a, b in zip(winds, winds[1:], strict=False)):
        raise ValueError(f"wind_speeds must be increasing, got {winds}")
    if box.speeds == "schedule":
        _check_interval("requested reel-in speed", box.requested_speed_min, box.reel_in_speed_max)
    else:
        _check_interval("reel_in_speed", box.reel_in_speed_min, box.reel_in_speed_max)
    key = _measure_key(params, box)
    if key in _MEASURED:
        return _MEASURED[key]
    lengths = box_lengths(params, box)
    reel = params.control.reeling
    table = reel_in_table(params) if reel.reel_in_schedule == "wind" else None
    masses = NominalMasses(params)
    theta = params.control.theta_ref
    points, missing, tops, ranges = [], [], [], []
    for w in winds:
        plant = design_plant(params, w)
        for r in lengths:
            lo, hi, speeds = box_speeds(params, box, table, w, r)
            tops.append((float(w), float(r), float(hi)))
            ranges.append((float(w), float(r), float(lo), float(hi)))
            if not speeds:
                missing.append((float(w), float(r), float(lo)))
                continue
            for v in speeds:
                try:
                    points.append(_point(plant, masses, params, theta, r, float(v), w))
                except NoEquilibrium:
                    missing.append((float(w), float(r), float(v)))
    out = BoxMeasurement(
        box=box,
        theta_ref=theta,
        g=params.environment.gravity,
        lengths=lengths,
        points=tuple(points),
        missing=tuple(missing),
        speed_tops=tuple(tops),
        speed_ranges=tuple(ranges),
    )
    _MEASURED[key] = out
    return out


def measure_point(
    params: SystemParams, wind_speed: float, r: float, reel_in_speed: float
) -> BoxPoint:
    """One static position at ``control.theta_ref`` measured as :func:`measure_box` measures
    each grid point: the nominal plant in a uniform wind of ``wind_speed`` [m/s] at the wing,
    line length ``r`` [m], reel-in speed ``reel_in_speed`` [m/s, > 0].

    Raises
    ------
    kite_gu.core.equilibrium.NoEquilibrium
        where no static position exists
    """
    from ..control import NominalMasses
    from ..ground_view import design_plant

    plant = design_plant(params, wind_speed)
    theta = params.control.theta_ref
    return _point(plant, NominalMasses(params), params, theta, r, reel_in_speed, wind_speed)
