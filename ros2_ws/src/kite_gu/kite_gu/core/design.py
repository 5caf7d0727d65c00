"""Linear design of the elevation controller (``ssec:Elevation_Dynamics_Based_Retraction``).

The elevation dynamics linearized at ``theta_ref`` (``eqn:UncertainLinSystem``) in the error
coordinates ``x' = [theta_ref - theta, -theta_dot]``, and an LQ state feedback
``delta_ref = -K_SF x'`` (``eqn:K_statefeedback``) with identity weights as in the paper.

Sign: Proposition 1 gives ``theta_ddot = -C delta - ...`` with ``C > 0``, so
``d/dt(-theta_dot) = +C delta + ...``: the input column is ``[0, +C]`` in these coordinates.
The paper prints ``[0, -C]``, and its negative table gains go with that printed sign; the model
here decides (``input_sign``), see docs/model.md.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_continuous_are


def elevation_model(
    theta_ref: float,
    r: float,
    r_dot: float,
    c_theta: float,
    g: float = 9.81,
    input_sign: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of ``eqn:UncertainLinSystem``; ``input_sign = -1`` gives the printed B."""
    a = np.array([[0.0, 1.0], [g * math.sin(theta_ref) / r, -2.0 * r_dot / r]])
    b = np.array([[0.0], [input_sign * c_theta]])
    return a, b


def lqr(
    a: np.ndarray, b: np.ndarray, q: np.ndarray | None = None, r: np.ndarray | None = None
) -> np.ndarray:
    """Continuous-time LQ gain ``K`` (``u = -K x``) for weights ``q`` and ``r`` (identity by
    default)."""
    n, mi = b.shape
    q = np.eye(n) if q is None else np.asarray(q, dtype=float)
    r = np.eye(mi) if r is None else np.asarray(r, dtype=float)
    p = solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ p)
