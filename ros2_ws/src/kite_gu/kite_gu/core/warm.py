"""Compile the plant's numba kernels into their cache on disk: ``python -m kite_gu.core.warm``.

The kernels (:mod:`kite_gu.core.model`, :mod:`kite_gu.core.frames`) are compiled with
``cache=True``: the first process that calls one compiles it (about 15 s of CPU for the
simulator's set on the 2-core machine) and writes it beside its source (``__pycache__``, or
``$NUMBA_CACHE_DIR``); later processes load it (about 1 s). In a fresh clone every process that
starts before the cache is written compiles its own copy: the test suite's first workers and
their node processes, all at once. ``scripts/setup.sh`` runs this once per change of the
kernels' sources, so they find the cache written.

It calls each kernel the way the core does (a simulator step, the frames' conversions, the
equilibrium's residual), computes nothing of use and prints the time it took.
"""

from __future__ import annotations

import sys
import time


def warm() -> float:
    """Call every cached kernel once; the seconds it took."""
    t0 = time.perf_counter()
    from . import frames
    from .equilibrium import steering_for_elevation
    from .params import SystemParams
    from .simulator import Commands, Simulator

    params = SystemParams()
    sim = Simulator(params, seed=0)
    sim.step(Commands(0.0, 0.0), 1.0 / params.control.rate)
    frames.local_axes(0.5, 0.1)
    frames.to_local(0.5, 0.1, 1.0, 2.0, 3.0)
    frames.to_ground(0.5, 0.1, 1.0, 2.0, 3.0)
    steering_for_elevation(params, params.control.theta_ref, 100.0)
    return time.perf_counter() - t0


def main() -> int:
    print(f"[warm] numba kernels ready in {warm():.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
