"""Control latency: wall time from publishing the samples of step ``k`` to the arrival of the
first command stamped ``t_k`` (the command computed from those samples).

Plain Python, no rclpy and no clock of its own: the caller passes the wall times. sim_node
keeps one tracker per command topic and reports the percentiles on ``/diagnostics``.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np


class LatencyTracker:
    """Matches command stamps with the wall times their samples were sent.

    ``ring`` is how many recent steps are remembered (a command answering an older step is
    not counted); ``keep`` bounds the number of latency samples the percentiles are computed
    over (the most recent ones), so memory stays flat on long runs.
    """

    def __init__(self, dt_ns: int, ring: int = 256, keep: int = 60_000) -> None:
        if dt_ns <= 0:
            raise ValueError(f"dt_ns must be > 0, got {dt_ns}")
        if ring < 1 or keep < 1:
            raise ValueError(f"ring and keep must be >= 1, got {ring}, {keep}")
        self.dt_ns = dt_ns
        self.ring = ring
        self._ns = [-1] * ring
        self._wall = [math.nan] * ring
        self._answered = [True] * ring
        self.samples: deque[float] = deque(maxlen=keep)
        self.count = 0  # all latencies measured (the deque keeps the last ``keep``)

    def sent(self, stamp_ns: int, wall: float) -> None:
        """The samples stamped ``stamp_ns`` were published at wall time ``wall`` [s]."""
        i = (stamp_ns // self.dt_ns) % self.ring
        self._ns[i] = stamp_ns
        self._wall[i] = wall
        self._answered[i] = False

    def arrived(self, stamp_ns: int, wall: float) -> float | None:
        """A command stamped ``stamp_ns`` arrived at wall time ``wall`` [s]: its latency [s]
        if it is the first answer to a remembered step, else ``None``."""
        i = (stamp_ns // self.dt_ns) % self.ring
        if self._ns[i] != stamp_ns or self._answered[i]:
            return None
        self._answered[i] = True
        latency = wall - self._wall[i]
        self.samples.append(latency)
        self.count += 1
        return latency

    def summary(self) -> dict[str, float]:
        """p50, p99 and maximum [ms] over the kept samples and their number (NaN when none)."""
        if not self.samples:
            return {"p50_ms": math.nan, "p99_ms": math.nan, "max_ms": math.nan, "n": 0}
        a = np.fromiter(self.samples, dtype=float, count=len(self.samples)) * 1e3
        p50, p99 = np.percentile(a, [50.0, 99.0])
        return {"p50_ms": float(p50), "p99_ms": float(p99), "max_ms": float(a.max()), "n": a.size}
