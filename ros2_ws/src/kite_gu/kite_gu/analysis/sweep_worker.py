"""What a local cluster's worker has loaded before its first task (:mod:`kite_gu.analysis.sweep`).

The local cluster's workers are forked from one server process that imported this module once
(Python's ``forkserver`` start method with this module in its preload list). Importing it
imports Dask's worker and the closed loop, and steps the simulator and the estimator of the
default parameters three times: their compiled kernels (numba, loaded from its disk cache) are
then in memory in every worker forked afterwards, where a new interpreter would take about 1 s
for them at its first flight. The supervisor is not built here: it would solve (or read) the
reel-in table of the default parameters, which a sweep of other parameters does not need.

If the warm-up fails, nothing is raised here (an exception would stop the server, and every
worker with it, with an error that names neither): the worker then loads what its first task
needs itself, and that task reports the failure as usual.
"""

from __future__ import annotations

import distributed  # noqa: F401  (the worker's own modules: imported once, in the server)


def warm_up() -> None:
    """Three steps of the simulator and the estimator of the default parameters."""
    from kite_gu.core.estimator import Estimator
    from kite_gu.core.ground_view import ground_view
    from kite_gu.core.params import SystemParams
    from kite_gu.core.simulator import Commands, Simulator

    params = SystemParams()
    sim = Simulator(params, seed=0)
    est = Estimator(ground_view(params).estimator)
    dt = 1.0 / params.control.rate
    for _ in range(3):
        truth, meas = sim.step(Commands(0.0, 0.0), dt)
        est.update(truth.t, meas, True)


try:
    warm_up()
except Exception:  # noqa: BLE001  (see the module's doc: the first task reports it)
    pass
