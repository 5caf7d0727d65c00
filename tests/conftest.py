"""Session-wide set-up: the suite runs against the colcon-installed kite_gu package.

The tests are grouped by unit: ``core/`` (the ROS-free core), ``apps/`` (the in-process tools:
analysis, reproduction, envelope, scenario options, docs), ``nodes/`` (single node processes and
the ROS glue) and ``graph/`` (the node graph flown: full cycles, faults, replays, the network
split, the launcher). Everything under ``graph/`` that flies the graph carries the ``graph``
marker, which ``scripts/test.sh --quick`` leaves out (it runs the rest on three workers).
``rosutil`` (next to this file) is the one harness for tests that start node processes;
``ros_env`` below is their isolation.
"""

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # rosutil, for every group


def pytest_configure(config: pytest.Config) -> None:
    try:
        import kite_gu  # noqa: F401
    except ImportError as exc:
        pytest.exit(
            f"cannot import kite_gu ({exc}). Run the suite with scripts/test.sh, "
            "or run scripts/setup.sh once and `source env.sh` in this shell first.",
            returncode=pytest.ExitCode.USAGE_ERROR,
        )
    if os.environ.get("PYTEST_XDIST_WORKER"):
        # a worker of `pytest -n N`: the runs that take the domain from the environment (the
        # graph flights) get one of this worker's own, not the one all workers inherited
        from rosutil import new_domain

        os.environ["ROS_DOMAIN_ID"] = str(new_domain())


@pytest.fixture()
def ros_env():
    """This test in a ROS domain of its own (discovery on this machine only): the environment
    for the processes it starts, also applied to this process for its own participants, and
    restored afterwards (``rosutil.isolation``, over ``kite_gu.graph.processes.isolated_env``)."""
    from rosutil import isolation

    with isolation() as env:
        yield env
