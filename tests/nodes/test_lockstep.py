"""kite_gu.ros.lockstep: sim_node's command acceptance and stepping, with hand-made sequences.

No ROS and no clock: wall times are numbers given to the calls, the simulator is a function
that records the commands of each step, and the counters are a dict.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from kite_gu.ros import lockstep as ls
from kite_gu.ros.lockstep import MAIN_DRUM, STEERING, Lockstep

DT = 10_000_000  # 10 ms [ns]
TORQUE0 = -5.0
CTL, REEL = "controller_node:11", "reeling_node:12"


class Run:
    """A Lockstep with recorded counters and a fake simulator (``step`` records the commands
    and says whether to go on; ``samples`` picks what each step publishes)."""

    def __init__(self, mode: str = "lockstep", timeout: float = 0.5, steps: int = 10**9):
        self.counters: dict[str, int] = {}
        self.lock = Lockstep(mode, DT, 0.0, TORQUE0, timeout, self.count)
        self.steps: list[tuple[float, float]] = []
        self.max_steps = steps
        self.samples = lambda k: (True, True)  # (line angles, drums) of step k
        self.wall = 100.0

    def count(self, key: str) -> None:
        self.counters[key] = self.counters.get(key, 0) + 1

    def step(self, delta: float, torque: float) -> bool:
        self.steps.append((delta, torque))
        self.lock.stepped(*self.samples(self.lock.k + 1))
        self.lock.samples_sent(self.wall)
        return len(self.steps) < self.max_steps

    def clock(self) -> float:
        return self.wall

    def advance(self, deadline: float = 0.2) -> None:
        self.lock.advance(self.step, self.clock, deadline)

    def start(self) -> None:
        self.lock.start(self.wall)
        self.advance()

    def cmd(self, topic: str, k: int, value: float, source: str | None = "", dt=0.001):
        """A command stamped step ``k`` arriving ``dt`` wall seconds later; advances when the
        step completes (as sim_node does)."""
        self.wall += dt
        if source == "":  # the default: the usual node of the topic
            source = CTL if topic == STEERING else REEL
        v = self.lock.command(topic, k * DT, value, source, self.wall)
        if v.step_complete:
            self.advance()
        return v

    def answer(self, k: int, delta: float, torque: float):
        return self.cmd(STEERING, k, delta), self.cmd(MAIN_DRUM, k, torque)


# -------------------------------------------------------------------------------- lockstep
def test_the_first_period_runs_with_the_initial_commands_then_each_step_waits_for_both():
    r = Run()
    r.start()
    assert r.steps == [(0.0, TORQUE0)] and r.lock.k == 1 and r.lock.waiting()
    v = r.cmd(STEERING, 1, 0.1)
    assert v.accepted and not v.step_complete and r.lock.k == 1  # one answer: still waiting
    v = r.cmd(MAIN_DRUM, 1, 7.0)
    assert v.step_complete and r.lock.k == 2 and r.steps[-1] == (0.1, 7.0)
    for k in range(2, 6):
        r.answer(k, 0.01 * k, float(k))
    assert r.lock.k == 6 and r.steps[-1] == (0.05, 5.0)
    assert r.counters == {}
    assert r.lock.deadline == pytest.approx(r.wall + 0.2)
    assert r.lock.last() == (0.05, 5.0)


def test_the_drum_command_may_come_first():
    r = Run()
    r.start()
    assert not r.cmd(MAIN_DRUM, 1, 3.0).step_complete
    assert r.cmd(STEERING, 1, -0.2).step_complete
    assert r.steps[-1] == (-0.2, 3.0)


def test_a_missed_deadline_goes_on_with_the_last_commands():
    r = Run()
    r.start()
    r.answer(1, 0.1, 1.0)  # step 2 published
    r.cmd(STEERING, 2, 0.2)  # the drum command of step 2 never comes
    assert not r.lock.deadline_passed(r.lock.deadline - 1e-6)
    assert r.lock.deadline_passed(r.lock.deadline)
    assert r.counters == {"missed_deadlines": 1, "missed_main_drum_cmd": 1}
    r.advance()
    assert r.steps[-1] == (0.2, 1.0) and r.lock.k == 3
    # nothing answers step 3: both missing
    assert r.lock.deadline_passed(r.lock.deadline + 5.0)
    assert r.counters["missed_steering_cmd"] == 1 and r.counters["missed_main_drum_cmd"] == 2
    r.advance()
    assert r.steps[-1] == (0.2, 1.0) and r.counters["missed_deadlines"] == 2


def test_a_late_answer_is_the_last_command_but_does_not_complete_a_step():
    r = Run()
    r.start()
    r.answer(1, 0.1, 1.0)
    r.cmd(STEERING, 2, 0.2)
    r.lock.deadline_passed(r.lock.deadline)
    r.advance()  # step 3 published without the drum answer of step 2
    v = r.cmd(MAIN_DRUM, 2, 9.0)  # the answer to step 2, late
    assert v.accepted and not v.step_complete and r.counters["late_commands"] == 1
    assert r.lock.last() == (0.2, 9.0) and r.lock.k == 3
    r.answer(3, 0.3, 3.0)
    assert r.steps[-1] == (0.3, 3.0) and r.lock.k == 4


def test_stale_duplicate_and_future_commands_are_dropped():
    r = Run()
    r.start()
    r.answer(1, 0.1, 1.0)
    r.answer(2, 0.2, 2.0)  # step 3 published
    dup = r.cmd(STEERING, 2, 0.9)
    back = r.cmd(STEERING, 1, 0.8)
    future = r.cmd(STEERING, 4, 0.7)
    assert [v.kind for v in (dup, back, future)] == ["stale", "stale", "future"]
    assert not any(v.accepted for v in (dup, back, future))
    assert dup.message == "dropped steering_cmd stamped 0.020 s: not newer"
    assert future.message == "dropped steering_cmd stamped 0.040 s: after the last step"
    assert r.counters == {"stale_commands": 2, "stale_steering_cmd": 2, "future_commands": 1}
    assert r.lock.last() == (0.2, 2.0) and r.lock.k == 3  # none of them applied
    # out of order: step 3's drum answer, then an older drum command
    r.cmd(MAIN_DRUM, 3, 3.0)
    assert r.cmd(MAIN_DRUM, 2, 2.5).kind == "stale"
    assert r.cmd(STEERING, 3, 0.3).step_complete
    assert r.steps[-1] == (0.3, 3.0)


def test_a_duplicate_answer_does_not_step_twice():
    r = Run()
    r.start()
    r.cmd(STEERING, 1, 0.1)
    assert r.cmd(STEERING, 1, 0.1).kind == "stale"
    assert r.lock.k == 1 and r.lock.waiting()


def test_steps_without_drums_or_samples_are_not_waited_for():
    r = Run()
    # step 2: no drums (the reeling has nothing to answer), step 3: no samples at all
    r.samples = lambda k: {2: (True, False), 3: (False, False)}.get(k, (True, True))
    r.start()
    r.answer(1, 0.1, 1.0)  # publishes step 2 (angles only)
    assert r.lock.k == 2 and r.lock.pending[MAIN_DRUM] == 1.0
    assert r.cmd(STEERING, 2, 0.2).step_complete  # only the steering is waited for
    # step 3 has nothing to answer: step 4 follows at once with the last commands
    assert r.lock.k == 4 and r.steps[-2:] == [(0.2, 1.0), (0.2, 1.0)]
    assert r.counters == {}


def test_the_run_ends_at_its_duration():
    r = Run(steps=3)
    r.start()
    r.answer(1, 0.1, 1.0)
    r.answer(2, 0.2, 2.0)
    assert len(r.steps) == 3 and r.lock.k == 3  # step() said stop: no more
    assert r.lock.duration_reached(0.03) and not r.lock.duration_reached(0.05)
    assert not r.lock.duration_reached(0.0)  # 0: no end
    r.lock.end("duration", crashed=False, now=r.wall)
    assert r.lock.state == ls.ENDED and r.lock.deadline == math.inf
    assert not r.lock.deadline_passed(1e9)
    r.cmd(STEERING, 3, 0.3)  # answers after the end change the last command only
    assert r.lock.k == 3 and r.lock.last()[0] == 0.3


def test_commands_before_the_start_count_only_as_last_commands():
    r = Run()
    assert r.cmd(STEERING, 0, 0.4).accepted
    assert r.cmd(MAIN_DRUM, 1, 1.0).kind == "future"
    assert r.lock.state == ls.WAITING and r.lock.k == 0 and r.lock.last() == (0.4, TORQUE0)
    r.start()
    assert r.steps == [(0.4, TORQUE0)]


# ------------------------------------------------------------------------------ sources
def test_one_source_per_topic_until_it_is_silent_for_the_timeout():
    r = Run(timeout=0.5)
    r.start()
    assert r.cmd(STEERING, 1, 0.1, source=CTL).accepted
    other = r.cmd(MAIN_DRUM, 1, 5.0, source=REEL)  # another topic: its own source
    assert other.step_complete
    second = r.cmd(STEERING, 2, 0.9, source="controller_node:99")
    assert second.kind == "ignored" and not second.accepted and second.log_throttled
    assert second.message == (
        "ignored steering_cmd from 'controller_node:99' (following 'controller_node:11')"
    )
    assert r.counters == {"ignored_commands": 1, "ignored_steering_cmd": 1}
    assert r.lock.command_sources() == f"steering_cmd={CTL}, main_drum_cmd={REEL}"
    # the followed controller goes silent; after the timeout the new one takes over
    taken = r.cmd(STEERING, 2, 0.8, source="controller_node:99", dt=0.6)
    assert taken.accepted and r.counters["source_changes"] == 1 and not taken.log_throttled
    assert taken.log.startswith("steering_cmd: command source 'controller_node:11' silent for")
    assert r.cmd(STEERING, 2, 0.7, source=CTL).kind == "ignored"  # the old one: now ignored
    assert r.lock.command_sources() == f"steering_cmd=controller_node:99, main_drum_cmd={REEL}"
    assert r.lock.last()[0] == 0.8


def test_an_unreadable_source_is_followed_like_any_other():
    r = Run()
    assert r.cmd(STEERING, 0, 0.1, source=None).accepted is True
    assert r.lock.command_sources() == "none"  # None == no owner yet: nothing recorded
    assert r.cmd(MAIN_DRUM, 0, 1.0, source=REEL).accepted
    assert r.lock.command_sources() == f"main_drum_cmd={REEL}"


def test_a_source_change_and_a_stale_stamp_report_both():
    r = Run(timeout=0.1)
    r.start()
    r.answer(1, 0.1, 1.0)
    v = r.cmd(STEERING, 1, 0.5, source="controller_node:2", dt=1.0)
    assert v.kind == "stale" and v.log and r.counters["source_changes"] == 1


# -------------------------------------------------------------------------------- latency
def test_latency_is_measured_from_the_samples_to_the_first_answer():
    r = Run()
    r.start()  # step 1 sent at wall 100.0
    r.cmd(STEERING, 1, 0.1, dt=0.004)
    r.cmd(MAIN_DRUM, 1, 1.0, dt=0.002)
    s = r.lock.gates[STEERING].latency.summary()
    d = r.lock.gates[MAIN_DRUM].latency.summary()
    assert s["n"] == 1 and s["max_ms"] == pytest.approx(4.0)
    assert d["n"] == 1 and d["max_ms"] == pytest.approx(6.0)
    r.cmd(STEERING, 1, 0.1)  # stale: not a second latency sample
    assert r.lock.gates[STEERING].latency.count == 1


# ------------------------------------------------------------------------------ realtime
def test_realtime_never_waits_and_takes_the_last_commands():
    r = Run(mode="realtime")
    assert r.lock.realtime_commands() is None  # not started
    r.lock.start(r.wall)
    assert r.lock.realtime_commands() == (0.0, TORQUE0)
    r.step(*r.lock.realtime_commands())
    r.step(*r.lock.realtime_commands())
    v = r.cmd(STEERING, 2, 0.3)
    assert v.accepted and not v.step_complete and r.counters == {}  # no handshake, no "late"
    r.cmd(MAIN_DRUM, 1, 4.0)
    assert r.lock.realtime_commands() == (0.3, 4.0)
    assert not r.lock.deadline_passed(1e9)
    r.lock.end("duration", False, r.wall + 2.0)
    assert r.lock.realtime_commands() is None


def test_real_time_factor():
    r = Run(mode="realtime")
    assert math.isnan(r.lock.real_time_factor(0.0))
    r.lock.start(10.0)
    for _ in range(100):
        r.lock.stepped(True, True)
    assert r.lock.real_time_factor(10.5) == pytest.approx(2.0)  # 1 s of sim in 0.5 s
    r.lock.end("duration", False, 11.0)
    assert r.lock.real_time_factor(99.0) == pytest.approx(1.0)  # frozen at the end


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError):
        Lockstep("fast", DT, 0.0, 0.0, 1.0, lambda k: None)
    with pytest.raises(ValueError):
        Lockstep("lockstep", 0, 0.0, 0.0, 1.0, lambda k: None)


def test_the_module_does_not_import_ros():
    code = (
        "import json, sys; import kite_gu.ros.lockstep; "
        "print(json.dumps(sorted(m for m in sys.modules "
        "if m.split('.')[0] == 'rclpy' or m.split('.')[0].endswith('_msgs'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []
