"""Power-cycle optimization: the controller settings that maximize the mean cycle power at a
wind, found by simulation (docs/optimization.md).

- :mod:`.variables`: the decision variables and their bounds;
- :mod:`.objective`: one evaluation (mean mechanical power over whole cycles, net of the
  retraction, averaged over turbulence seeds) and its constraints;
- :mod:`.search`: CMA-ES (the ``cma`` library) over the evaluations, on the project's sweep
  runner (a local Dask cluster by default, a remote one by ``scheduler``), resumable from its
  journal.

Everything here runs the in-process core (:func:`kite_gu.core.runner.run`), never ROS.
"""
