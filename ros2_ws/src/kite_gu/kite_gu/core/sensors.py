"""Ground-unit sensors: line angle sensor, drum encoders, main-line load cell, anemometer.

Each sensor samples the true state at its own rate with white Gaussian noise and a constant
bias, from its own random stream (derived from the simulator's seed), so changing one sensor's
settings does not change another's noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import SensorParams

_EPS_T = 1e-9


@dataclass(frozen=True, slots=True)
class LineAngleSample:
    """Line angles at the lead-out sheave [rad]."""

    stamp: float
    phi: float
    theta: float


@dataclass(frozen=True, slots=True)
class DrumSample:
    """Encoders of the three drums (main, left, right): line released [m] and reel-out speed
    [m/s]."""

    stamp: float
    lengths: tuple[float, float, float]
    speeds: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class LoadCellSample:
    """Main line tension [N]."""

    stamp: float
    force: float


@dataclass(frozen=True, slots=True)
class AnemometerSample:
    """Horizontal wind at the anemometer: speed [m/s] and direction it blows towards [rad]."""

    stamp: float
    speed: float
    direction: float

    def velocity(self) -> tuple[float, float, float]:
        """Wind velocity in G [m/s]."""
        return (self.speed * math.cos(self.direction), self.speed * math.sin(self.direction), 0.0)


@dataclass(frozen=True, slots=True)
class Measurements:
    """New samples of one simulator step (``None`` where a sensor had no sample due)."""

    line_angles: LineAngleSample | None = None
    drums: DrumSample | None = None
    load_cell: LoadCellSample | None = None
    anemometer: AnemometerSample | None = None


class _Clock:
    """Sample schedule of one sensor: due whenever simulated time passes the next tick."""

    def __init__(self, rate_hz: float):
        self.period = 1.0 / rate_hz
        # The first sample falls one period after the start (the simulator's first step ends
        # at t = dt), so every interval is one period.
        self.next = self.period

    def due(self, t: float) -> bool:
        if t + _EPS_T < self.next:
            return False
        while self.next <= t + _EPS_T:
            self.next += self.period
        return True


class SensorSuite:
    """All ground sensors; :meth:`sample` returns the samples due at time ``t``."""

    def __init__(self, params: SensorParams, seed_seq: np.random.SeedSequence):
        self.params = params
        streams = seed_seq.spawn(4)
        self._rng = [np.random.default_rng(s) for s in streams]
        self._clocks = [
            _Clock(params.line_angle.rate_hz),
            _Clock(params.encoders.rate_hz),
            _Clock(params.load_cell.rate_hz),
            _Clock(params.anemometer.rate_hz),
        ]

    def sample(
        self,
        t: float,
        phi: float,
        theta: float,
        lengths: tuple[float, float, float],
        speeds: tuple[float, float, float],
        main_force: float,
        wind_ground: np.ndarray,
    ) -> Measurements:
        p = self.params
        la = dr = lc = an = None
        if self._clocks[0].due(t):
            n = self._rng[0].standard_normal(2) * p.line_angle.noise_std
            la = LineAngleSample(
                t, phi + p.line_angle.bias_phi + n[0], theta + p.line_angle.bias_theta + n[1]
            )
        if self._clocks[1].due(t):
            e = p.encoders
            n = self._rng[1].standard_normal(6)
            dr = DrumSample(
                t,
                tuple(v + e.length_bias + e.length_noise_std * n[i] for i, v in enumerate(lengths)),
                tuple(v + e.speed_noise_std * n[3 + i] for i, v in enumerate(speeds)),
            )
        if self._clocks[2].due(t):
            lc = LoadCellSample(
                t,
                main_force
                + p.load_cell.bias
                + p.load_cell.noise_std * self._rng[2].standard_normal(),
            )
        if self._clocks[3].due(t):
            a = p.anemometer
            n = self._rng[3].standard_normal(2)
            speed = math.hypot(wind_ground[0], wind_ground[1])
            direction = math.atan2(wind_ground[1], wind_ground[0])
            an = AnemometerSample(
                t,
                max(0.0, speed + a.speed_bias + a.speed_noise_std * n[0]),
                math.remainder(
                    direction + a.direction_bias + a.direction_noise_std * n[1], 2.0 * math.pi
                ),
            )
        return Measurements(la, dr, lc, an)
