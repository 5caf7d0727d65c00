"""Static positions of the wing at the border of the wind window
(``ssec:Velocity_Angle_Based_Retraction``).

With constant steering, wind and reel speed the point-mass model has equilibria at the side of
the wind window: ``theta_dot = phi_dot = 0`` and ``theta_ddot = phi_ddot = 0`` of
``eqn:EqnMot`` (with the line at constant speed, so at each line length a quasi-static point).
:func:`border_equilibrium` finds the position for a given steering input;
:func:`steering_for_elevation` the steering and azimuth that hold a given elevation (such as
``theta_ref = 1 rad``). Both report the linearized angular dynamics' eigenvalues, i.e. whether
the equilibrium is open-loop stable.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from . import model as m
from .params import SystemParams


@dataclass(frozen=True)
class Equilibrium:
    """A static wing position and what holds it there (SI units, radians)."""

    theta: float
    phi: float
    delta: float
    r: float
    r_dot: float
    wind_speed: float
    line_force: float
    alpha: float
    delta_alpha: float
    c_l: float
    e_eq: float
    apparent_wind: float
    eigenvalues: tuple[complex, ...]
    motor_torque: float
    """main motor torque [N m] that holds the reel speed constant (no drum acceleration)"""

    @property
    def stable(self) -> bool:
        """All eigenvalues of the linearized angular dynamics in the open left half plane."""
        return all(ev.real < 0.0 for ev in self.eigenvalues)


class _Problem:
    def __init__(self, params: SystemParams, r: float, r_dot: float, wind_speed: float | None):
        wp = params.wind
        speed = wp.speed if wind_speed is None else wind_speed
        calm = dataclasses.replace(
            params,
            wind=dataclasses.replace(
                wp, speed=speed, turbulence_intensity=0.0, gusts=(), direction_changes=()
            ),
        )
        self.params = calm
        self.packed = m.pack(calm)
        self.k_delta = calm.actuator.k_delta
        self.r, self.r_dot, self.speed = r, r_dot, speed
        w = np.zeros(m.N_WIND)
        w[m.W_SPEED], w[m.W_ZREF], w[m.W_SHEAR] = speed, wp.reference_height, wp.shear_exponent
        w[m.W_DIR], w[m.W_VEER], w[m.W_ZMIN] = wp.direction, wp.veer, wp.min_height
        self.w = w
        # buffers of static_accel, the solvers' residual (one compiled call, no allocation)
        self._x = self.state(0.0, 0.0, 0.0)
        self._xdot = np.empty(m.N_STATE)
        self._aux = np.empty(m.N_AUX)

    def state(self, theta, phi, delta, theta_dot=0.0, phi_dot=0.0):
        x = np.zeros(m.N_STATE)
        x[m.TH], x[m.PH], x[m.R], x[m.THD], x[m.PHD] = theta, phi, self.r, theta_dot, phi_dot
        x[m.RD], x[m.L], x[m.LD] = self.r_dot, self.r, self.r_dot
        x[m.DM] = delta / self.k_delta
        return x

    def accel(self, theta, phi, delta, theta_dot=0.0, phi_dot=0.0):
        xdot, aux = m.evaluate(
            self.state(theta, phi, delta, theta_dot, phi_dot), delta, 0.0, self.w, self.packed
        )
        return xdot[m.THD], xdot[m.PHD], aux

    def static_accel(self, theta, phi, delta) -> tuple[float, float]:
        """``(theta_ddot, phi_ddot)`` of the wing at rest at ``(theta, phi)`` with steering
        ``delta``: :meth:`accel` without its allocations (the same inputs to the same compiled
        model, so the same numbers), for the root finders' residuals."""
        x = self._x
        x[m.TH], x[m.PH], x[m.DM] = theta, phi, delta / self.k_delta
        p, ta, tcl, tcd = self.packed
        m.derivs(x, float(delta), 0.0, self.w, p, ta, tcl, tcd, self._xdot, self._aux)
        return self._xdot[m.THD], self._xdot[m.PHD]

    def jacobian(self, theta, phi, delta) -> np.ndarray:
        """Jacobian of (theta, phi, theta_dot, phi_dot) -> their derivatives, central
        differences."""
        z0 = np.array([theta, phi, 0.0, 0.0])
        jac = np.zeros((4, 4))
        for j in range(4):
            h = 1e-6
            zp, zm = z0.copy(), z0.copy()
            zp[j] += h
            zm[j] -= h
            fp = np.array([zp[2], zp[3], *self.accel(zp[0], zp[1], delta, zp[2], zp[3])[:2]])
            fm = np.array([zm[2], zm[3], *self.accel(zm[0], zm[1], delta, zm[2], zm[3])[:2]])
            jac[:, j] = (fp - fm) / (2 * h)
        return jac

    def result(self, theta, phi, delta) -> Equilibrium:
        _, _, aux = self.accel(theta, phi, delta)
        eig = np.linalg.eigvals(self.jacobian(theta, phi, delta))
        force = aux[m.A_FC] + aux[m.A_MI] * aux[m.A_RDD]  # line force with r_ddot = 0
        return Equilibrium(
            theta=float(theta),
            phi=float(phi),
            delta=float(delta),
            r=self.r,
            r_dot=self.r_dot,
            wind_speed=self.speed,
            line_force=float(force),
            alpha=float(aux[m.A_ALPHA]),
            delta_alpha=float(aux[m.A_DALPHA]),
            c_l=float(aux[m.A_CL]),
            e_eq=float(aux[m.A_CL] / aux[m.A_CDEQ]),
            apparent_wind=float(aux[m.A_WA]),
            eigenvalues=tuple(complex(e) for e in eig),
            motor_torque=float(force) * self.params.main_drum.radius,
        )


class NoEquilibrium(RuntimeError):
    """No static position exists (or none was found) for the given conditions."""


def _side(side: str) -> float:
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    return 1.0 if side == "left" else -1.0


def border_equilibrium(
    params: SystemParams,
    delta: float,
    r: float,
    r_dot: float = 0.0,
    wind_speed: float | None = None,
    side: str = "left",
    guess: tuple[float, float] | None = None,
) -> Equilibrium:
    """Static position ``(theta, phi)`` for steering ``delta`` [m] at line length ``r`` [m],
    reel-out speed ``r_dot`` [m/s] and wind speed (default ``params.wind.speed``)."""
    s = _side(side)
    pb = _Problem(params, r, r_dot, wind_speed)
    phi_w = params.wind.direction
    theta0, dphi0 = guess if guess is not None else (0.9, 0.5 * math.pi)

    def resid(z):
        thdd, phdd = pb.static_accel(z[0], phi_w + s * z[1], delta)
        return [thdd, phdd * math.cos(z[0])]

    from scipy.optimize import root  # here: scipy.optimize costs every node 0.4 s to import

    sol = root(resid, [theta0, dphi0], method="hybr", tol=1e-12)
    if not sol.success or not (0.0 < sol.x[0] < 0.5 * math.pi):
        raise NoEquilibrium(
            f"no border equilibrium for delta={delta} m, r={r} m, "
            f"r_dot={r_dot} m/s, W={pb.speed} m/s: {sol.message}"
        )
    return pb.result(sol.x[0], phi_w + s * sol.x[1], delta)


def steering_for_elevation(
    params: SystemParams,
    theta: float,
    r: float,
    r_dot: float = 0.0,
    wind_speed: float | None = None,
    side: str = "left",
) -> Equilibrium:
    """Steering ``delta`` and azimuth that hold the wing static at elevation ``theta`` [rad]."""
    if not 0.0 < theta < 0.5 * math.pi:
        raise ValueError(f"theta must be an elevation in (0, pi/2) rad, got {theta!r}")
    if not r > 0.0:
        raise ValueError(f"r must be a line length > 0 m, got {r!r}")
    s = _side(side)
    pb = _Problem(params, r, r_dot, wind_speed)
    phi_w = params.wind.direction

    def resid(z):
        thdd, phdd = pb.static_accel(theta, phi_w + s * z[1], s * z[0])
        return [thdd, phdd * math.cos(theta)]

    # Reeling in moves the equilibrium upwind of the border: try guesses from downwind of it
    # to well past it. Several solutions can exist; prefer a loaded line, then an angle of
    # attack inside the aerodynamic table, then the one nearest the border (phi - phi_W = pi/2).
    from scipy.optimize import root  # here: scipy.optimize costs every node 0.4 s to import

    a_lo, a_hi = params.wing.aero_alpha[0], params.wing.aero_alpha[-1]
    weight = params.wing.mass * params.environment.gravity
    best, best_key = None, None
    for dphi0 in np.linspace(0.3 * math.pi, 0.85 * math.pi, 12):
        for d0 in (-0.3, -0.8):
            sol = root(resid, [d0, dphi0], method="hybr", tol=1e-12)
            ok = sol.success and abs(sol.x[0]) < params.wing.span and 0 < sol.x[1] < math.pi
            if not ok or np.max(np.abs(resid(sol.x))) > 1e-8:
                continue
            aux = pb.accel(theta, phi_w + s * sol.x[1], s * sol.x[0])[2]
            if aux[m.A_FC] <= 0.0:
                continue  # a slack line cannot hold the wing: not a physical equilibrium
            alpha = aux[m.A_ALPHA]
            # A line carrying less than the wing's weight marks a nearly unloaded branch (the
            # wing floating upwind at a tiny angle of attack): only if nothing else exists.
            key = (
                aux[m.A_FC] < weight,
                not a_lo <= alpha <= a_hi,
                abs(sol.x[1] - 0.5 * math.pi),
            )
            if best_key is None or key < best_key:
                best, best_key = sol, key
    if best is None:
        raise NoEquilibrium(
            f"no steering holds theta={theta} rad at r={r} m, r_dot={r_dot} m/s, W={pb.speed} m/s"
        )
    return pb.result(theta, phi_w + s * best.x[1], s * best.x[0])


def max_reel_in_speed(
    params: SystemParams,
    theta: float,
    r: float,
    wind_speed: float | None = None,
    upper: float = 8.0,
    tol: float = 0.01,
) -> float:
    """Largest reel-in speed [m/s] (positive number) at which a static border position at
    elevation ``theta`` still exists at line length ``r``, by bisection to ``tol``.

    Reeling in adds an outward apparent wind that pushes the wing upwind past the border; past
    this speed the angle of attack collapses before the forces balance (docs/model.md).
    Returns 0.0 if no equilibrium exists at any reel-in speed up to ``upper``.
    """

    def exists(speed: float) -> bool:
        try:
            steering_for_elevation(params, theta, r, -speed, wind_speed)
            return True
        except NoEquilibrium:
            return False

    # Existence is not monotone near zero (in light wind reeling in can create the
    # equilibrium), so find the largest speed of a coarse grid that has one (scanning down from
    # the top, the first found), then bisect its edge.
    grid = np.arange(0.0, upper + 1e-9, 0.25)
    found = next((float(v) for v in grid[::-1] if exists(float(v))), None)
    if found is None:
        return 0.0
    lo = found
    hi = min(lo + 0.25, upper)
    if lo >= upper:
        return upper
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if exists(mid) else (lo, mid)
    return lo
