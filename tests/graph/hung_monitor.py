"""The monitor's process (``python -m kite_gu.graph.monitor``) with a teardown that never
ends: a stand-in for the Fast DDS deadlock in a participant's teardown (docs/benchmarks.md,
2026-12-25 twelfth session), where the main thread waits in C for ever and no Python signal
handler runs (so SIGTERM does nothing; only SIGKILL ends it).

    python tests/graph/hung_monitor.py [MONITOR ARGS]
"""

import signal
import sys
import time

from kite_gu.graph import monitor


def _never(self) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    print("hung_monitor: teardown hangs", file=sys.stderr, flush=True)
    while True:
        time.sleep(1.0)


monitor.Monitor.close = _never
sys.exit(monitor.main(sys.argv[1:]))
