"""Measured bounds: the static positions of the nominal plant over the retraction's operating
box (:class:`OperatingBox`) and what the certificates need of each (package docstring, end
of "Scheduled elevation loop").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import laws
from ..params import SystemParams, choice, param, record
from .bounds import ScheduledBounds, UncertaintyBounds, _check_interval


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
