"""Wind: mean speed and direction at a reference height, power-law shear, veer, seeded
turbulence, gusts and direction changes.

The wind is horizontal apart from turbulence, blowing towards ``phi_W`` (``eqn:L_W``). At height
``z`` its speed is ``W0 (z / z_ref)^a`` and its direction ``phi_W + veer (z - z_ref)``, so a
veering wind makes the ground anemometer disagree with the wind at the wing. Turbulence is a
relative, first-order Gauss-Markov (Ornstein-Uhlenbeck) process per component (longitudinal,
lateral, vertical) with a set intensity and correlation time, the same relative fluctuation at
every height. Gusts multiply the speed with a 1-cos ramp; direction changes ramp the direction.

:meth:`WindField.advance` moves the random state forward by ``dt`` and returns the wind vector
that the plant kernel evaluates at the kite's height (:func:`kite_gu.core.model.wind_at`).
"""

from __future__ import annotations

import math

import numpy as np

from .model import (
    N_WIND,
    W_DIR,
    W_SHEAR,
    W_SPEED,
    W_TU,
    W_TV,
    W_TW,
    W_VEER,
    W_ZMIN,
    W_ZREF,
    wind_at,
)
from .params import WindParams


def _ramp(t: float, t0: float, rise: float, hold: float) -> float:
    """1-cos gust shape: 0 before ``t0``, up over ``rise``, 1 for ``hold``, down over ``rise``."""
    if t <= t0:
        return 0.0
    s = t - t0
    if rise > 0.0 and s < rise:
        return 0.5 * (1.0 - math.cos(math.pi * s / rise))
    s -= rise
    if s <= hold:
        return 1.0
    s -= hold
    if rise > 0.0 and s < rise:
        return 0.5 * (1.0 + math.cos(math.pi * s / rise))
    return 0.0


class WindField:
    """Time-varying wind; deterministic for a given seed.

    ``vector`` (layout ``model.W_*``) is the field's own: read it, do not write it (:meth:`advance`
    rewrites only the entries that can have changed).

    Parameters
    ----------
    params : WindParams
    rng : numpy.random.Generator
        Source of the turbulence (owned by this object).
    """

    def __init__(self, params: WindParams, rng: np.random.Generator):
        self.params = params
        self._rng = rng
        i = params.turbulence_intensity
        self._sigma = (i * 1.0, i * 1.0, i * params.vertical_turbulence_ratio)
        # Standard normals drawn in blocks and handed out three at a time: a Generator gives
        # the same numbers in the same order either way (as the sensors' _Channel).
        self._normals: list[float] = []
        self._k = 0
        self._decay = (math.nan, math.nan, math.nan)  # (dt, a, sqrt(1 - a^2)) of the last step
        self._turbulent = params.turbulence_intensity > 0.0
        # Without gusts and direction changes only the turbulence entries of the vector move.
        self._steady = not params.gusts and not params.direction_changes
        self.vector = np.zeros(N_WIND)
        self.reset()

    def _normal3(self) -> tuple[float, float, float]:
        """The stream's next three standard normals."""
        k = self._k
        if k == len(self._normals):
            self._normals = self._rng.standard_normal(3 * 256).tolist()
            k = 0
        self._k = k + 3
        z = self._normals
        return z[k], z[k + 1], z[k + 2]

    def reset(self) -> None:
        # Start the turbulence in its stationary distribution (no warm-up transient).
        s0, s1, s2 = self._sigma
        n0, n1, n2 = self._normal3()
        self._turb = (s0 * n0, s1 * n1, s2 * n2)
        self._fill(0.0)

    def gain_and_direction(self, t: float) -> tuple[float, float]:
        """Speed factor and direction offset [rad] from gusts and direction changes at ``t``."""
        gain, ddir = 1.0, 0.0
        for g in self.params.gusts:
            s = _ramp(t, g.t_start, g.rise_time, g.duration)
            gain += g.speed_gain * s
            ddir += g.direction_change * s
        for c in self.params.direction_changes:
            if t > c.t_start:
                frac = 1.0 if c.ramp_time <= 0.0 else min(1.0, (t - c.t_start) / c.ramp_time)
                ddir += c.change * frac
        return gain, ddir

    def _fill(self, t: float) -> None:
        p = self.params
        gain, ddir = self.gain_and_direction(t)
        v = self.vector
        v[W_SPEED] = p.speed * max(gain, 0.0)
        v[W_ZREF] = p.reference_height
        v[W_SHEAR] = p.shear_exponent
        v[W_DIR] = p.direction + ddir
        v[W_VEER] = p.veer
        v[W_TU], v[W_TV], v[W_TW] = self._turb
        v[W_ZMIN] = p.min_height

    def advance(self, t: float, dt: float) -> np.ndarray:
        """Advance the turbulence from ``t`` to ``t + dt`` and return the wind vector for the
        interval (held constant over it)."""
        turbulent = self._turbulent and dt > 0.0
        if turbulent:
            last_dt, a, b = self._decay
            if dt != last_dt:
                a = math.exp(-dt / self.params.turbulence_time_constant)
                b = math.sqrt(1.0 - a * a)
                self._decay = (dt, a, b)
            s0, s1, s2 = self._sigma
            n0, n1, n2 = self._normal3()
            u, v, w = self._turb
            # a turb + (sigma sqrt(1 - a^2)) noise, component by component
            self._turb = (a * u + s0 * b * n0, a * v + s1 * b * n1, a * w + s2 * b * n2)
        if not self._steady:
            self._fill(t + dt)
        elif turbulent:  # the rest of the vector is as the last _fill() left it
            v = self.vector
            v[W_TU], v[W_TV], v[W_TW] = self._turb
        return self.vector

    def at_height(self, z: float) -> np.ndarray:
        """Current wind velocity in G at height ``z`` [m/s]."""
        return np.array(wind_at(z, self.vector))
