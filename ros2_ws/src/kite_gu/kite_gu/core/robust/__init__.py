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

Modules
-------
:mod:`.loops` (the closed-loop matrices), :mod:`.bounds` (operating ranges and the intervals
from them), :mod:`.vertices` (the vertex sets), :mod:`.lmi` (the common-Lyapunov test) and
:mod:`.operating_box` (the bounds measured over the operating box). Every public name is
importable from ``kite_gu.core.robust`` itself.
"""

from __future__ import annotations

from .bounds import (
    RetractionUncertainty,
    ScheduledBounds,
    UncertaintyBounds,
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
from .operating_box import (
    MEASUREMENT_VERSION,
    BoxMeasurement,
    BoxPoint,
    OperatingBox,
    box_lengths,
    box_speeds,
    measure_box,
    measure_point,
    scheduled_reel_in_speed,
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
