"""Several kite_gu nodes in one process, on one executor: the rclpy counterpart of a ROS 2
component container.

    container --nodes estimator_node,controller_node,reeling_node --ros-args -p config:=FILE ...

The nodes are the same classes the single-node executables run; they share the process's
DDS participant, so the messages between them do not cross a process boundary (no socket, no
wake-up of another process), which shortens the lockstep's critical path
(sim -> estimator -> controller -> sim). ``--ros-args`` apply to every node (``-p`` without a
node prefix); the nodes keep their names, topics and parameters. SIGINT/SIGTERM stop all
(the spin and shutdown loop of every node process, kite_gu.ros.spin).
"""

from __future__ import annotations

import sys

from kite_gu.ros import spin

NODES = {
    "estimator_node": ("kite_gu.nodes.estimator_node", "EstimatorNode"),
    "controller_node": ("kite_gu.nodes.controller_node", "ControllerNode"),
    "reeling_node": ("kite_gu.nodes.reeling_node", "ReelingNode"),
}


def main(argv: list[str] | None = None) -> int:
    import importlib

    argv = list(sys.argv[1:] if argv is None else argv)
    names: list[str] = []
    if "--nodes" in argv:
        i = argv.index("--nodes")
        names = [n for n in argv[i + 1].split(",") if n] if i + 1 < len(argv) else []
        del argv[i : i + 2]
    if not names or any(n not in NODES for n in names):
        print(
            f"container: error: --nodes takes a comma-separated list of {', '.join(NODES)}",
            file=sys.stderr,
        )
        return 2
    factories = [getattr(importlib.import_module(NODES[n][0]), NODES[n][1]) for n in names]
    return spin.run(factories, ["container", *argv])


if __name__ == "__main__":
    sys.exit(main())
