"""The launcher's monitor runs in a process of its own (``MonitorProcess``) so that a DDS
teardown that never ends (a Fast DDS deadlock seen once in five suite runs: the launcher
hung in ``rmw_destroy_node`` before it stopped the nodes, which flew on for ten minutes) can
neither keep the nodes running nor hang the launcher: the nodes are stopped first, then the
monitor's process gets its teardown time and is killed after it."""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import pytest
from rosutil import isolation

pytestmark = [pytest.mark.integration]

HUNG = Path(__file__).with_name("hung_monitor.py")


def test_a_monitor_whose_teardown_hangs_is_killed_after_the_nodes_stop(tmp_path, monkeypatch):
    from kite_gu.graph import full_cycle, monitor

    monkeypatch.setattr(monitor, "TEARDOWN_TIMEOUT_S", 2.0)
    args = full_cycle.parser().parse_args(["--max-sim-time", "2", "--out", str(tmp_path / "r")])
    sc, out = full_cycle.resolve(args)
    out = full_cycle.write_run(sc, out)
    graphs: list = []
    said: list[str] = []
    running_at_kill: list[list[str]] = []

    def say(text: str) -> None:
        said.append(text)
        if "did not end within" in text:  # the moment it is killed: which nodes still run
            g = graphs[0]
            running_at_kill.append([n for n, p in g.procs.items() if p.running()])

    opts = replace(
        full_cycle.Options.from_args(args),
        record=False,
        monitor_command=(sys.executable, str(HUNG)),
    )
    with isolation():
        res = full_cycle.run(
            sc, out, opts, on_tick=lambda g: graphs[:1] or graphs.append(g), say=say
        )
    assert res.monitor == monitor.EXIT_SIM_TIME, said
    assert running_at_kill == [["monitor"]], said  # every node stopped before
    assert set(res.exit_codes.values()) <= {0, -15}, res.exit_codes
    assert not any(p.running() for p in graphs[0].procs.values())
    log = (out / "logs" / "monitor.log").read_text()
    assert "hung_monitor: teardown hangs" in log, log


def test_the_monitor_process_says_when_the_graph_did_not_connect(tmp_path):
    """The real monitor's process, waiting for a sim_node that never comes: it says why (the
    observer's missing counts), the launcher's wait returns False, the process ends on its
    own once told."""
    from kite_gu.graph import processes as gp
    from kite_gu.graph.monitor import MonitorProcess

    with isolation() as env, gp.Graph(tmp_path / "logs") as g:
        mon = MonitorProcess(
            g,
            cycles=1,
            connect=["sim_node", "estimator_node"],
            connect_timeout=1.0,
            max_sim_time=1.0,
            env=gp.launcher_env(env),
            say=lambda _t: None,
        )
        assert not mon.wait_connected()
        assert "did not connect within 1 s" in mon.why and "publishers 0/1" in mon.why, mon.why
        assert mon.finish() == 6  # EXIT_NO_START
