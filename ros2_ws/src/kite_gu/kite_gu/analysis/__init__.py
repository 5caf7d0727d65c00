"""Analysis of recorded runs: read a bag into time series, compute the per-cycle metrics
(:func:`kite_gu.core.metrics.cycle_metrics`), draw the figures and write the reports.

- :mod:`.rawbag`: the messages of a bag as raw bytes, fast (complete bags through
  :func:`kite_gu.bag.open_bag`; truncated MCAP files scanned chunk by chunk), and raw-bytes
  readers for the message layouts the nodes publish.
- :mod:`.series`: :func:`~.series.load_run`, the series of one run on one timeline, which
  products the bag's topics allow, and the metrics.
- :mod:`.figures`: one function per figure; each returns its :class:`matplotlib.figure.Figure`.
- :mod:`.report`: ``metrics.json``, the CSV export, ``report.md`` and the comparison of two runs.

The command line is :mod:`kite_gu.apps.analyze` (``ros2 run kite_gu analyze BAG``).
"""
