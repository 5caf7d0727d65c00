#!/usr/bin/env python3
"""``scripts/netns_probe.py probe|report ...``: the probe and report of the namespace split,
now :mod:`kite_gu.graph.netns_probe` (where kite_gu.graph.netns_split runs it from); source
env.sh first."""

import sys

from kite_gu.graph.netns_probe import main

if __name__ == "__main__":
    sys.exit(main())
