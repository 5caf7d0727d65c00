"""Faults through the node graph (scripts/full_cycle.sh --fault): the designed reactions of
docs/faults.md across real processes, on a short cycle (line 50 -> 90 m)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from kite_gu import bag as kbag
from kite_gu.ros import interface as itf

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "full_cycle.sh"
SHORT = ("--set", "control.supervisor.max_length=90")

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def _run(out: Path, *args: str, timeout: float = 900.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(SCRIPT), "--out", str(out), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _sim_diag(bag: Path) -> dict[str, str]:
    last: dict[str, str] = {}
    for _, msg in kbag.read_bag(bag, [itf.DIAGNOSTICS])[itf.DIAGNOSTICS]:
        for st in msg.status:
            if st.name == "kite_gu/sim_node":
                last = {kv.key: kv.value for kv in st.values}
    return last


def test_sensor_dropout_killed_controller_and_stopped_estimator(tmp_path):
    """A 1 s line-angle dropout (the estimator estimates without the stream after its sync
    timeout, the controller goes safe and resumes), the controller killed and restarted 2 s
    later (it resumes the phase it flew), the estimator stopped for 2 s (the controller's
    wall-clock watchdog puts it in 'safe'): the cycle completes, the sim counts the missed
    deadlines."""
    out = tmp_path / "run"
    faults = ("dropout:line_angles@15+1", "kill:controller_node@25", "stop:estimator_node@45+2")
    args = [*SHORT, "--cycles", "1"]
    for f in faults:
        args += ["--fault", f]
    proc = _run(out, *args)
    log = proc.stdout[-3000:] + proc.stderr[-3000:]
    assert proc.returncode == 0, log
    m = json.loads((out / "metrics.json").read_text())
    assert m["complete_cycles"] == 1 and m["within_safety_bounds"], log
    assert m["missed_deadlines"] > 0, log  # the dead and the stopped commander
    assert (
        "SIGKILL to controller_node" in proc.stderr and "restarted controller_node" in proc.stderr
    )
    # a run that kills a node flies over loopback UDP (--transport auto, docs/faults.md)
    assert "the nodes' transport: udp (a node is killed" in proc.stderr
    assert "SIGSTOP to estimator_node" in proc.stderr and "SIGCONT" in proc.stderr
    ctl_log = (out / "logs" / "controller_node.log").read_text()
    assert "resuming in phase traction" in ctl_log
    assert "no /estimator/estimate for" in ctl_log  # the watchdog during the stop
    phases = [m.data for _, m in kbag.read_bag(out / "bag", [itf.PHASE])[itf.PHASE]]
    assert phases.count("safe") >= 2, phases  # the dropout and the stopped estimator
    assert phases[-1] == "done"
    sim = _sim_diag(out / "bag")
    assert int(sim["missed_deadlines"]) == m["missed_deadlines"]
    est_log = (out / "logs" / "sim_node.log").read_text()
    assert "injected fault begins at t = 15.0" in est_log
    assert "injected fault ends at t = 16.0" in est_log


def test_drum_dropout_nan_angles_stuck_steering_gust_and_torque_limit(tmp_path):
    """Sensor, actuator and wind faults through the graph: the drums drop out for 3 s (the
    lockstep does not wait for a drum command nobody can answer; the estimator estimates
    with the line angles alone), NaN line angles for 1 s, the steering stuck for 2 s, a +50 %
    gust for 5 s and the drum torque limited to 100 N m for 5 s: the cycle completes, no
    deadline is missed, the controller went safe twice and came back."""
    out = tmp_path / "run"
    faults = (
        "dropout:drums@12+3",
        "nan:line_angles@25+1",
        "stuck:steering@35+2",
        "gust@45+5=0.5",
        "limit:main_drum@55+5=100",
    )
    args = [*SHORT, "--cycles", "1"]
    for f in faults:
        args += ["--fault", f]
    proc = _run(out, *args)
    log = proc.stdout[-3000:] + proc.stderr[-3000:]
    assert proc.returncode == 0, log
    m = json.loads((out / "metrics.json").read_text())
    assert m["complete_cycles"] == 1 and m["within_safety_bounds"], log
    assert m["missed_deadlines"] == 0, log
    phases = [x.data for _, x in kbag.read_bag(out / "bag", [itf.PHASE])[itf.PHASE]]
    assert phases[:5] == ["traction", "safe", "traction", "safe", "traction"], phases
    state = kbag.joint_state_arrays(out / "bag", itf.SIM_STATE)
    t, i = state["stamp"], itf.SIM_STATE_NAMES.index("motor_torque")
    limited = (t > 55.02) & (t < 60.0)
    assert abs(state["position"][limited, i]).max() <= 100.0 + 1e-9
    sim_log = (out / "logs" / "sim_node.log").read_text()
    for f in faults[:3] + faults[4:]:
        assert (
            f"injected fault begins at t = {float(f.split('@')[1].split('+')[0]):.2f} s: {f}"
            in sim_log
        )


def test_a_dead_commander_never_hangs_the_lockstep(tmp_path):
    """The reeling node killed for good: each step waits the deadline, then goes on with the
    last torque; the run reaches its sim-time limit and the misses are counted."""
    out = tmp_path / "dead"
    proc = _run(
        out,
        *SHORT,
        "--set",
        "sim.lockstep_deadline=0.05",
        "--set",
        "sim.duration=14",
        "--max-sim-time",
        "14",
        "--fault",
        "kill:reeling_node@10+0",
        timeout=600,
    )
    log = proc.stdout[-3000:] + proc.stderr[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["sim_time"] >= 13.9, log
    sim = _sim_diag(out / "bag")
    # 4 s at 100 Hz without the reeling node's commands
    assert int(sim.get("missed_main_drum_cmd", 0)) >= 350, (sim, log)
    # the live controller kept answering: far fewer of its commands missed (a 50 ms deadline
    # on a loaded machine misses some)
    assert int(sim.get("missed_steering_cmd", 0)) < int(sim["missed_main_drum_cmd"]) / 4, sim


def test_bad_fault_options_are_refused(tmp_path):
    for spec, words in (
        ("dropout:radar@1+1", "not allowed"),
        ("kill:sim_node@1", "NODE must be one of"),
        ("gust@x", "START must be a number"),
    ):
        proc = _run(tmp_path / spec.replace(":", "_"), "--fault", spec, timeout=120)
        assert proc.returncode == 2 and words in proc.stderr, proc.stderr[-2000:]
