"""Frames G and L of the paper: eqn:WingPos, eqn:A_LG, eqn:L_Vp, eqn:L_W."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kite_gu.core import frames


def _angle_grid() -> list[tuple[float, float]]:
    """A grid over the elevation/azimuth range plus seeded random angles (deterministic)."""
    grid = [
        (th, ph) for th in np.linspace(-1.5, 1.5, 7) for ph in np.linspace(-math.pi, math.pi, 9)
    ]
    rng = np.random.default_rng(20240601)
    grid += [
        (float(th), float(ph))
        for th, ph in zip(
            rng.uniform(-1.5, 1.5, 40), rng.uniform(-math.pi, math.pi, 40), strict=True
        )
    ]
    return grid


ANGLES = _angle_grid()


@pytest.mark.parametrize("theta, phi", ANGLES[::5])
def test_a_lg_is_a_rotation(theta: float, phi: float) -> None:
    A = frames.a_lg(theta, phi)
    assert A.shape == (3, 3)
    np.testing.assert_allclose(A @ A.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(A) == pytest.approx(1.0, abs=1e-14)
    # Right handed (N, E, D): e_N x e_E = e_D.
    np.testing.assert_allclose(np.cross(A[0], A[1]), A[2], atol=1e-14)


def test_a_lg_all_grid_points_orthonormal() -> None:
    for theta, phi in ANGLES:
        A = frames.a_lg(theta, phi)
        assert np.max(np.abs(A @ A.T - np.eye(3))) < 1e-14, (theta, phi)
        assert abs(np.linalg.det(A) - 1.0) < 1e-14, (theta, phi)


def test_a_lg_hand_computed_point() -> None:
    """theta = pi/6, phi = pi/3: sin(theta) = 1/2, cos(theta) = sqrt3/2, sin(phi) = sqrt3/2,
    cos(phi) = 1/2, written into the rows of eqn:A_LG by hand."""
    s3 = math.sqrt(3.0)
    e_n = [-1 / 4, -s3 / 4, s3 / 2]  # [-cos phi sin theta, -sin phi sin theta, cos theta]
    e_e = [-s3 / 2, 1 / 2, 0.0]  # [-sin phi, cos phi, 0]
    e_d = [-s3 / 4, -3 / 4, -1 / 2]  # [-cos phi cos theta, -sin phi cos theta, -sin theta]
    A = frames.a_lg(math.pi / 6, math.pi / 3)
    np.testing.assert_allclose(A[0], e_n, atol=1e-15)
    np.testing.assert_allclose(A[1], e_e, atol=1e-15)
    np.testing.assert_allclose(A[2], e_d, atol=1e-15)
    # The position at that point is r [sqrt3/4, 3/4, 1/2]: e_D = -p/|p|.
    np.testing.assert_allclose(
        frames.wing_position(math.pi / 6, math.pi / 3, 2.0), [s3 / 2, 1.5, 1]
    )


@pytest.mark.parametrize("theta, phi", ANGLES[::3])
def test_e_d_points_from_the_wing_to_the_ground_unit(theta: float, phi: float) -> None:
    p = frames.wing_position(theta, phi, 73.0)
    e_d = frames.a_lg(theta, phi).T @ np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(e_d, -p / np.linalg.norm(p), atol=1e-14)
    # e_E is horizontal and e_N has a non-negative vertical component (towards the zenith).
    e_n, e_e = frames.a_lg(theta, phi)[:2]
    assert e_e[2] == 0.0
    assert e_n[2] >= 0.0


def _trajectory(t: float) -> tuple[float, float, float]:
    """A smooth trajectory (theta, phi, r) that sweeps elevation, azimuth and length."""
    return (
        0.5 + 0.3 * math.sin(0.7 * t),
        0.2 + 0.9 * math.sin(0.4 * t + 0.3),
        80.0 + 10.0 * math.cos(0.5 * t),
    )


def _trajectory_rates(t: float) -> tuple[float, float, float]:
    return (
        0.3 * 0.7 * math.cos(0.7 * t),
        0.9 * 0.4 * math.cos(0.4 * t + 0.3),
        -10.0 * 0.5 * math.sin(0.5 * t),
    )


@pytest.mark.parametrize("t", [0.0, 0.8, 2.1, 3.7, 5.0, 9.3])
def test_local_velocity_is_the_rotated_derivative_of_the_position(t: float) -> None:
    """eqn:L_Vp: v_L = A_LG d/dt p(t), with d/dt p from central differences.

    Tolerance: the central-difference truncation error is h^2/6 |p'''| <= 1e-10/6 * ~100 m/s^3
    ~ 2e-9 m/s and the round-off is about eps |p| / h = 2.2e-16 * 90 m / 1e-5 s ~ 2e-9 m/s, so
    1e-6 m/s is three orders above the numerical error and far below any formula error
    (velocities are metres per second here).
    """
    h = 1e-5
    p_plus = frames.wing_position(*_trajectory(t + h))
    p_minus = frames.wing_position(*_trajectory(t - h))
    v_ground_fd = (p_plus - p_minus) / (2.0 * h)
    theta, phi, r = _trajectory(t)
    theta_dot, phi_dot, r_dot = _trajectory_rates(t)
    v_local = frames.local_velocity(theta, r, theta_dot, phi_dot, r_dot)
    np.testing.assert_allclose(v_local, frames.a_lg(theta, phi) @ v_ground_fd, atol=1e-6)
    np.testing.assert_allclose(
        frames.ground_velocity(theta, phi, r, theta_dot, phi_dot, r_dot), v_ground_fd, atol=1e-6
    )
    # Hand check of the component order [r theta_dot, r cos(theta) phi_dot, -r_dot].
    assert v_local[0] == pytest.approx(r * theta_dot)
    assert v_local[1] == pytest.approx(r * math.cos(theta) * phi_dot)
    assert v_local[2] == pytest.approx(-r_dot)


@pytest.mark.parametrize("theta, phi", ANGLES[1::4])
def test_local_wind_is_the_rotated_ground_wind(theta: float, phi: float) -> None:
    for w0, phi_w in [(5.0, 0.0), (8.0, 0.7), (12.0, -2.5)]:
        w_ground = np.array([w0 * math.cos(phi_w), w0 * math.sin(phi_w), 0.0])
        np.testing.assert_allclose(
            frames.local_wind(theta, phi, w0, phi_w),
            frames.a_lg(theta, phi) @ w_ground,
            atol=1e-13,
        )


def test_local_wind_hand_values() -> None:
    # Kite straight downwind (phi = phi_W): the wind has no east component, its north
    # component is -W0 sin(theta) and its down component -W0 cos(theta).
    th = 0.4
    np.testing.assert_allclose(
        frames.local_wind(th, 0.3, 6.0, 0.3), [-6 * math.sin(th), 0.0, -6 * math.cos(th)]
    )
    # At the left border (phi - phi_W = pi/2) the wind blows towards local west.
    np.testing.assert_allclose(frames.local_wind(th, math.pi / 2, 6.0, 0.0), [0, -6, 0], atol=1e-15)


@pytest.mark.parametrize("theta, phi", ANGLES[::2])
def test_spherical_from_position_inverts_wing_position(theta: float, phi: float) -> None:
    for r in (1.0, 57.3, 800.0):
        th, ph, rr = frames.spherical_from_position(frames.wing_position(theta, phi, r))
        assert th == pytest.approx(theta, abs=1e-12)
        assert rr == pytest.approx(r, rel=1e-14)
        # Azimuth modulo 2 pi (phi = -pi and +pi are the same point).
        assert math.remainder(ph - phi, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_to_local_and_to_ground_are_inverse_and_match_a_lg() -> None:
    rng = np.random.default_rng(7)
    for theta, phi in ANGLES[::2]:
        v = rng.normal(size=3) * 10.0
        A = frames.a_lg(theta, phi)
        local = np.array(frames.to_local(theta, phi, *v))
        np.testing.assert_allclose(local, A @ v, atol=1e-12)
        np.testing.assert_allclose(frames.to_ground(theta, phi, *local), v, atol=1e-12)
        np.testing.assert_allclose(np.array(frames.to_ground(theta, phi, *v)), A.T @ v, atol=1e-12)
        np.testing.assert_allclose(
            frames.to_local(theta, phi, *frames.to_ground(theta, phi, *v)), v, atol=1e-12
        )
