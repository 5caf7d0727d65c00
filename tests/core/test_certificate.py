"""Robust-stability certificate of the retraction loops as flown (kite_gu.core.certificate,
the scheduled elevation loop and the measured bounds of kite_gu.core.robust, eqn:QuadStabCrit).

What the certificate says for the defaults is asserted here as it is, including where it fails.
Wind at the wing 3-16 m/s, 50/100/150 m of line, two ranges of reel-in speed per point:

* ``speeds = "schedule"`` (the default box): the speeds the supervisor's reel-in schedule flies
  for requested speeds of 1.5-3.5 m/s (robust.scheduled_reel_in_speed, the rule of
  Supervisor._schedule_reel_in), 0.80-3.50 m/s, 146 static positions. rho = C / C_hat is
  0.957-1.130 (every static wing within 0.35 rad of the border); kappa = [0.3, 1.5] is certified
  (margin 0.094, decay rate 0.093 1/s) and so is K_c = 0.6 (margin 0.100); the paper's 0.28 is
  not (every vertex Hurwitz, but no common P), it is over winds of 5-16 m/s.
* ``speeds = "box"`` (the first certificate's box): from 0 up to min(3.5 m/s, 0.8 x the largest
  speed with a static position), 6 speeds per point. rho is 0.181-1.130. Within 0.2 rad of the
  border it is 0.986-1.130 (the measured-force C_hat is Proposition 1's C there); it collapses
  only at the slowest reel-in speeds with a static position in light wind, where the static
  wing sits deep in the window (down to 0.15 rad from the wind) and C ~ sin(phi - phi_W)
  vanishes while C_hat does not. kappa = [0.3, 1.5] is NOT certified over that box: with
  rho_min the vertices at r = 50 m cannot hold gravity (rho kappa_1 < g sin(theta_ref) / r);
  they are certified for rho down to about 0.55 (the rest of the box kept), which leaves out 9
  of the 200 measured points, all at 3-5 m/s and reel-in speeds below 0.6 m/s. K_c = 0.6 is
  certified over it.
* Outside eqn:QuadStabCrit: the two-axis linearization of the nonlinear model with the flown
  elevation law is unstable at 9 of the 146 scheduled-speed points (the heading, which that law
  does not steer).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math

import numpy as np
import pytest

from kite_gu.core import certificate as ce
from kite_gu.core import laws
from kite_gu.core import robust as rb
from kite_gu.core.control import NominalMasses
from kite_gu.core.ground_view import ground_view
from kite_gu.core.params import SystemParams, replace_path, to_mapping

W, Z, G = 78.0, 0.7, 9.81


def _jacobian(f, x0: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = [(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(len(x0))]
    return np.array(cols).T


def _assert_certificate(mats, p: np.ndarray) -> None:
    """Independent of the solver: P = P^T > 0 and every A_i^T P + P A_i < 0 (numpy)."""
    assert np.min(np.linalg.eigvalsh(p)) > 0.0
    for a in mats:
        assert np.max(np.linalg.eigvalsh(a.T @ p + p @ a)) < 0.0


# ------------------------------------------------------------------ closed-loop matrices


def test_scheduled_matrix_entries_without_integrator() -> None:
    a = rb.scheduled_elevation_closed_loop(
        0.3, 1.5, 0.01, -0.02, 0.9, 0.8, omega_cl=50.0, zeta_cl=0.5, k_delta=2.0, g=9.81
    )
    expected = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [9.81 * math.sin(0.8) * 0.01, 0.04, 1.8, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-750.0, -3750.0, -2500.0, -50.0],
        ]
    )
    np.testing.assert_allclose(a, expected, rtol=1e-12, atol=1e-12)


def test_scheduled_matrix_entries_with_integrator() -> None:
    a = rb.scheduled_elevation_closed_loop(
        0.3, 1.5, 0.01, -0.02, 0.9, 0.8, kappa_i=0.05, omega_cl=50.0, zeta_cl=0.5, k_delta=2.0
    )
    expected = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [9.81 * math.sin(0.8) * 0.01, 0.04, 1.8, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0],
            [-750.0, -3750.0, -2500.0, -50.0, 2500.0],
            [-0.05, 0.0, 0.0, 0.0, 0.0],
        ]
    )
    np.testing.assert_allclose(a, expected, rtol=1e-12, atol=1e-12)
    # kappa_i = 0 keeps the (neutral) integrator state; None drops it
    assert rb.scheduled_elevation_closed_loop(0.3, 1.5, 0.01, 0.0, 1.0, 1.0, kappa_i=0.0).shape == (
        5,
        5,
    )
    assert rb.scheduled_elevation_closed_loop(0.3, 1.5, 0.01, 0.0, 1.0, 1.0).shape == (4, 4)


def test_fixed_gain_integral_matrix_entries() -> None:
    a = rb.elevation_closed_loop_integral(
        1.4, 4.6, 100.0, -2.0, 0.2, 1.0, 0.25, omega_cl=50.0, zeta_cl=0.5, k_delta=1.0
    )
    base = rb.elevation_closed_loop(1.4, 4.6, 100.0, -2.0, 0.2, 1.0, 50.0, 0.5, 1.0)
    np.testing.assert_allclose(a[:4, :4], base, rtol=1e-12)
    assert a[3, 4] == 2500.0 and a[4, 0] == -0.25
    assert np.count_nonzero(a[4]) == 1 and np.count_nonzero(a[:3, 4]) == 0


@pytest.mark.parametrize("kappa_i", [None, 0.05], ids=["no-integrator", "integrator"])
def test_scheduled_matrix_is_the_jacobian_of_the_scheduled_law(kappa_i: float | None) -> None:
    """The nonlinear Proposition 1 + actuator loop (eqn:TH_dyn_approx, eqn:Actuation_dyn) with
    the flown law delta_ref = delta_eq + delta_I - (kappa / C_hat) x', delta_I' = -(kappa_i /
    C_hat) dtheta and C_hat from a line force (laws.measured_elevation_gain), linearized in
    [dtheta, dtheta_dot, delta_m, delta_m_dot(, delta_I)] and scaled by C_hat on the steering
    states, is the normalized matrix with rho = C / C_hat."""
    params = SystemParams()
    masses = NominalMasses(params)
    k1n, k2n, r, r_dot, th_ref, kd = 0.3, 1.5, 120.0, -2.0, 1.0, 1.3
    c_true, force = 0.17, 260.0
    c_hat = laws.measured_elevation_gain(
        force, th_ref, r, masses.inertia(r), masses.gravity(r), masses.span, masses.g
    )
    ki = 0.0 if kappa_i is None else kappa_i
    dm_eq = -G * math.cos(th_ref) / (r * c_true * kd)  # Proposition 1 at rest

    def f(x: np.ndarray) -> np.ndarray:
        theta, theta_dot = th_ref - x[0], -x[1]
        dm, dm_dot = dm_eq + x[2], x[3]
        d_int = x[4] if len(x) > 4 else 0.0
        theta_ddot = -c_true * kd * dm - (G * math.cos(theta) + 2.0 * theta_dot * r_dot) / r
        delta_ref = dm_eq + d_int - (k1n * x[0] + k2n * x[1]) / c_hat
        dm_ddot = W**2 * (delta_ref - dm) - 2.0 * Z * W * dm_dot
        out = [-theta_dot, -theta_ddot, dm_dot, dm_ddot]
        if len(x) > 4:
            out.append(-(ki / c_hat) * x[0])
        return np.array(out)

    n = 4 if kappa_i is None else 5
    jac = _jacobian(f, np.zeros(n))
    scale = np.diag([1.0, 1.0] + [c_hat] * (n - 2))  # u = C_hat delta on the steering states
    normalized = scale @ jac @ np.linalg.inv(scale)
    a = rb.scheduled_elevation_closed_loop(
        k1n, k2n, 1.0 / r, r_dot / r, c_true / c_hat, th_ref, kappa_i=kappa_i,
        omega_cl=W, zeta_cl=Z, k_delta=kd, g=G,
    )  # fmt: skip
    np.testing.assert_allclose(normalized, a, rtol=1e-6, atol=1e-6)


# ------------------------------------------------------------------ vertices and LMI


NARROW = rb.ScheduledBounds(r=(50.0, 150.0), r_dot=(-3.5, 0.0), rho=(0.9, 1.13))


def test_scheduled_vertices_and_coverage() -> None:
    verts = rb.scheduled_elevation_vertices(0.3, 1.5, NARROW)
    assert len(verts.matrices) == 8 and all(a.shape == (4, 4) for a in verts.matrices)
    corners = {(p["r"], p["r_dot"], p["rho"]) for p in verts.params}
    assert corners == {(r, v, q) for r in (50.0, 150.0) for v in (-3.5, 0.0) for q in (0.9, 1.13)}
    assert len(rb.scheduled_elevation_vertices(0.3, 1.5, NARROW, kappa_i=0.05).matrices) == 8
    res = rb.quadratic_stability(verts)
    assert res.feasible and res.all_hurwitz
    _assert_certificate(verts.matrices, res.P)
    # the vertices cover the box: random physical points satisfy the same inequality
    rng = np.random.default_rng(3)
    for _ in range(200):
        r = rng.uniform(*NARROW.r)
        a = rb.scheduled_elevation_closed_loop(
            0.3, 1.5, 1.0 / r, rng.uniform(*NARROW.r_dot) / r, rng.uniform(*NARROW.rho), 1.0
        )
        assert np.max(np.linalg.eigvalsh(a.T @ res.P + res.P @ a)) < 0.0
    with pytest.raises(ValueError, match="rho"):
        rb.scheduled_elevation_vertices(0.3, 1.5, dataclasses.replace(NARROW, rho=(1.2, 0.9)))


def test_scheduled_with_integrator_certified_on_narrow_box() -> None:
    verts = rb.scheduled_elevation_vertices(0.3, 1.5, NARROW, kappa_i=0.02)
    res = rb.quadratic_stability(verts)
    assert res.feasible and verts.matrices[0].shape == (5, 5)
    _assert_certificate(verts.matrices, res.P)
    # an integral gain beyond the Routh bound (kappa_2 + ...) (kappa_1 - ...) is not
    bad = rb.quadratic_stability(rb.scheduled_elevation_vertices(0.3, 1.5, NARROW, kappa_i=1.0))
    assert not bad.feasible and not bad.all_hurwitz


@pytest.mark.parametrize(
    ("k1", "k2"),
    [(0.3, 0.0), (-0.3, 1.5), (0.3, -1.5)],
    ids=["no-rate-feedback-reeling-in", "negative-kappa1", "negative-kappa2"],
)
def test_destabilizing_scheduled_gains_not_certified(k1: float, k2: float) -> None:
    """Without rate feedback the reel-in term -2 r_dot / r > 0 is negative damping; negative
    gains push the wrong way: a vertex is unstable, no certificate."""
    verts = rb.scheduled_elevation_vertices(k1, k2, NARROW)
    res = rb.quadratic_stability(verts)
    assert not res.feasible and not res.all_hurwitz
    reel_in = [
        s for s, p in zip(res.spectral_abscissa, verts.params, strict=True) if p["r_dot"] < 0
    ]
    assert max(reel_in) > 0.0


def test_fixed_vertices_counts() -> None:
    v8 = rb.fixed_elevation_vertices(1.4, 4.6, (50.0, 150.0), (-3.5, 0.0), (20.0, 140.0), 1.0)
    v16 = rb.fixed_elevation_vertices(
        1.4, 4.6, (50.0, 150.0), (-3.5, 0.0), (20.0, 140.0), 1.0, kappa_i=0.05, c_hat=(0.1, 2.9)
    )
    assert len(v8.matrices) == 8 and len(v16.matrices) == 16
    assert v16.matrices[0].shape == (5, 5)
    with pytest.raises(ValueError, match="C_hat"):
        rb.fixed_elevation_vertices(
            1.4, 4.6, (50.0, 150.0), (-3.5, 0.0), (20.0, 140.0), 1.0, kappa_i=0.05
        )


def test_certified_intervals() -> None:
    vals = [0.1, 0.2, 0.3, 0.4, 0.5]
    assert ce.certified_intervals(vals, [False, True, True, False, True]) == [
        (0.2, 0.3),
        (0.5, 0.5),
    ]
    assert ce.certified_intervals(vals, [False] * 5) == []


def test_decay_rate_of_a_diagonal_system() -> None:
    rate, p = ce.decay_rate([np.diag([-1.0, -3.0]), np.diag([-2.0, -0.5])])
    assert rate == pytest.approx(0.5, abs=1e-3)
    assert min(ce.vertex_rates([np.diag([-1.0, -3.0])], p)) > 0.0


def test_two_axis_check_reduces_to_proposition_1_without_coupling() -> None:
    """A point whose plant is Proposition 1 in theta and a damped, uncoupled phi: the two-axis
    closed loop's eigenvalues are those of the normalized loop plus the phi mode's."""
    params = SystemParams()
    r, v, c, c_hat = 100.0, 2.0, 0.2, 0.25
    jac = ((G * math.sin(1.0) / r, 0.0, 2.0 * v / r, 0.0, -c), (0.0, -0.5, 0.0, -0.7, 0.0))
    pt = rb.BoxPoint(
        wind_speed=6.0, r=r, reel_in_speed=v, phi_rel=1.5, delta=-0.2, line_force=150.0,
        alpha=0.2, c_l=0.8, e_eq=4.0, apparent_wind=6.3, tangent_wind=6.0, c_theta=c,
        c_hat=c_hat, k_wing=5.0, k_inertia=4.0, stiffness_ratio=1.0, plant_jacobian=jac,
        force_gradient=(0.0,) * 5,
    )  # fmt: skip
    meas = rb.BoxMeasurement(
        box=rb.OperatingBox(), theta_ref=1.0, g=G, lengths=(r,), points=(pt,), missing=(),
        speed_tops=(),
    )  # fmt: skip
    ((_, absc),) = ce.nonlinear_elevation_check(params, meas)
    kappa = params.control.retraction.scheduled_gains
    a = rb.scheduled_elevation_closed_loop(kappa[0], kappa[1], 1.0 / r, -v / r, c / c_hat, 1.0)
    phi_mode = max(np.roots([1.0, 0.7, 0.5]).real)  # phi'' = -0.5 phi - 0.7 phi'
    assert absc == pytest.approx(max(rb.spectral_abscissa(a), phi_mode), abs=1e-9)
    assert rb.spectral_abscissa(a) > phi_mode  # the theta loop is the slower one here


# ------------------------------------------------------------------ measured bounds (model)


@pytest.fixture(scope="module")
def params() -> SystemParams:
    return SystemParams()


OLD_BOX = rb.OperatingBox(speeds="box")


@pytest.fixture(scope="module")
def meas(params: SystemParams) -> rb.BoxMeasurement:
    return rb.measure_box(params)


@pytest.fixture(scope="module")
def meas_box(params: SystemParams) -> rb.BoxMeasurement:
    return rb.measure_box(params, OLD_BOX)


_CERTIFY = ce.certify
_CERTIFIED: dict[tuple, dict] = {}


def _certify(
    params: SystemParams, box: rb.OperatingBox | None = None, solver: str | None = None
) -> dict:
    """:func:`ce.certify`, solved once per parameters, box and solver in this module (a
    certificate is a function of them alone; the command line's test asks again for the
    fixtures' ones): a copy of the first result."""
    box = rb.OperatingBox() if box is None else box
    key = (json.dumps(to_mapping(params), sort_keys=True), repr(box), solver)
    if key not in _CERTIFIED:
        _CERTIFIED[key] = _CERTIFY(params, box, solver)
    return copy.deepcopy(_CERTIFIED[key])


@pytest.fixture(scope="module")
def cert(params: SystemParams) -> dict:
    return _certify(params)


@pytest.fixture(scope="module")
def cert_box(params: SystemParams) -> dict:
    return _certify(params, OLD_BOX)


# ------------------------------------------------------------------ the speeds the schedule flies


@pytest.mark.parametrize("schedule", ["wind", "fixed"])
def test_scheduled_reel_in_speed_is_the_supervisors(schedule: str) -> None:
    """robust.scheduled_reel_in_speed is Supervisor._schedule_reel_in (same table, same rule)
    over winds, lengths and requested speeds, light wind (0.8 vmax) to strong (requested)."""
    from types import SimpleNamespace

    from kite_gu.core import control as ctl
    from kite_gu.core.reel_limit import reel_in_table

    base = replace_path(SystemParams(), "control.reeling.reel_in_schedule", schedule)
    table = reel_in_table(base)
    for req in (0.3, 1.5, 2.5, 3.5):
        p = replace_path(base, "control.reeling.retraction_speed", -req)
        sup = ctl.Supervisor(p, table=table)
        for w in (2.5, 3.0, 4.2, 5.0, 6.0, 8.0, 12.0, 16.0):
            for r in (50.0, 80.0, 150.0):
                est = SimpleNamespace(wind_speed=w, r=r)
                got = rb.scheduled_reel_in_speed(p, table, w, r, req)
                assert got == pytest.approx(sup._schedule_reel_in(est), abs=1e-12)
    if schedule == "wind":
        rp = base.control.reeling
        vmax = table.max_reel_in(3.0, 150.0)
        assert rb.scheduled_reel_in_speed(base, table, 3.0, 150.0, 3.5) == pytest.approx(
            rp.reel_in_margin * vmax
        )  # light wind: 0.8 vmax whatever is requested
        assert rb.scheduled_reel_in_speed(base, table, 16.0, 150.0, 2.5) == 2.5


def test_box_speeds_by_range() -> None:
    from kite_gu.core.reel_limit import reel_in_table

    p = SystemParams()
    table = reel_in_table(p)
    box = rb.OperatingBox()
    lo, hi, v = rb.box_speeds(p, box, table, 3.0, 150.0)
    assert lo == hi and v == (lo,)  # one speed: the schedule flies 0.8 vmax for all requests
    lo, hi, v = rb.box_speeds(p, box, table, 16.0, 100.0)
    assert (lo, hi) == (1.5, 3.5) and len(v) == box.n_speeds and v[0] == 1.5 and v[-1] == 3.5
    lo, hi, v = rb.box_speeds(p, OLD_BOX, table, 3.0, 150.0)
    assert lo == 0.0 and hi == pytest.approx(0.8 * table.max_reel_in(3.0, 150.0))
    assert len(v) == OLD_BOX.n_speeds
    pf = replace_path(p, "control.reeling.reel_in_schedule", "fixed")
    assert rb.box_speeds(pf, box, None, 3.0, 150.0)[:2] == (1.5, 3.5)
    with pytest.raises(ValueError, match="requested reel-in speed"):
        rb.measure_box(p, rb.OperatingBox(requested_speed_min=3.0, reel_in_speed_max=2.0))


@pytest.mark.slow
def test_schedule_box_measured(params: SystemParams, meas: rb.BoxMeasurement) -> None:
    """Every (W, r) of the grid flies the speeds the schedule gives for 1.5 and 3.5 m/s; the
    static wings are all near the border, and rho stays near 1."""
    from kite_gu.core.reel_limit import reel_in_table

    table = reel_in_table(params)
    assert meas.box.speeds == "schedule" and not meas.missing
    ranges = {(w, r): (lo, hi) for w, r, lo, hi in meas.speed_ranges}
    assert len(ranges) == 12 * 3
    for (w, r), (lo, hi) in ranges.items():
        assert lo == pytest.approx(rb.scheduled_reel_in_speed(params, table, w, r, 1.5))
        assert hi == pytest.approx(rb.scheduled_reel_in_speed(params, table, w, r, 3.5))
    for pt in meas.points:
        lo, hi = ranges[(pt.wind_speed, pt.r)]
        assert lo - 1e-9 <= pt.reel_in_speed <= hi + 1e-9
    assert len(meas.points) == 146
    assert meas.reel_in_speeds == pytest.approx((0.8, 3.5))
    lo, hi = meas.range("rho")
    assert 0.95 < lo < 0.97 and 1.12 < hi < 1.14  # measured 0.957, 1.130
    assert all(abs(p.phi_rel - 0.5 * math.pi) < 0.35 for p in meas.points)
    b = meas.velocity_angle_bounds()
    assert b.r_dot == pytest.approx((-3.5, -0.8))
    assert 2.9 < b.tangent_wind[0] < 3.1  # measured 2.99 m/s (old box: 2.54)


@pytest.mark.slow
def test_defaults_certified_over_the_flown_speeds(cert: dict) -> None:
    """Both flown loops are certified over the speeds the schedule flies, W = 3-16 m/s."""
    assert cert["certified"]
    e, va = cert["elevation"], cert["velocity_angle"]
    assert e["gains"]["kappa"] == [0.3, 1.5] and va["gains"]["k_c"] == 0.6
    assert e["feasible"] and e["all_hurwitz"] and 0.08 < e["margin"] < 0.11  # 0.094
    assert 0.08 < e["decay_rate"] < 0.11  # 0.093 1/s
    assert va["feasible"] and 0.09 < va["margin"] < 0.11  # 0.100
    assert e["bounds"]["r_dot"] == pytest.approx([-3.5, -0.8])
    assert e["bounds"]["rho"][0] > e["rho_floor"] and not e["points_below_rho_floor"]
    # the elevation loop is limited at the shortest line with rho_min
    rho_min = cert["measurement"]["rho"]["min"]
    limiting = [e["vertices"][i] for i in e["limiting"]]
    assert any(v["r"] == 50.0 and v["rho"] == rho_min for v in limiting)
    a_min = cert["measurement"]["tangent_wind_over_r"][0]
    assert all(va["vertices"][i]["wa_p_over_r"] == a_min for i in va["limiting"])
    json.dumps(cert)  # JSON-ready


# ------------------------------------------------------------------ the first certificate's box


@pytest.mark.slow
def test_measured_rho_range(meas_box: rb.BoxMeasurement) -> None:
    meas = meas_box
    lo, hi = meas.range("rho")
    assert lo < 1.0 < hi
    assert 0.15 < lo < 0.25 and 1.05 < hi < 1.2  # measured 0.181, 1.130 (module docstring)
    near = [p.rho for p in meas.points if abs(p.phi_rel - 0.5 * math.pi) < 0.2]
    assert len(near) > 50 and 0.95 < min(near) and max(near) < 1.15
    # the collapse is deep in the window, in light wind
    p_lo, _ = meas.extremes("rho")
    assert p_lo.phi_rel < 0.5 and p_lo.wind_speed <= 5.0
    assert all(p.rho > 0.65 for p in meas.points if p.wind_speed >= 6.0)
    # C is -d theta_ddot / d delta of the model: positive everywhere (derived sign)
    assert all(p.c_theta > 0.0 and p.c_hat > 0.0 for p in meas.points)
    # grid points without a static position are light-wind ones (and listed)
    assert meas.missing and all(w <= 4.0 for w, _, _ in meas.missing)
    assert len(meas.points) + len(meas.missing) == len(meas.box.wind_speeds) * 3 * 6


@pytest.mark.slow
def test_measured_velocity_angle_bounds(meas_box: rb.BoxMeasurement) -> None:
    meas = meas_box
    b = meas.velocity_angle_bounds()
    assert b.r == (50.0, 150.0) and b.r_dot == (-3.5, 0.0)
    # |W_a^p| is the tangential wind: at most the wind speed, at least its part off the line
    assert 2.0 < b.tangent_wind[0] < 3.0 and 15.9 < b.tangent_wind[1] <= 16.0 + 1e-6
    assert all(p.tangent_wind <= p.wind_speed * (1 + 1e-9) for p in meas.points)
    assert all(p.k_inertia < p.k_wing for p in meas.points)  # m_i > m
    assert b.steering_gain[0] == pytest.approx(min(p.k_inertia for p in meas.points))
    assert b.steering_gain[1] == pytest.approx(max(p.k_wing for p in meas.points))


@pytest.mark.slow
def test_defaults_elevation_not_certified_over_the_box(cert_box: dict) -> None:
    """The first certificate's finding: the flown kappa = [0.3, 1.5] fails over the old box
    because of the rho collapse in light wind; the r = 50 m vertices with rho_min are not
    Hurwitz."""
    cert = cert_box
    e = cert["elevation"]
    assert e["schedule"] == "scheduled" and e["gains"]["kappa"] == [0.3, 1.5]
    assert e["n_vertices"] == 8 and e["n_states"] == 4 and not e["integrator"]
    assert not e["feasible"] and not e["all_hurwitz"] and not cert["certified"]
    assert e["limiting_reason"] == "not Hurwitz"
    rho_min = cert["measurement"]["rho"]["min"]
    for i in e["limiting"]:
        assert e["vertices"][i]["rho"] == rho_min
    assert {e["vertices"][i]["r"] for i in e["limiting"]} >= {50.0}
    # rho kappa_1 < g sin(theta_ref) / r_min is why (a vertex cannot hold gravity)
    assert rho_min * 0.3 < G * math.sin(1.0) / 50.0
    # certified for rho down to about 0.55 with the rest of the box kept
    assert 0.5 < e["rho_floor"] < 0.6
    below = e["points_below_rho_floor"]
    assert below and all(w["wind_speed"] <= 5.0 and w["reel_in_speed"] < 0.6 for w in below)


@pytest.mark.slow
def test_defaults_velocity_angle_certified(cert_box: dict) -> None:
    cert = cert_box
    va = cert["velocity_angle"]
    assert va["gains"] == {"k_c": 0.6, "k_theta": -2.5}
    assert va["feasible"] and va["all_hurwitz"] and va["margin"] > 1e-3
    assert va["decay_rate"] > 0.0 and len(va["spectral_abscissa"]) == 4
    assert va["bounds"]["K"] == cert["measurement"]["steering_gain"]
    assert cert["elevation"]["bounds"]["rho"] == [
        cert["measurement"]["rho"]["min"],
        cert["measurement"]["rho"]["max"],
    ]
    # the slow corner |W_a^p|_min / r_max binds it
    a_min = cert["measurement"]["tangent_wind_over_r"][0]
    assert all(va["vertices"][i]["wa_p_over_r"] == a_min for i in va["limiting"])
    json.dumps(cert)  # JSON-ready


@pytest.mark.slow
def test_velocity_angle_paper_gain(params: SystemParams) -> None:
    """The paper's K_c = 0.28: Hurwitz at every vertex but no common P over 3-16 m/s (either
    speed range); certified over 5-16 m/s."""
    for box in (None, OLD_BOX):
        rows = ce.scan_velocity_angle_gain(params, [0.28, 0.6], box)
        assert [r["feasible"] for r in rows] == [False, True]
        assert rows[0]["max_spectral_abscissa"] < 0.0
    winds5 = (5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 16.0)
    for box in (
        rb.OperatingBox(wind_speeds=winds5),
        rb.OperatingBox(wind_speeds=winds5, speeds="box"),
    ):
        rows5 = ce.scan_velocity_angle_gain(params, [0.28, 0.6], box)
        assert [r["feasible"] for r in rows5] == [True, True]


@pytest.mark.slow
def test_certificate_reads_the_flown_gains(params: SystemParams) -> None:
    """Gains come from params.control.retraction: larger scheduled gains (found by the scan)
    are certified over the old box, with the integrator too (5 states)."""
    p = replace_path(params, "control.retraction.scheduled_gains", [2.0, 6.0])
    c = _certify(p, OLD_BOX)
    assert c["elevation"]["gains"]["kappa"] == [2.0, 6.0] and c["elevation"]["feasible"]
    assert c["certified"]
    mats = rb.scheduled_elevation_vertices(
        2.0, 6.0, rb.measure_box(p, OLD_BOX).scheduled_bounds(), p.actuator
    ).matrices
    assert max(c["elevation"]["spectral_abscissa"]) == pytest.approx(
        max(rb.spectral_abscissa(a) for a in mats)
    )
    pi = replace_path(p, "control.retraction.integral_gain", 0.05)
    ci = ce.certify(pi, OLD_BOX)
    assert ci["elevation"]["n_states"] == 5 and ci["elevation"]["integrator"]
    assert ci["elevation"]["feasible"]
    # the ground unit's view is enough (no oracle): the same measurement
    assert rb.measure_box(ground_view(params)) is rb.measure_box(params)
    pk = replace_path(params, "control.retraction.gain", 0.28)
    assert ce.certify(pk)["velocity_angle"]["gains"]["k_c"] == 0.28
    # the fixed gains: the paper's loop with C = c_r / r, 16 vertices with the integral; not
    # certified over either speed range
    pf = replace_path(params, "control.retraction.elevation_gains", "fixed")
    pf = replace_path(pf, "control.retraction.integral_gain", 0.05)
    for box in (None, OLD_BOX):
        cf = ce.certify(pf, box)["elevation"]
        assert cf["schedule"] == "fixed" and cf["n_vertices"] == 16 and cf["n_states"] == 5
        assert cf["gains"]["k"] == [1.4, 4.6] and not cf["feasible"]


@pytest.mark.slow
def test_two_axis_check_of_the_defaults(cert: dict, cert_box: dict) -> None:
    """Beyond eqn:QuadStabCrit: the nonlinear model's two-axis linearization closed with the
    flown law is unstable at some static positions (the heading, which this law does not
    steer): over the flown speeds at 9 of 146 points, at 3-4.5 m/s and at 6 m/s (r = 150 m);
    over the old box at 40 of 200, all in winds up to 5 m/s."""
    nl = cert["elevation"]["nonlinear_check"]
    assert nl["n_points"] == cert["measurement"]["n_points"] == 146
    assert nl["n_unstable"] == 9
    assert {u["wind_speed"] for u in nl["unstable_at"]} == {3.0, 3.5, 4.0, 4.5, 6.0}
    assert "nonlinear_check_feedforward" in cert["elevation"]
    nl = cert_box["elevation"]["nonlinear_check"]
    assert nl["n_unstable"] > 0 and nl["n_points"] == cert_box["measurement"]["n_points"]
    assert all(u["wind_speed"] <= 5.0 for u in nl["unstable_at"])


@pytest.mark.slow
def test_cli(tmp_path, capsys, monkeypatch) -> None:
    from kite_gu.apps import certify as app

    monkeypatch.setattr(ce, "certify", _certify)  # the certificates asked before, not again

    assert app.main([]) == 0  # both loops certified over the speeds the schedule flies
    out = capsys.readouterr().out
    for text in ("rho = C / C_hat", "kappa = [0.3, 1.5]", "K_c = 0.6", "certified (feasible)"):
        assert text in out
    assert "speeds = schedule" in out
    assert app.main(["--speeds", "box"]) == 1  # the old box: the elevation loop is not
    assert "speeds = box" in capsys.readouterr().out
    good = tmp_path / "good.yaml"
    good.write_text("control:\n  retraction:\n    scheduled_gains: [2.0, 6.0]\n")
    js = tmp_path / "cert.json"
    assert app.main(["--params", str(good), "--speeds", "box", "--json", str(js)]) == 0
    assert json.loads(js.read_text())["certified"] is True
    bad = tmp_path / "bad.yaml"
    bad.write_text("control:\n  retraction:\n    gain: -1.0\n")
    assert app.main(["--params", str(bad)]) == 2
    assert app.main(["--params", str(tmp_path / "missing.yaml")]) == 2
    assert app.main(["--box", "reel_in_speed_max=-1"]) == 2
    assert app.main(["--box", "requested_speed_min=4"]) == 2
    capsys.readouterr()
