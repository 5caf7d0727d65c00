"""Session-wide set-up: the suite runs against the colcon-installed kite_gu package.

The tests are grouped by unit: ``core/`` (the ROS-free core), ``apps/`` (the in-process tools:
analysis, reproduction, envelope, scenario options, docs), ``nodes/`` (single node processes and
the ROS glue) and ``graph/`` (the node graph flown: full cycles, faults, replays, the network
split, the launcher). Everything under ``graph/`` that flies the graph carries the ``graph``
marker, which ``scripts/test.sh --quick`` leaves out (it runs the rest on three workers).
``rosutil`` (next to this file) is the one harness for tests that start node processes;
``ros_env`` below is their isolation.

``scripts/test.sh`` hands the modules to its pytest-xdist workers longest first (``LONG_FIRST``
below, with ``--dist loadfile --no-loadscope-reorder``), so that no long module is the last to
start.
"""

import os
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # rosutil, for every group

#: The modules that take longest, longest first, each stage's in its own run: the first stage's
#: then the graph stage's (pytest wall time of a module on the stage's workers, measured
#: 2026-12-24: docs/benchmarks.md, "The modules handed out longest first"). The workers of
#: ``--dist loadfile`` take whole modules in collection order when pytest-xdist does not
#: reorder them by their number of tests (``--no-loadscope-reorder``, as scripts/test.sh runs
#: it); a module not named here keeps its place after these. Only the order changes: which
#: tests run, and each module's tests on one worker in their own order, stay as they were.
LONG_FIRST = (
    "apps/test_reproduce.py",
    "apps/test_analyze.py",
    "nodes/test_bad_input.py",
    "nodes/test_nodes.py",
    "apps/test_envelope.py",
    "core/test_reel_limit.py",
    "nodes/test_ros2cli.py",
    "nodes/test_sim_node.py",
    "core/test_certificate.py",
    "apps/test_optimize.py",
    "apps/test_sweep.py",
    "apps/test_completeness.py",
    "nodes/test_spin.py",
    "core/test_control.py",
    "apps/test_scenario.py",
    "graph/test_full_cycle.py",
    "graph/test_fault_matrix.py",
    "graph/test_faults_graph.py",
    "graph/test_netns.py",
    "graph/test_namespaces.py",
    "graph/test_compose.py",
    "graph/test_rt_priority.py",
    "graph/test_recorder_replay.py",
)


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


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The modules of ``LONG_FIRST`` first, in its order; the sort is stable, so the tests of a
    module and the modules not named keep their collection order."""
    gone = [name for name in LONG_FIRST if not (HERE / name).is_file()]
    if gone:
        raise pytest.UsageError(f"tests/conftest.py LONG_FIRST names no such module: {gone}")
    rank = {name: i for i, name in enumerate(LONG_FIRST)}
    last = len(rank)

    def place(item: pytest.Item) -> int:
        try:
            return rank.get(item.path.relative_to(HERE).as_posix(), last)
        except ValueError:  # a test outside tests/
            return last

    items.sort(key=place)


@pytest.fixture()
def ros_env():
    """This test in a ROS domain of its own (discovery on this machine only): the environment
    for the processes it starts, also applied to this process for its own participants, and
    restored afterwards (``rosutil.isolation``, over ``kite_gu.graph.processes.isolated_env``)."""
    from rosutil import isolation

    with isolation() as env:
        yield env
