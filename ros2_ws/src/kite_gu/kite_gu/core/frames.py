"""Frames G and L and the spherical conversions of the paper.

Scalar kernels (``njit``, returning tuples) are what the plant model calls in its inner loop;
the array functions below them are the same formulas for users and tests.

References: ``eqn:WingPos`` (position), ``eqn:A_LG`` (rotation G -> L), ``eqn:L_Vp`` (velocity
in L), ``eqn:L_W`` (wind in L).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def local_axes(theta: float, phi: float):
    """Rows of ``A_LG`` (``eqn:A_LG``): ``e_N``, ``e_E``, ``e_D`` expressed in G."""
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(phi), math.cos(phi)
    e_n = (-cp * st, -sp * st, ct)
    e_e = (-sp, cp, 0.0)
    e_d = (-cp * ct, -sp * ct, -st)
    return e_n, e_e, e_d


@njit(cache=True)
def to_local(theta: float, phi: float, vx: float, vy: float, vz: float):
    """Components in L (N, E, D) of a vector given in G: ``A_LG v``."""
    e_n, e_e, e_d = local_axes(theta, phi)
    return (
        e_n[0] * vx + e_n[1] * vy + e_n[2] * vz,
        e_e[0] * vx + e_e[1] * vy,
        e_d[0] * vx + e_d[1] * vy + e_d[2] * vz,
    )


@njit(cache=True)
def to_ground(theta: float, phi: float, vn: float, ve: float, vd: float):
    """Components in G of a vector given in L: ``A_LG^T v``."""
    e_n, e_e, e_d = local_axes(theta, phi)
    return (
        e_n[0] * vn + e_e[0] * ve + e_d[0] * vd,
        e_n[1] * vn + e_e[1] * ve + e_d[1] * vd,
        e_n[2] * vn + e_d[2] * vd,
    )


# ----------------------------------------------------------------------------- array API


def a_lg(theta: float, phi: float) -> np.ndarray:
    """Rotation matrix ``A_LG`` (``eqn:A_LG``): ``v_L = A_LG @ v_G``."""
    return np.array(local_axes(theta, phi))


def wing_position(theta: float, phi: float, r: float) -> np.ndarray:
    """Wing position in G (``eqn:WingPos``) [m]."""
    ct = math.cos(theta)
    return np.array([r * math.cos(phi) * ct, r * math.sin(phi) * ct, r * math.sin(theta)])


def local_velocity(
    theta: float, r: float, theta_dot: float, phi_dot: float, r_dot: float
) -> np.ndarray:
    """Wing velocity in L (``eqn:L_Vp``): ``[r theta_dot, r cos(theta) phi_dot, -r_dot]``."""
    return np.array([r * theta_dot, r * math.cos(theta) * phi_dot, -r_dot])


def ground_velocity(
    theta: float, phi: float, r: float, theta_dot: float, phi_dot: float, r_dot: float
) -> np.ndarray:
    """Wing velocity in G [m/s]."""
    v = local_velocity(theta, r, theta_dot, phi_dot, r_dot)
    return np.array(to_ground(theta, phi, v[0], v[1], v[2]))


def local_wind(theta: float, phi: float, w0: float, phi_w: float) -> np.ndarray:
    """Horizontal wind of speed ``w0`` towards ``phi_w`` in L (``eqn:L_W``)."""
    d = phi - phi_w
    return np.array(
        [
            -w0 * math.cos(d) * math.sin(theta),
            -w0 * math.sin(d),
            -w0 * math.cos(d) * math.cos(theta),
        ]
    )


def spherical_from_position(p: np.ndarray) -> tuple[float, float, float]:
    """Inverse of ``eqn:WingPos``: ``(theta, phi, r)`` of a position in G."""
    x, y, z = (float(v) for v in p)
    r = math.sqrt(x * x + y * y + z * z)
    return math.asin(z / r), math.atan2(y, x), r
