"""Robust stability of the retraction controllers (kite_gu.core.robust, eqn:QuadStabCrit)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from kite_gu.core import robust as rb
from kite_gu.core.errors import ConfigError

# Paper operating point of the LQ design (notes: r near 150 m, reel-in 2.5 m/s, C near 0.15)
OP = {"theta_ref": 1.0, "r": 150.0, "r_dot": -2.5, "c_theta": 0.15, "g": 9.81}
# LQ gains at OP computed with scipy's CARE (identity weights); the paper prints [-1.4, -4.6]
LQ_AT_OP = (1.43206, 4.71037)


# ------------------------------------------------------------------ closed-loop matrices


def test_velocity_angle_matrix_entries() -> None:
    a = rb.velocity_angle_closed_loop(
        0.3, -2.0, 4.0, 6.0, r=100.0, omega_cl=50.0, zeta_cl=0.5, k_delta=2.0
    )
    # |W_a^p| / r = 0.06
    expected = np.array(
        [
            [-0.12, -0.06, 0.0, 0.0],
            [0.24, 0.12, -8.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 750.0, -2500.0, -50.0],
        ]
    )
    np.testing.assert_allclose(a, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_elevation_matrix_entries(sign: float) -> None:
    a = rb.elevation_closed_loop(
        1.5, 4.0, 100.0, -2.0, 0.2, 0.8, 50.0, 0.5, 2.0, 9.81, input_sign=sign
    )
    expected = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [9.81 * math.sin(0.8) / 100.0, 0.04, sign * 0.4, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-3750.0, -10000.0, -2500.0, -50.0],
        ]
    )
    np.testing.assert_allclose(a, expected, rtol=1e-12, atol=1e-12)


def _jacobian(f, x0: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = [(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(len(x0))]
    return np.array(cols).T


def test_elevation_sign_matches_proposition_1() -> None:
    """Jacobian of the nonlinear Proposition 1 + actuator loop in x'' = [theta_ref - theta,
    -theta_dot, delta_m, delta_m_dot] equals A_cl with input_sign = +1 (not the printed -1)."""
    k1, k2, r, r_dot, c, th_ref, w, z, kd, g = 1.4, 4.6, 120.0, -2.0, 0.2, 1.0, 78.0, 0.7, 1.0, 9.81
    delta_eq = -g * math.cos(th_ref) / (r * c)  # equilibrium steering of Proposition 1

    def f(x: np.ndarray) -> np.ndarray:
        theta, theta_dot = th_ref - x[0], -x[1]
        dm, dm_dot = x[2] + delta_eq / kd, x[3]
        theta_ddot = -c * kd * dm - (g * math.cos(theta) + 2.0 * theta_dot * r_dot) / r
        delta_ref = delta_eq / kd - (k1 * x[0] + k2 * x[1])
        dm_ddot = w**2 * delta_ref - 2 * z * w * dm_dot - w**2 * dm
        return np.array([-theta_dot, -theta_ddot, dm_dot, dm_ddot])

    jac = _jacobian(f, np.zeros(4))
    derived = rb.elevation_closed_loop(k1, k2, r, r_dot, c, th_ref, w, z, kd, g, input_sign=1.0)
    printed = rb.elevation_closed_loop(k1, k2, r, r_dot, c, th_ref, w, z, kd, g, input_sign=-1.0)
    np.testing.assert_allclose(jac, derived, rtol=1e-6, atol=1e-6)
    assert abs(jac[1, 2] - printed[1, 2]) > 0.3  # the printed -C does not match


def test_velocity_angle_matrix_matches_its_derivation() -> None:
    """Jacobian of eqn:TH_dyn_smpl (as r theta_dot = |W_a^p| cos(gamma_r)), eqn:GA_Ref_Retract,
    gamma_dot = K K_delta delta_m (K > 0) and the actuator loop equals the printed matrix."""
    k_c, k_th, K, wp, r, w, z, kd, th_ref = 0.28, -2.5, 5.0, 6.0, 100.0, 78.0, 0.7, 1.0, 1.0

    def f(x: np.ndarray) -> np.ndarray:
        theta = th_ref - x[0]
        gamma_ref = k_th * (th_ref - theta) + math.pi / 2
        gamma = gamma_ref - x[1]
        theta_dot = wp / r * math.cos(gamma)
        gamma_dot = K * kd * x[2]
        gamma_ref_dot = -k_th * theta_dot
        dm_ddot = w**2 * (k_c * x[1]) - 2 * z * w * x[3] - w**2 * x[2]
        return np.array([-theta_dot, gamma_ref_dot - gamma_dot, x[3], dm_ddot])

    jac = _jacobian(f, np.zeros(4))
    a = rb.velocity_angle_closed_loop(k_c, k_th, K, wp, r=r, omega_cl=w, zeta_cl=z, k_delta=kd)
    np.testing.assert_allclose(jac, a, rtol=1e-6, atol=1e-6)


def test_velocity_angle_keyword_only_r() -> None:
    with pytest.raises(TypeError):
        rb.velocity_angle_closed_loop(0.28, -2.5, 5.0, 6.0, 78.0, 0.7, 1.0)  # type: ignore[misc]


# ------------------------------------------------------------------ LQ design


def test_lq_printed_sign_reproduces_table_gains() -> None:
    k = rb.lq_design_at(**OP, input_sign=-1.0)
    np.testing.assert_allclose(k, [-LQ_AT_OP[0], -LQ_AT_OP[1]], atol=1e-4)
    assert abs(abs(k[0]) - 1.43) < 0.1 and k[0] < 0
    assert abs(k[1] + 4.7) < 0.3 and abs(k[1] + 4.6) < 0.3  # table: -4.6


def test_lq_derived_sign_gives_positive_gains() -> None:
    kp = rb.lq_design_at(**OP, input_sign=1.0)
    km = rb.lq_design_at(**OP, input_sign=-1.0)
    np.testing.assert_allclose(kp, -km, rtol=1e-10)
    assert kp[0] > 0 and kp[1] > 0
    np.testing.assert_allclose(kp, LQ_AT_OP, atol=1e-4)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_lq_closed_loop_hurwitz_only_with_matching_sign(sign: float) -> None:
    k1, k2 = rb.lq_design_at(**OP, input_sign=sign)
    args = (OP["r"], OP["r_dot"], OP["c_theta"], OP["theta_ref"])
    matching = rb.elevation_closed_loop(k1, k2, *args, g=OP["g"], input_sign=sign)
    opposite = rb.elevation_closed_loop(k1, k2, *args, g=OP["g"], input_sign=-sign)
    assert rb.spectral_abscissa(matching) < -0.05
    assert rb.spectral_abscissa(opposite) > 0.05


# ------------------------------------------------------------------ bounds


def test_default_bounds_values() -> None:
    b = rb.bounds_from_ranges()
    assert b.r == (50.0, 150.0) and b.r_dot == (-4.0, -0.5)
    np.testing.assert_allclose(b.apparent_wind, (math.hypot(4.5, 0.5), math.hypot(8.0, 4.0)))
    np.testing.assert_allclose(b.tangent_wind, (4.5 * math.cos(0.3), 8.0))
    kmax = 1.2 * 0.85 * 9.0 * math.hypot(8, 4) / (2 * 2.45 * 2.7) * (1 + 1 / 9) ** 2
    kmin = 1.2 * 0.6 * 9.0 * math.hypot(4.5, 0.5) / (2 * 2.45 * 2.7) * (1 + 1 / 25) ** 2
    np.testing.assert_allclose(b.steering_gain, (kmin, kmax), rtol=1e-12)
    crmax = 1.2 * 9.0 * 0.85 / (2 * 2.45 * 2.7) * (1 + 1 / 9) * 8.0 * math.hypot(8, 4)
    np.testing.assert_allclose(b.c_r[1], crmax, rtol=1e-12)
    # the paper's C of about 0.15 at r = 150 m lies inside the C interval of that length
    assert b.c_r[0] / 150.0 < 0.15 < b.c_r[1] / 150.0
    np.testing.assert_allclose(b.c_theta, (b.c_r[0] / 150.0, b.c_r[1] / 50.0))


def test_uncertainty_record_validates() -> None:
    with pytest.raises(ConfigError, match="r_min"):
        rb.RetractionUncertainty(r_min=-1.0)
    with pytest.raises(ValueError, match="wind_speed"):
        rb.bounds_from_ranges(rb.RetractionUncertainty(wind_speed_min=9.0))


def test_vertex_counts_and_coords() -> None:
    b = rb.bounds_from_ranges()
    assert len(rb.velocity_angle_vertices(0.28, -2.5, b).matrices) == 4
    scaled = rb.elevation_vertices(1.4, 4.6, b)
    box = rb.elevation_vertices(1.4, 4.6, b, coords="box")
    assert len(scaled.matrices) == len(box.matrices) == 8
    # box coordinates contain the non-physical corner "r = 50 m with the C of r = 150 m"
    c_box = {round(p["c_theta"], 12) for p in box.params}
    assert round(b.c_r[0] / 150.0, 12) in c_box and round(b.c_r[1] / 50.0, 12) in c_box
    with pytest.raises(ValueError):
        rb.elevation_vertices(1.4, 4.6, b, coords="polar")


# ------------------------------------------------------------------ LMI


def _assert_certificate(mats, p: np.ndarray) -> None:
    """Independent of the solver: P = P^T > 0 and every A_i^T P + P A_i < 0 (numpy)."""
    np.testing.assert_allclose(p, p.T, rtol=0, atol=1e-12 * np.max(np.abs(p)))
    assert np.min(np.linalg.eigvalsh(p)) > 0.0
    for a in mats:
        assert np.max(np.linalg.eigvalsh(a.T @ p + p @ a)) < 0.0


@pytest.fixture(scope="module")
def bounds() -> rb.UncertaintyBounds:
    return rb.bounds_from_ranges()


def test_elevation_paper_gains_robust(bounds: rb.UncertaintyBounds) -> None:
    verts = rb.elevation_vertices(1.4, 4.6, bounds, input_sign=1.0)
    res = rb.quadratic_stability(verts)
    assert res.feasible, res
    assert res.all_hurwitz and res.margin > 1e-4
    _assert_certificate(verts.matrices, res.P)
    # the vertices cover the uncertainty: random physical points satisfy the same inequality
    rng = np.random.default_rng(1)
    for _ in range(200):
        r = rng.uniform(*bounds.r)
        a = rb.elevation_closed_loop(
            1.4, 4.6, r, rng.uniform(*bounds.r_dot), rng.uniform(*bounds.c_r) / r, 1.0
        )
        assert np.max(np.linalg.eigvalsh(a.T @ res.P + res.P @ a)) < 0.0


def test_elevation_printed_sign_with_table_gains_is_the_same_system(
    bounds: rb.UncertaintyBounds,
) -> None:
    res = rb.elevation_robust(-1.4, -4.6, bounds, input_sign=-1.0)
    assert res.feasible


def test_velocity_angle_paper_gains_robust(bounds: rb.UncertaintyBounds) -> None:
    verts = rb.velocity_angle_vertices(0.28, -2.5, bounds)
    res = rb.quadratic_stability(verts)
    assert res.feasible and res.all_hurwitz and res.margin > 1e-2
    _assert_certificate(verts.matrices, res.P)
    rng = np.random.default_rng(2)
    for _ in range(200):
        r = rng.uniform(*bounds.r)
        a = rb.velocity_angle_closed_loop(
            0.28, -2.5, rng.uniform(*bounds.steering_gain), rng.uniform(*bounds.tangent_wind), r=r
        )
        assert np.max(np.linalg.eigvalsh(a.T @ res.P + res.P @ a)) < 0.0


def test_velocity_angle_robust_over_wider_winds() -> None:
    wide = rb.RetractionUncertainty(wind_speed_min=3.0, lift_coefficient_min=0.5)
    assert rb.velocity_angle_robust(bounds=rb.bounds_from_ranges(wide)).feasible


@pytest.mark.parametrize(
    ("k1", "k2", "sign"),
    [(-1.4, -4.6, 1.0), (1.4, 4.6, -1.0), (1.4, 0.0, 1.0)],
    ids=["table-gains-derived-sign", "positive-gains-printed-sign", "no-rate-feedback"],
)
def test_elevation_non_robust_gains(bounds, k1: float, k2: float, sign: float) -> None:
    res = rb.elevation_robust(k1, k2, bounds, input_sign=sign)
    assert not res.feasible
    assert not res.all_hurwitz  # even a vertex is unstable


@pytest.mark.parametrize(("k_c", "k_theta"), [(0.28, 2.5), (-0.28, -2.5)])
def test_velocity_angle_non_robust_gains(bounds, k_c: float, k_theta: float) -> None:
    res = rb.velocity_angle_robust(k_c, k_theta, bounds)
    assert not res.feasible and not res.all_hurwitz


def test_hurwitz_vertices_without_common_lyapunov() -> None:
    """The table's elevation gains with W0 down to 4 m/s: every vertex is Hurwitz, yet no
    common P exists (r = 50 m with the highest C vs. r = 150 m with the lowest C)."""
    b = rb.bounds_from_ranges(rb.RetractionUncertainty(wind_speed_min=4.0))
    verts = rb.elevation_vertices(1.4, 4.6, b)
    res = rb.quadratic_stability(verts)
    assert res.all_hurwitz and not res.feasible and res.margin < 1e-6
    for a in verts.matrices:  # each vertex alone has its own Lyapunov matrix
        assert rb.quadratic_stability([a]).feasible


def test_textbook_pair_without_common_lyapunov() -> None:
    """A1 = [[-1, 3], [0, -1]] and A2 = A1^T are Hurwitz, their mean has eigenvalue +0.5."""
    a1 = np.array([[-1.0, 3.0], [0.0, -1.0]])
    res = rb.quadratic_stability([a1, a1.T])
    assert res.all_hurwitz and not res.feasible
    assert rb.spectral_abscissa(0.5 * (a1 + a1.T)) > 0
    ok = rb.quadratic_stability([a1, np.array([[-1.0, 1.0], [0.0, -1.0]])])
    assert ok.feasible
    _assert_certificate([a1], ok.P)


def test_box_coordinates_are_conservative(bounds: rb.UncertaintyBounds) -> None:
    """Independent bounds on (1/r, r_dot/r, C) admit r = 50 m with the C of r = 150 m, where
    the table's gains cannot hold gravity: a vertex is unstable."""
    res = rb.elevation_robust(1.4, 4.6, bounds, coords="box")
    assert not res.feasible and not res.all_hurwitz


def test_verify_lyapunov_rejects_bad_p() -> None:
    a = np.array([[-1.0, 0.0], [0.0, -2.0]])
    assert rb.verify_lyapunov([a], np.eye(2))
    assert not rb.verify_lyapunov([a], -np.eye(2))
    assert not rb.verify_lyapunov([a], np.array([[1.0, 0.5], [0.0, 1.0]]))
    assert not rb.verify_lyapunov([np.array([[0.1, 0.0], [0.0, -1.0]])], np.eye(2))


def test_scs_agrees_on_feasible_case(bounds: rb.UncertaintyBounds) -> None:
    import cvxpy as cp

    if "SCS" not in cp.installed_solvers():
        pytest.skip("SCS not installed")
    res = rb.velocity_angle_robust(bounds=bounds, solver="SCS")
    assert res.solver == "SCS" and res.feasible


def test_unknown_solver_is_rejected(bounds: rb.UncertaintyBounds) -> None:
    with pytest.raises(ValueError, match="not installed"):
        rb.velocity_angle_robust(bounds=bounds, solver="NO_SUCH_SOLVER")


def test_record_roundtrip_defaults() -> None:
    u = rb.RetractionUncertainty()
    assert dataclasses.replace(u, wind_speed_min=5.0).wind_speed_min == 5.0
    assert u.wind_speed_min == 4.5 and u.r_min == 50.0 and u.r_max == 150.0
