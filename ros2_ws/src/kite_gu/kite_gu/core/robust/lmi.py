"""The common quadratic Lyapunov function of a set of vertex matrices (``eqn:QuadStabCrit``),
solved with cvxpy, and the tests of both retraction controllers over given bounds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import matrix_balance

from ..params import ActuatorParams
from .bounds import UncertaintyBounds, bounds_from_ranges
from .loops import spectral_abscissa
from .vertices import Vertices, elevation_vertices, velocity_angle_vertices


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
