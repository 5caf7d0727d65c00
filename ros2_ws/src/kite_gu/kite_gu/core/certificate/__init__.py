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

Result for the defaults (see tests/core/test_certificate.py), over winds of 3-16 m/s at the wing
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

Modules
-------
:mod:`.summary` (the LMI outcome of one certificate: decay rate, limiting vertices),
:mod:`.elevation` and :mod:`.velocity_angle` (each loop's vertices as flown and its
certificate, the elevation loop's cross-checks), :mod:`.combined` (:func:`certify`, both over one
measured box), :mod:`.scans` (gain scans) and :mod:`.report` (:func:`format_report`). Every public
name is importable from ``kite_gu.core.certificate`` itself.
"""

from __future__ import annotations

from .combined import certify, measurement_summary
from .elevation import (
    certify_elevation,
    elevation_vertices_flown,
    nonlinear_elevation_check,
    rho_floor,
)
from .report import format_report
from .scans import certified_intervals, scan_scheduled_gains, scan_velocity_angle_gain
from .summary import BISECTION_STEPS, decay_rate, vertex_rates
from .velocity_angle import certify_velocity_angle, velocity_angle_vertices_flown

__all__ = [
    "BISECTION_STEPS",
    "certified_intervals",
    "certify",
    "certify_elevation",
    "certify_velocity_angle",
    "decay_rate",
    "elevation_vertices_flown",
    "format_report",
    "measurement_summary",
    "nonlinear_elevation_check",
    "rho_floor",
    "scan_scheduled_gains",
    "scan_velocity_angle_gain",
    "velocity_angle_vertices_flown",
    "vertex_rates",
]
