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

    Parameters
    ----------
    params : WindParams
    rng : numpy.random.Generator
        Source of the turbulence (owned by this object).
    """

    def __init__(self, params: WindParams, rng: np.random.Generator):
        self.params = params
        self._rng = rng
        self._turb = np.zeros(3)
        self._sigma = params.turbulence_intensity * np.array(
            [1.0, 1.0, params.vertical_turbulence_ratio]
        )
        self.vector = np.zeros(N_WIND)
        self.reset()

    def reset(self) -> None:
        # Start the turbulence in its stationary distribution (no warm-up transient).
        self._turb = self._sigma * self._rng.standard_normal(3)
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
        if self.params.turbulence_intensity > 0.0 and dt > 0.0:
            a = math.exp(-dt / self.params.turbulence_time_constant)
            noise = self._rng.standard_normal(3)
            self._turb = a * self._turb + self._sigma * math.sqrt(1.0 - a * a) * noise
        self._fill(t + dt)
        return self.vector

    def at_height(self, z: float) -> np.ndarray:
        """Current wind velocity in G at height ``z`` [m/s]."""
        return np.array(wind_at(z, self.vector))
