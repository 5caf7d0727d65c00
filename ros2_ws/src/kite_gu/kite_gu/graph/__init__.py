"""The node graph of a run, launched from Python: processes, the graph's wiring, the jobs.

- :mod:`~kite_gu.graph.processes`: start, fault, stop and reap the node processes;
- :mod:`~kite_gu.graph.topology`: which node publishes and subscribes which topic;
- :mod:`~kite_gu.graph.observe`: wait until the DDS graph is connected on both sides and its writers
  have matched;
- :mod:`~kite_gu.graph.monitor`: progress, the end of a run, the process faults;
- the jobs the scripts run: :mod:`~kite_gu.graph.full_cycle`, :mod:`~kite_gu.graph.replay`,
  :mod:`~kite_gu.graph.soak`, :mod:`~kite_gu.graph.netns_split`.
"""
