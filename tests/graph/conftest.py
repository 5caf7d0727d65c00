"""The node graph flown: every test here but the launcher's own process tests carries the
``graph`` marker (``scripts/test.sh --quick`` leaves them out)."""

import pytest

NOT_FLOWN = {"test_graph_processes.py", "test_rundir.py", "test_soak.py"}
"""modules of this group that start plain Python children or none, not the graph"""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    here = __file__.rsplit("/", 1)[0]
    for item in items:
        path = str(item.path)
        if path.startswith(here + "/") and item.path.name not in NOT_FLOWN:
            item.add_marker(pytest.mark.graph)


@pytest.fixture(scope="session")
def plain_short_run(tmp_path_factory):
    """The short lockstep run (``rosutil.SHORT_RUN``) with the default options, flown once per
    session: separate processes at normal scheduling, what the option tests (--rt-priority,
    --compose) compare their runs with. ``(bag, {process: (policy, priority)})``."""
    from rosutil import fly_short

    return fly_short(tmp_path_factory.mktemp("plain") / "run")
