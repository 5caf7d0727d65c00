"""--rt-priority N: the control path under SCHED_FIFO (topology.realtime_prefix), the recorder of
a lockstep run one above it; refused with a reason where the machine does not allow it."""

from __future__ import annotations

import os
import sys

import pytest
from rosutil import Recording, assert_same_bags, fly_short

from kite_gu.graph import full_cycle, topology
from kite_gu.graph import processes as gp

PRIORITY = 20
ALLOWED = topology.check_realtime(PRIORITY)
"""why SCHED_FIFO cannot be tried here (None: it can)"""
needs_rt = pytest.mark.skipif(ALLOWED is not None, reason=f"no SCHED_FIFO here: {ALLOWED}")

CONTROL = {"estimator_node", "controller_node", "reeling_node", "container", "sim_node"}


@pytest.mark.parametrize("compose", [False, True])
@pytest.mark.parametrize("realtime", [False, True])
def test_the_control_path_is_fifo_and_the_lockstep_recorder_one_above(tmp_path, realtime, compose):
    opts = full_cycle.Options(compose=compose, rt_priority=PRIORITY, viz=True)
    g = Recording()
    started = full_cycle.start_nodes(g, tmp_path, opts, realtime=realtime)
    fifo = list(topology.realtime_prefix(PRIORITY))
    assert fifo == ["chrt", "--fifo", str(PRIORITY)]
    assert opts.control_prefix() == fifo  # sim_node's, given by full_cycle.run
    bg = list(topology.BACKGROUND_PREFIX) if realtime else []
    above = list(topology.realtime_prefix(PRIORITY + 1))  # lockstep: never starved
    want = {}
    for name in g.prefixes:
        if name in CONTROL:
            want[name] = fifo
        elif name == "recorder_node":
            want[name] = bg if realtime else above
        else:  # viz_node: as without the option
            want[name] = bg
    assert g.prefixes == want
    assert ("container" in g.prefixes) == compose
    assert {"recorder_node", "viz_node"} <= set(started)
    assert full_cycle.Options().control_prefix() == []  # default: normal scheduling


def test_a_priority_that_cannot_be_had_is_refused_with_the_reason(tmp_path, monkeypatch):
    assert "1-98, got 0" in topology.check_realtime(0)
    assert "1-98, got 99" in topology.check_realtime(99)  # the recorder would need 100
    monkeypatch.setenv("PATH", str(tmp_path))  # no chrt
    assert "chrt (util-linux) is not on PATH" in topology.check_realtime(PRIORITY)
    fake = tmp_path / "chrt"  # a chrt that is refused, as for a user without the right
    fake.write_text(
        '#!/bin/sh\necho "chrt: failed to set pid 0\'s policy: Operation not permitted" >&2\n'
        "exit 1\n"
    )
    fake.chmod(0o755)
    why = topology.check_realtime(PRIORITY)
    assert "priority 21 is not allowed here (chrt: failed to set pid 0's policy" in why
    assert "CAP_SYS_NICE" in why and "ulimit -r" in why
    ap = full_cycle.parser()
    args = ap.parse_args(["--rt-priority", str(PRIORITY), "--out", str(tmp_path / "o")])
    with pytest.raises(full_cycle.ConfigError, match="--rt-priority: SCHED_FIFO at priority 21"):
        full_cycle.resolve(args)
    # a Python caller's Options are checked too, before any process starts
    with pytest.raises(full_cycle.ConfigError, match="rt_priority: SCHED_FIFO at priority 21"):
        full_cycle.run(None, tmp_path, full_cycle.Options(rt_priority=PRIORITY))


@needs_rt
def test_the_prefix_runs_the_process_and_its_threads_under_sched_fifo(tmp_path):
    code = (
        "import os, threading\n"
        "def pol():\n"
        "    return f'{os.sched_getscheduler(0)}:{os.sched_getparam(0).sched_priority}'\n"
        "seen = []\n"
        "t = threading.Thread(target=lambda: seen.append(pol())); t.start(); t.join()\n"
        "print(pol(), seen[0])\n"
    )
    with gp.Graph(tmp_path) as g:
        g.start("n", [sys.executable, "-c", code], prefix=list(topology.realtime_prefix(PRIORITY)))
        assert g.wait("n", timeout=20) == 0
        want = f"{os.SCHED_FIFO}:{PRIORITY}"
        assert g["n"].log.read_text().split() == [want, want]


@pytest.mark.integration
@needs_rt
def test_a_lockstep_run_under_sched_fifo_records_the_same_bag(tmp_path, plain_short_run):
    """The same short run (rosutil.SHORT_RUN) with and without --rt-priority: each process
    under the scheduling it was given while it flies, and the two bags identical, message for
    message (nothing lost by the recorder, nothing changed)."""
    plain, normal = plain_short_run
    bag, seen = fly_short(tmp_path / "rt", rt_priority=PRIORITY)
    assert set(seen) == set(normal) and set(seen) >= CONTROL - {"container"} | {"recorder_node"}
    want = {n: (os.SCHED_OTHER, 0) for n in seen}
    assert normal == want
    want.update({n: (os.SCHED_FIFO, PRIORITY) for n in seen if n in CONTROL})
    want["recorder_node"] = (os.SCHED_FIFO, PRIORITY + 1)
    assert seen == want
    assert_same_bags(plain, bag)
