"""Ground-unit sensors: line angle sensor, drum encoders, main-line load cell, anemometer.

Each sensor samples the true state at its own rate with white Gaussian noise and a constant
bias, from its own random stream (derived from the simulator's seed), so changing one sensor's
settings does not change another's noise. The noise is drawn in blocks (:class:`_Channel`),
which gives the same numbers as drawing it sample by sample, only faster.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .params import SensorParams
from .records import builder

_EPS_T = 1e-9
_BLOCK = 4096  # standard normals drawn at a time per sensor stream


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


class _Channel:
    """Schedule and noise of one sensor.

    The schedule is due whenever simulated time passes the next tick. The first sample falls
    one period after the start (the simulator's first step ends at ``t = dt``), so every
    interval is one period.

    The noise is the sensor's own random stream drawn in blocks of about ``_BLOCK`` standard
    normals, already multiplied by each component's standard deviation and handed out one
    sample (row) at a time. A Generator fills an array with the same numbers, in the same
    order, as it would give one draw at a time, so the samples equal those of per-sample
    draws, and the block size changes nothing but the speed.

    Parameters
    ----------
    rate_hz : float
        sample rate [Hz].
    rng : numpy.random.Generator
        the sensor's stream (owned by this object).
    scales : tuple of float
        standard deviation of each noise component of a sample [unit of the component].
    """

    __slots__ = ("period", "next", "_rng", "_scales", "_rows", "_block", "_i")

    def __init__(self, rate_hz: float, rng: np.random.Generator, scales: tuple[float, ...]):
        self.period = 1.0 / rate_hz
        self.next = self.period
        self._rng = rng
        self._scales = np.array(scales, dtype=np.float64)
        self._block = max(1, _BLOCK // len(scales))
        self._rows: list[list[float]] = []
        self._i = 0

    def take(self, t: float) -> list[float] | None:
        """The noise of the sample due at ``t`` (one value per component, as Python floats),
        or ``None`` if none is due; a due sample moves the schedule past ``t``."""
        te = t + _EPS_T
        nxt = self.next
        if te < nxt:
            return None
        period = self.period
        while nxt <= te:
            nxt += period
        self.next = nxt
        i = self._i
        if i == len(self._rows):
            z = self._rng.standard_normal((self._block, len(self._scales)))
            self._rows = (z * self._scales).tolist()
            i = 0
        self._i = i + 1
        return self._rows[i]


class SensorSuite:
    """All ground sensors; :meth:`sample` returns the samples due at time ``t``."""

    def __init__(self, params: SensorParams, seed_seq: np.random.SeedSequence):
        self.params = params
        la, e, lc, an = params.line_angle, params.encoders, params.load_cell, params.anemometer
        rng = [np.random.default_rng(s) for s in seed_seq.spawn(4)]
        self._line_angle = _Channel(la.rate_hz, rng[0], (la.noise_std,) * 2)
        self._encoders = _Channel(
            e.rate_hz, rng[1], (e.length_noise_std,) * 3 + (e.speed_noise_std,) * 3
        )
        self._load_cell = _Channel(lc.rate_hz, rng[2], (lc.noise_std,))
        self._anemometer = _Channel(
            an.rate_hz, rng[3], (an.speed_noise_std, an.direction_noise_std)
        )

    def sample(
        self,
        t: float,
        phi: float,
        theta: float,
        lengths: Sequence[float],
        speeds: Sequence[float],
        main_force: float,
        wind_ground: Sequence[float],
    ) -> Measurements:
        """Samples due at ``t`` of the true values given.

        Parameters
        ----------
        t : float
            simulated time [s] (the sample stamps).
        phi, theta : float
            line azimuth and elevation at the lead-out sheave [rad].
        lengths, speeds : sequence of 3 float
            line released [m] and reel-out speed [m/s] of the main, left and right drums.
        main_force : float
            main line tension [N].
        wind_ground : sequence of float
            wind velocity in G at the anemometer [m/s] (the first two components are used).
        """
        p = self.params
        la = dr = lc = an = None
        n = self._line_angle.take(t)
        if n is not None:
            a = p.line_angle
            la = _make_line_angles(t, phi + a.bias_phi + n[0], theta + a.bias_theta + n[1])
        n = self._encoders.take(t)
        if n is not None:
            b = p.encoders.length_bias
            dr = _make_drums(
                t,
                (lengths[0] + b + n[0], lengths[1] + b + n[1], lengths[2] + b + n[2]),
                (speeds[0] + n[3], speeds[1] + n[4], speeds[2] + n[5]),
            )
        n = self._load_cell.take(t)
        if n is not None:
            lc = _make_load_cell(t, main_force + p.load_cell.bias + n[0])
        n = self._anemometer.take(t)
        if n is not None:
            a = p.anemometer
            wx, wy = wind_ground[0], wind_ground[1]
            an = _make_anemometer(
                t,
                max(0.0, math.hypot(wx, wy) + a.speed_bias + n[0]),
                math.remainder(math.atan2(wy, wx) + a.direction_bias + n[1], 2.0 * math.pi),
            )
        if la is None and dr is None and lc is None and an is None:
            return _NOTHING
        return _make_measurements(la, dr, lc, an)


_NOTHING = Measurements()
# Positional constructors without the cost of a frozen dataclass's __init__ (see records).
_make_line_angles = builder(LineAngleSample)
_make_drums = builder(DrumSample)
_make_load_cell = builder(LoadCellSample)
_make_anemometer = builder(AnemometerSample)
_make_measurements = builder(Measurements)
