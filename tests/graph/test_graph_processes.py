"""kite_gu.graph.processes: the launcher's process handling, on plain Python children (no ROS):
stop order, SIGKILL after the timeout, faults and restarts, logs, exit codes, cleanup on every
exit path."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from rosutil import Recording

from kite_gu.graph import processes as gp

# A child that logs "<name> up ARGS" and, on SIGTERM, "<name> TERM": it writes <name>.term, then
# with "peer:OTHER" waits for OTHER.term (so it ends only if OTHER heard SIGTERM too, without a
# stop that waits for it first), with "after:A,B" logs which of A.done, B.done exist; it writes
# <name>.done and exits 0.
CHILD = r"""
import signal, sys, time
from pathlib import Path
name, mode = sys.argv[1], (sys.argv[2] if len(sys.argv) > 2 else "")
d = Path.cwd()
def term(*_):
    print(f"{name} TERM", flush=True)
    (d / f"{name}.term").touch()
    if mode.startswith("peer:"):
        while not (d / f"{mode[5:]}.term").exists():
            time.sleep(0.01)
    if mode.startswith("after:"):
        done = [n for n in mode[6:].split(",") if (d / f"{n}.done").exists()]
        print(f"{name} saw done {','.join(done)}", flush=True)
    (d / f"{name}.done").touch()
    sys.exit(0)
signal.signal(signal.SIGTERM, term)
print(f"{name} up {' '.join(sys.argv[2:])}", flush=True)
while True:
    time.sleep(0.05)
"""
STUBBORN = (
    "import signal, time\nsignal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
    "print('up', flush=True)\ntime.sleep(60)\n"
)


def _child(g: gp.Graph, name: str, *args: str, **kw) -> gp.Process:
    kw.setdefault("prefix", ["env", "-C", str(g.logs)])
    p = g.start(name, [sys.executable, "-c", CHILD, name, *args], **kw)
    _wait_log(g, name, "up")
    return p


def _wait_log(g: gp.Graph, name: str, text: str, timeout: float = 20.0) -> str:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        log = g[name].log.read_text()
        if text in log:
            return log
        time.sleep(0.02)
    raise AssertionError(f"{name} never logged {text!r}: {g[name].log.read_text()!r}")


def _state_becomes(pid: int, state: str, timeout: float = 20.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with open(f"/proc/{pid}/stat") as fh:
            if fh.read().rsplit(")", 1)[1].split()[0] == state:
                return True
        time.sleep(0.01)
    return False


def test_stop_terminates_all_at_once_then_the_last_ones(tmp_path):
    with gp.Graph(tmp_path) as g:
        _child(g, "recorder", "after:a,b")
        _child(g, "a", "peer:b")
        _child(g, "b", "peer:a")
        # a and b each end only once the other heard SIGTERM: a stop one at a time would
        # run into the timeout and kill them (-9)
        codes = g.stop(last=["recorder"], timeout=30)
    assert codes == {"a": 0, "b": 0, "recorder": 0}
    assert "recorder saw done a,b" in (tmp_path / "recorder.log").read_text()


def test_a_source_is_stopped_a_moment_before_the_others(tmp_path):
    """``source`` (a real-time sim_node) has its SIGTERM ``settle`` s before the others, so the
    nodes answering its last samples are still up when it stops; the last ones last."""
    with gp.Graph(tmp_path) as g:
        _child(g, "recorder", "after:a,b,sim")
        _child(g, "a", "after:sim")
        _child(g, "sim")
        _child(g, "b", "after:sim")
        codes = g.stop(last=["recorder"], source=["sim"], settle=0.5, timeout=30)
    assert codes == {"a": 0, "sim": 0, "b": 0, "recorder": 0}
    for name in ("a", "b"):
        assert f"{name} saw done sim" in (tmp_path / f"{name}.log").read_text()
    assert "recorder saw done a,b,sim" in (tmp_path / "recorder.log").read_text()


def test_a_process_ignoring_sigterm_is_killed_after_the_timeout(tmp_path):
    said = []
    with gp.Graph(tmp_path, say=said.append) as g:
        g.start("stubborn", [sys.executable, "-c", STUBBORN])
        _wait_log(g, "stubborn", "up")
        codes = g.stop(timeout=0.5)
    assert codes == {"stubborn": -signal.SIGKILL}
    assert any("did not stop on SIGTERM" in s for s in said)
    assert any("exited with code -9" in s and "stubborn.log" in s for s in said)


def test_kill_restart_appends_to_the_log_with_extra_arguments(tmp_path):
    with gp.Graph(tmp_path) as g:
        p = _child(g, "ctl")
        first = p.pid
        assert g.kill("ctl") == first and not p.running()
        assert g.exited() == {"ctl": -signal.SIGKILL}
        g.restart("ctl", ["resume"])
        log = _wait_log(g, "ctl", "ctl up resume")
        assert p.pid != first and p.restarts == 1 and g.pids() == {"ctl": p.pid}
        assert log.startswith("ctl up \n")  # the first start's line is kept
        assert p.argv[-1] == "ctl"  # a second restart would not repeat "resume"
        with pytest.raises(RuntimeError, match="still running"):
            g.restart("ctl")
    assert not p.running()


def test_suspend_and_resume_and_stop_of_a_suspended_process(tmp_path):
    with gp.Graph(tmp_path) as g:
        p = _child(g, "n")
        g.suspend("n")
        assert p.stopped
        assert _state_becomes(p.pid, "T")
        g.resume("n")
        assert not p.stopped
        g.suspend("n")
        assert g.stop() == {"n": 0}  # SIGCONT before SIGTERM: it hears it and exits cleanly


def test_stop_of_one_group_leaves_the_others(tmp_path):
    with gp.Graph(tmp_path) as g:
        _child(g, "x", group="one")
        _child(g, "y", group="two")
        assert g.stop(group="one") == {"x": 0}
        assert g["y"].running() and not g["x"].running()
    assert not g["y"].running()


def test_an_exception_in_the_block_stops_everything(tmp_path):
    with pytest.raises(ZeroDivisionError), gp.Graph(tmp_path) as g:
        p = _child(g, "n")
        1 / 0  # noqa: B018
    assert not p.running() and p.returncode == 0


def test_a_name_starts_once_and_prefix_and_env_apply(tmp_path):
    with gp.Graph(tmp_path, env={**os.environ, "KITE_T": "graph"}) as g:
        g.start(
            "e",
            ["-c", "import os; print(os.environ['KITE_T'], os.environ['KITE_U'])"],
            prefix=[sys.executable],
            env={"KITE_U": "own"},
        )
        assert g.wait("e", timeout=20) == 0
        assert g["e"].log.read_text().strip() == "graph own"
        with pytest.raises(ValueError, match="started already"):
            g.start("e", ["true"])


def test_sigterm_to_the_launcher_stops_its_children(tmp_path):
    """A launcher process (this module's CHILD under a Graph) ended by SIGTERM: its children
    are gone too, by the ``with`` block's cleanup."""
    code = f"""
import sys, time
from pathlib import Path
from kite_gu.graph import processes as gp
try:
    with gp.interrupt_on_signals(), gp.Graph(Path({str(tmp_path)!r})) as g:
        p = g.start("kid", [sys.executable, "-c", {CHILD!r}, "kid"], prefix=["env", "-C", g.logs])
        print(p.pid, flush=True)
        while True:
            time.sleep(0.05)
except gp.Interrupted as exc:
    sys.exit(exc.exit_code)
"""
    launcher = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    kid = int(launcher.stdout.readline())
    end = time.monotonic() + 20
    while "kid up" not in (tmp_path / "kid.log").read_text() and time.monotonic() < end:
        time.sleep(0.02)
    launcher.send_signal(signal.SIGTERM)
    assert launcher.wait(timeout=30) == 128 + signal.SIGTERM
    assert "kid TERM" in (tmp_path / "kid.log").read_text()
    with pytest.raises(ProcessLookupError):
        os.kill(kid, 0)


def test_sigkill_to_the_launcher_stops_its_children(tmp_path):
    """A launcher killed with SIGKILL runs no cleanup: its children get SIGTERM from the
    kernel (the parent-death signal) and end as on a stop, in their own group or session."""
    for new_session in (False, True):
        logs = tmp_path / f"session_{new_session}"
        code = f"""
import sys, time
from pathlib import Path
from kite_gu.graph import processes as gp
with gp.Graph(Path({str(logs)!r}), new_session={new_session}) as g:
    p = g.start("kid", [sys.executable, "-c", {CHILD!r}, "kid"], prefix=["env", "-C", g.logs])
    print(p.pid, flush=True)
    while True:
        time.sleep(0.05)
"""
        launcher = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
        kid = int(launcher.stdout.readline())
        end = time.monotonic() + 20
        while "kid up" not in (logs / "kid.log").read_text() and time.monotonic() < end:
            time.sleep(0.02)
        launcher.kill()
        assert launcher.wait(timeout=30) == -signal.SIGKILL
        end = time.monotonic() + 20
        while not (logs / "kid.done").exists() and time.monotonic() < end:
            time.sleep(0.02)
        assert "kid TERM" in (logs / "kid.log").read_text()
        while time.monotonic() < end:  # reaped by init once it exits
            try:
                os.kill(kid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.02)
        with pytest.raises(ProcessLookupError):
            os.kill(kid, 0)


def test_real_time_runs_the_nodes_off_the_control_path_at_a_lower_priority(tmp_path):
    """full_cycle.start_nodes in real time: the recorder, viz_node and the Foxglove bridge
    under topology.BACKGROUND_PREFIX, the control nodes as they are; in lockstep no prefix.
    And the prefix does what it says: a process and the threads it makes run at niceness 10."""
    from kite_gu.graph import full_cycle, topology

    opts = full_cycle.Options(viz=True, foxglove_port=0)
    for realtime in (True, False):
        g = Recording()
        started = full_cycle.start_nodes(g, tmp_path, opts, realtime=realtime)
        assert set(g.prefixes) == set(started)
        background = {"recorder_node", "viz_node", "foxglove_bridge"}
        for name, prefix in g.prefixes.items():
            want = list(topology.BACKGROUND_PREFIX) if realtime and name in background else []
            assert prefix == want, (realtime, name)
    with gp.Graph(tmp_path) as g:
        code = (
            "import os, threading\n"
            "seen = []\n"
            "t = threading.Thread(target=lambda: seen.append(os.nice(0))); t.start(); t.join()\n"
            "print(os.nice(0), seen[0])\n"
        )
        g.start("n", [sys.executable, "-c", code], prefix=list(topology.BACKGROUND_PREFIX))
        assert g.wait("n", timeout=20) == 0
        want = str(min(19, os.nice(0) + 10))  # relative to the launcher's own niceness
        assert g["n"].log.read_text().split() == [want, want]


def test_sim_node_waits_for_every_clock_subscription(tmp_path):
    """full_cycle's sim_node arguments: the monitor's /clock subscription and every started
    node's (the recorder's too, made only once sim_node is up). Counting the recorder out let
    a short run start before the monitor had discovered sim_node: a third of 3 s runs ended
    with the monitor never seeing /clock, a process fault never carried out."""
    from kite_gu.graph import full_cycle

    def clocks(**kw):
        opts = full_cycle.Options(**kw)
        started = full_cycle.start_nodes(Recording(), tmp_path, opts, realtime=False)
        args = full_cycle.sim_node_args(tmp_path, started)
        (value,) = [a.split(":=")[1] for a in args if a.startswith("sim.startup_clock_")]
        return int(value)

    assert clocks() == 3  # monitor, controller, recorder
    assert clocks(record=False) == 2  # monitor, controller
    assert clocks(compose=True) == 3  # the container's controller polls /clock as its own
    assert clocks(viz=True) == 3  # viz_node runs on the wall clock


def test_a_monitor_made_before_the_graph_connects_subscribes_only_when_asked():
    """full_cycle starts sim_node with the other nodes and makes the monitor at once, but its
    subscriptions only once the graph is connected: sim_node, which waits for the monitor's
    /clock subscription, takes no step before. run() subscribes if nobody did; once only."""
    from rosutil import isolation

    from kite_gu.graph.monitor import Monitor

    with isolation(), Monitor(1, subscribe=False) as mon:
        node = mon.node

        def clock_subs(want: int) -> int:
            end = time.monotonic() + 5.0
            while (n := node.count_subscribers("/clock")) != want and time.monotonic() < end:
                time.sleep(0.02)
            return n

        assert list(node.subscriptions) == []
        assert clock_subs(0) == 0
        mon.subscribe()
        topics = sorted(s.topic_name for s in node.subscriptions)
        assert topics == ["/controller/phase", "/diagnostics"]
        assert clock_subs(1) == 1
        mon.subscribe()  # a second call (run() makes one) adds nothing
        assert sorted(s.topic_name for s in node.subscriptions) == topics


def test_the_container_runs_its_nodes_with_their_own_lockstep_arguments():
    """--compose passes one argument set to all its nodes: the one each gets on its own."""
    from kite_gu.graph import topology

    assert set(topology.CONTAINED) <= set(topology.LOCKSTEP_ARGS)
    assert {topology.LOCKSTEP_ARGS[n] for n in topology.CONTAINED} == {topology.CONTAINER_ARGS}


def test_a_signal_while_a_process_starts_still_stops_it(tmp_path, monkeypatch):
    """SIGTERM arriving after a child's fork but before the Graph holds it (it used to raise
    there, so the Graph never stopped that child): it is raised once the start is done, and
    the block's cleanup stops the child."""
    popen, started = subprocess.Popen, []

    def popen_then_sigterm(*args, **kw):
        started.append(popen(*args, **kw))
        signal.raise_signal(signal.SIGTERM)
        return started[-1]

    monkeypatch.setattr(gp.subprocess, "Popen", popen_then_sigterm)
    try:
        with pytest.raises(gp.Interrupted) as exc, gp.interrupt_on_signals():
            with gp.Graph(tmp_path) as g:
                g.start("late", [sys.executable, "-c", "import time; time.sleep(60)"])
                pytest.fail("the start returned without raising the signal it saw")
        assert exc.value.signum == signal.SIGTERM
        assert started[0].poll() == -signal.SIGTERM
        assert g["late"].returncode == -signal.SIGTERM
    finally:
        for p in started:
            if p.poll() is None:
                p.kill()
                p.wait()


def test_a_signal_while_the_graph_stops_does_not_cut_the_stop_short(tmp_path, monkeypatch):
    """A second SIGTERM (or a Ctrl-C) while the Graph stops its processes: every one of them
    is still stopped and reaped, then it is raised."""
    terminate = gp.Graph._terminate

    def terminate_then_sigint(self, p):
        terminate(self, p)
        signal.raise_signal(signal.SIGINT)

    with pytest.raises(gp.Interrupted) as exc, gp.interrupt_on_signals():
        with gp.Graph(tmp_path) as g:
            kids = [_child(g, n) for n in ("a", "b", "c")]
            monkeypatch.setattr(gp.Graph, "_terminate", terminate_then_sigint)
    assert exc.value.signum == signal.SIGINT
    assert [k.returncode for k in kids] == [0, 0, 0]


# ------------------------------------------------------------------------- the transports
def test_auto_takes_udp_exactly_when_a_node_is_killed():
    assert gp.resolve_transport("auto", kills=True) == "udp"
    assert gp.resolve_transport("auto", kills=False) == "shm"
    for t in ("shm", "udp"):
        assert gp.resolve_transport(t, kills=True) == t
        assert gp.resolve_transport(t, kills=False) == t
    with pytest.raises(ValueError, match="expected one of auto, shm, udp, got 'tcp'"):
        gp.resolve_transport("tcp", kills=False)


def test_the_udp_transport_is_the_loopback_profile_without_shared_memory():
    """``udp``: the rmw takes the profile as it is (SYSTEM_DEFAULT: under LOCALHOST it would
    add its shared memory), and the profile has one transport, UDPv4 on 127.0.0.1, no
    built-in ones (shared memory among them), unicast discovery to 127.0.0.1 only."""
    import xml.etree.ElementTree as ET

    env = gp.isolated_env(7, env={}, transport="udp")
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert env["ROS_DOMAIN_ID"] == "7"
    ns = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(env[gp.PROFILE_VAR]).getroot()
    (desc,) = root.findall("p:transport_descriptors/p:transport_descriptor", ns)
    assert desc.findtext("p:type", namespaces=ns) == "UDPv4"
    assert [a.text for a in desc.findall("p:interfaceWhiteList/p:address", ns)] == ["127.0.0.1"]
    (part,) = root.findall("p:participant", ns)
    assert part.get("is_default_profile") == "true"
    rtps = part.find("p:rtps", ns)
    assert rtps.findtext("p:useBuiltinTransports", namespaces=ns) == "false"
    assert [t.text for t in rtps.findall("p:userTransports/p:transport_id", ns)] == [
        desc.findtext("p:transport_id", namespaces=ns)
    ]
    peers = rtps.findall("p:builtin/p:initialPeersList/p:locator/p:udpv4/p:address", ns)
    assert [a.text for a in peers] == ["127.0.0.1"]
    assert rtps.find("p:builtin/p:metatrafficMulticastLocatorList", ns) is None

    shm = gp.isolated_env(7, env={gp.PROFILE_VAR: "/some/own.xml"}, transport="shm")
    assert shm["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert shm[gp.PROFILE_VAR] == "/some/own.xml"  # shm leaves the user's profile alone


def test_the_udp_transport_refuses_a_profile_of_the_users_own():
    with pytest.raises(ValueError, match=r"names /some/own\.xml: merge the two profiles"):
        gp.isolated_env(7, env={gp.PROFILE_VAR: "/some/own.xml"}, transport="udp")
    same = gp.isolated_env(7, env={}, transport="udp")
    assert gp.isolated_env(7, env=same, transport="udp") == same  # its own again: fine


def test_the_launchers_participants_keep_to_localhost_whatever_the_transport(monkeypatch):
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    monkeypatch.setenv("ROS_DOMAIN_ID", "1")
    monkeypatch.delenv(gp.PROFILE_VAR, raising=False)
    nodes = gp.isolated_env(9, env={}, transport="udp")
    own = gp.launcher_env(nodes)  # the monitor's process
    assert own["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert own["ROS_DOMAIN_ID"] == "9" and gp.PROFILE_VAR not in own
    gp.join(nodes)  # this process's own participants (an observer)
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert os.environ["ROS_DOMAIN_ID"] == "9"
    assert gp.PROFILE_VAR not in os.environ  # the nodes' profile stays theirs


def test_full_cycle_takes_udp_for_a_kill_and_refuses_a_conflicting_profile(
    tmp_path, monkeypatch, capsys
):
    from kite_gu import scenario
    from kite_gu.graph import full_cycle

    def sc(*faults: str) -> scenario.Scenario:
        args = full_cycle.parser().parse_args([a for f in faults for a in ("--fault", f)])
        return scenario.from_args(args)

    assert full_cycle.transport_of("auto", sc("kill:controller_node@5")) == "udp"
    assert full_cycle.transport_of("auto", sc("stop:estimator_node@5+1")) == "shm"
    assert full_cycle.transport_of("shm", sc("kill:controller_node@5")) == "shm"
    monkeypatch.setenv(gp.PROFILE_VAR, "/some/own.xml")
    code = full_cycle.main(["--transport", "udp", "--out", str(tmp_path / "run")])
    assert code == 2
    assert "--transport: the udp transport sets" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # refused before the run's directory


# A monitor's process for MonitorProcess, without ROS: it logs its arguments, says what a run
# says (kite_gu.graph.monitor.emit's events), and tears down only once its stdin is closed.
FAKE_MONITOR = r"""
import json, sys
def emit(**e):
    print(json.dumps(e), flush=True)
print("argv " + " ".join(sys.argv[1:]), file=sys.stderr, flush=True)
emit(say="[monitor] up")
emit(connected=True)
if "lost" in sys.argv:
    sys.exit(0)
emit(progress={"sim_t": 1.0, "phase": "traction", "cycle": 0, "cycles": 1, "missed": "0",
               "real_time_factor": 2.0, "sim_real_time_factor": 2.5})
emit(resume={"phase": "traction"})
emit(due=1.5, resume={"phase": "traction", "cycle": 0.0, "side": -1.0})
emit(end=3, sim_t=2.0, sim_rtf=float("nan"))
sys.stdin.read()
print("teardown", file=sys.stderr, flush=True)
"""


class _Faults:
    """ProcessFaults' interface: carries out a fault once the sim time reaches it."""

    def __init__(self, start: float, node: str):
        from types import SimpleNamespace

        self.todo = [SimpleNamespace(start=start, node=node)]
        self.later: list = []
        self.carried: list = []

    def step(self, sim_t, resume):
        while self.todo and sim_t >= self.todo[0].start:
            self.carried.append((self.todo.pop(0).node, sim_t, dict(resume)))


def _monitor_process(tmp_path, faults, *extra):
    from kite_gu.graph.monitor import MonitorProcess

    g = gp.Graph(tmp_path / "logs")
    seen: dict = {"progress": [], "said": []}
    mon = MonitorProcess(
        g,
        cycles=1,
        connect=["sim_node"],
        connect_timeout=5.0,
        max_sim_time=2.0,
        faults=faults,
        on_progress=seen["progress"].append,
        say=seen["said"].append,
        command=[sys.executable, "-c", FAKE_MONITOR, *extra],
    )
    return g, mon, seen


def test_the_monitor_process_reports_to_the_launcher_which_carries_out_the_faults(tmp_path):
    """MonitorProcess: its command names what the process waits for and the fault times;
    the process's lines are said, its progress passed on, a fault it says is due carried out
    here with the controller's resume state, its exit code returned; it tears down only when
    told (finish), after the nodes would be stopped."""
    faults = _Faults(1.5, "controller_node")
    g, mon, seen = _monitor_process(tmp_path, faults)
    with g:
        assert mon.wait_connected()
        assert mon.run() == 3
        assert mon.progress.sim_t == 2.0
        log = tmp_path / "logs" / "monitor.log"
        assert "teardown" not in log.read_text()  # still waiting for the launcher's word
        assert mon.finish() == 0
    text = log.read_text()
    assert "teardown" in text
    argv = text.splitlines()[0]
    assert "--events" in argv and "--connect sim_node" in argv and "--max-sim-time 2.0" in argv
    assert "--due 1.5" in argv and "--controller-state" in argv
    assert seen["said"] == ["[monitor] up"]
    assert [p.sim_t for p in seen["progress"]] == [1.0]
    assert faults.carried == [
        ("controller_node", 1.5, {"phase": "traction", "cycle": 0.0, "side": -1.0})
    ]


def test_a_monitor_process_that_ends_without_a_word_is_reported(tmp_path):
    """A monitor's process that ends before it said how the run ended: EXIT_LOST, said."""
    from kite_gu.graph.monitor import EXIT_LOST

    g, mon, seen = _monitor_process(tmp_path, None, "lost")
    with g:
        assert mon.wait_connected()
        assert mon.run() == EXIT_LOST
        assert mon.finish() == 0
    assert any("ended (exit 0) before the run did" in t for t in seen["said"]), seen["said"]
