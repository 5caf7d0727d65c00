"""Two ground units in one ROS domain at once (``full_cycle.sh --namespace``): each recorded,
neither disturbing the other.

Unit A flies the default scenario under ``/gu2``, unit B a turbulent one in the root namespace,
both in one domain at the same time. Each is then flown alone, in a domain of its own, with the
namespaces swapped (A in the root, B under ``/gu3``). A graph run in lockstep is deterministic,
so "not disturbed" is: each unit's bag flown beside the other is the same run, message for
message under the contract's names, as the one flown alone (``compare_runs``, which takes the
namespace off). A cross-talk of any kind (a command, a sample, a ``/clock`` of the other unit
taken) would change the flight within the first steps. Each bag holds its own unit's topics
and the global ones only, and each sim saw one command publisher per topic.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest
from rosutil import new_domain

from kite_gu.apps.compare_runs import WALL_TOPICS, compare_bags
from kite_gu.ros import interface as itf

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "full_cycle.sh"

pytestmark = [pytest.mark.integration, pytest.mark.slow]

SIM_S = "20"
"""seconds of sim time each run flies (traction only: enough for any cross-talk to show)"""
A = ()
B = ("--turbulence", "0.1", "--seed", "3")
UNSTAMPED = (itf.PHASE, itf.REEL_IN_SCALE, itf.REEL_IN_SPEED)
"""latched, unstamped: how many a run has depends on the moment it was stopped (compared as a
multiset, not up to a stamp), so left out of the comparison of runs cut by --max-sim-time"""
GLOBAL = {"/diagnostics", "/rosout", "/parameter_events"}


WALL_FALLBACKS = (
    "sim.lockstep_deadline",
    "estimator.sync_timeout_wall",
    "estimator.controller_wait_wall",
    "estimator.input_timeout_wall",
    "control.supervisor.input_timeout_wall",
    "control.reeling.controller_wait_wall",
)
"""every wall-clock wait after which a node goes on without an input (docs/parameters.md)"""
PATIENT = tuple(a for name in WALL_FALLBACKS for a in ("--set", f"{name}=10"))
"""each of them waits out a scheduling stall: four graphs on the two cores at once (these two
and the other worker's) once kept a step's commands 1.57 s, past the 1 s lockstep deadline,
and once stalled a unit 1.16 s, past the controller's 1 s input watchdog, which then steered
neutral; a step taken without its inputs is another run (docs/benchmarks.md, 2026-12-25).
Cross-talk is what this module looks for; the fallbacks have their own tests
(test_faults_graph and the nodes' tests)."""


def _start(out: Path, domain: int, ns: str, scenario: tuple[str, ...]) -> subprocess.Popen:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    argv = ["bash", str(SCRIPT), "--out", str(out), "--max-sim-time", SIM_S, *scenario, *PATIENT]
    argv += ["--namespace", ns]
    log = open(out.with_suffix(".log"), "w")  # noqa: SIM115 - closed by the child's end
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env, text=True)


def _fly(runs: list[tuple[Path, int, str, tuple[str, ...]]]) -> None:
    procs = [_start(*r) for r in runs]
    for (out, *_), p in zip(runs, procs, strict=True):
        p.wait(timeout=600)
        # exit 1: --max-sim-time ends the run before its cycles are done; a graph that did not
        # come up or a metrics failure would be another code or leave no metrics
        assert p.returncode == 1, out.with_suffix(".log").read_text()[-3000:]
        assert (out / "metrics.json").is_file(), out.with_suffix(".log").read_text()[-3000:]


def _topics(bag: Path) -> set[str]:
    from rosbags.rosbag2 import Reader

    with Reader(bag) as r:
        return {c.topic for c in r.connections}


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    d = tmp_path_factory.mktemp("namespaces")
    shared = new_domain()
    together = [(d / "a", shared, "/gu2", A), (d / "b", shared, "/", B)]
    alone = [(d / "a_alone", new_domain(), "/", A), (d / "b_alone", new_domain(), "/gu3", B)]
    _fly(together)
    _fly(alone)
    return d


def test_each_bag_holds_its_own_unit(flown):
    a, b = _topics(flown / "a" / "bag"), _topics(flown / "b" / "bag")
    assert a - GLOBAL == {itf.qualified(t, "/gu2") for t in b - GLOBAL}
    assert all(t.startswith("/gu2/") for t in a - GLOBAL)
    assert "/gu2/clock" in a and itf.CLOCK in b
    assert not [t for t in b if t.startswith("/gu2/")]
    assert itf.SIM_STATE in b and itf.STEERING_CMD in b


def test_neither_unit_disturbs_the_other(flown):
    ignore = set(WALL_TOPICS) | set(UNSTAMPED)
    for name in ("a", "b"):
        diffs, summary = compare_bags(flown / name / "bag", flown / f"{name}_alone" / "bag", ignore)
        assert not diffs, (name, diffs[:5])
        want = len(_topics(flown / "b" / "bag") - GLOBAL - set(UNSTAMPED))
        assert summary.startswith(f"{want} topics"), summary  # every stamped topic compared


def test_each_sim_saw_its_own_commands(flown):
    for name in ("a", "b", "a_alone", "b_alone"):
        m = json.loads((flown / name / "metrics.json").read_text())
        sim = m["sim_node"]
        assert sim["command_publishers"] == "one per topic", (name, sim)
        assert sim["rejected_commands"] == "0" and m["missed_deadlines"] == 0, (name, m)
        assert m["samples"] > 1500, (name, m["samples"])  # about 20 s at 100 Hz, from its bag
