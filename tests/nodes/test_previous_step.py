"""kite_gu.ros.previous_step: which controller step a node's step goes by (no processes), and
the /controller/state decoder it is fed from."""

from __future__ import annotations

import dataclasses
import math

import pytest
from rclpy.serialization import serialize_message

from kite_gu.ros import codecs
from kite_gu.ros import interface as itf
from kite_gu.ros.previous_step import NO_STEP, ControlStep, PreviousStep
from kite_gu.ros.vocab import Phase

MS = 1_000_000  # ns
DT = 10 * MS


def step(k: int, phase: Phase = Phase.TRACTION, scale: float = 1.0) -> ControlStep:
    return ControlStep(k * DT, phase, scale, 2.0)


def test_the_first_step_goes_by_the_defaults_at_once():
    f = PreviousStep(0.5)
    assert f.choose(0, -1, 0.0, 0.0) == NO_STEP
    assert f.timeouts == 0


def test_a_step_goes_by_the_state_of_the_step_before_even_when_a_newer_one_is_there():
    f = PreviousStep(0.5)
    f.add(step(3, Phase.TRACTION, 0.9))
    f.add(step(4, Phase.TRANSITION, 0.5))  # the controller already answered step 4
    # step 4 of the node (previous 3): the controller's step 3, not 4
    assert f.choose(4 * DT, 3 * DT, 0.0, 0.0) == step(3, Phase.TRACTION, 0.9)
    assert f.choose(5 * DT, 4 * DT, 0.0, 0.0) == step(4, Phase.TRANSITION, 0.5)


def test_the_arrival_order_of_states_does_not_matter():
    a, b = PreviousStep(0.5), PreviousStep(0.5)
    for k in (1, 2, 3):
        a.add(step(k, scale=k / 10))
    for k in (3, 1, 2):
        b.add(step(k, scale=k / 10))
    for k in (2, 3, 4):
        assert a.choose(k * DT, (k - 1) * DT, 0.0, 0.0) == b.choose(k * DT, (k - 1) * DT, 0, 0)


def test_a_missing_state_is_waited_for_then_the_newest_is_taken_once():
    f = PreviousStep(0.5)
    f.add(step(1, Phase.RETRACTION, 0.7))
    # node step 3 needs the controller's step 2: wait until 0.5 s have passed
    assert f.choose(3 * DT, 2 * DT, 10.0, 10.2) is None
    assert f.timeouts == 0
    assert f.choose(3 * DT, 2 * DT, 10.0, 10.6) == step(1, Phase.RETRACTION, 0.7)
    assert f.timeouts == 1
    # the controller is not answering: the next steps do not wait
    assert f.choose(4 * DT, 3 * DT, 11.0, 11.0) == step(1, Phase.RETRACTION, 0.7)
    assert f.timeouts == 1
    # it is back: waited for again
    f.add(step(4))
    assert f.choose(6 * DT, 5 * DT, 12.0, 12.0) is None


def test_after_a_wait_the_latched_phase_wins_over_an_older_state():
    f = PreviousStep(0.5)
    f.add(step(1, Phase.TRACTION, 0.4))
    f.latched(Phase.SAFE)  # the controller's watchdog
    got = f.choose(3 * DT, 2 * DT, 0.0, 1.0)
    assert got.phase == Phase.SAFE and got.reel_in_scale == 0.4
    # ... but never over the state of the step before
    f.add(step(3, Phase.TRACTION))
    assert f.choose(4 * DT, 3 * DT, 0.0, 0.0).phase == Phase.TRACTION


def test_the_latched_phase_alone_before_any_state():
    f = PreviousStep(0.0)  # real time: never waits
    f.latched(Phase.RETRACTION)
    assert f.choose(5 * DT, 4 * DT, 0.0, 0.0) == ControlStep(-1, Phase.RETRACTION)


def test_force_and_no_wait():
    f = PreviousStep(0.5)
    assert f.choose(3 * DT, 2 * DT, 0.0, 0.0, force=True) == NO_STEP
    g = PreviousStep(0.0)
    assert g.choose(3 * DT, 2 * DT, 0.0, 0.0) == NO_STEP


def test_only_the_newest_states_are_kept():
    f = PreviousStep(0.5, keep=4)
    for k in range(10):
        f.add(step(k, scale=k / 10))
    assert f.choose(10 * DT, 9 * DT, 0.0, 0.0).reel_in_scale == 0.9
    # step 3's state is gone: a step that needs it goes by none it has (waits)
    assert f.choose(4 * DT, 3 * DT, 0.0, 0.0) is None


def test_a_bad_wait_is_refused():
    with pytest.raises(ValueError, match="wait_wall"):
        PreviousStep(-1.0)


def _state(values, t=1.25, mode="figure_eight"):
    msg = itf.joint_state(t, itf.CONTROLLER_NAMES, values)
    msg.header.frame_id = mode
    return serialize_message(msg)


def _values(**kw):
    v = dict.fromkeys(itf.CONTROLLER_NAMES, 0.0)
    v["reel_out_factor"] = math.nan  # no settings schedule
    v.update(kw)
    return [v[n] for n in itf.CONTROLLER_NAMES]


def test_control_step_reads_the_controller_state():
    data = _state(_values(phase_code=2.0, reel_in_scale=0.25, reel_in_speed=1.5))
    got = codecs.control_step(data)
    assert got.reel_out_factor != got.reel_out_factor  # NaN: no schedule
    want = ControlStep(1_250_000_000, Phase.RETRACTION, 0.25, 1.5, 1.0)
    assert dataclasses.replace(got, reel_out_factor=1.0) == want
    # NaN speed: the requested one (the core decides); NaN scale: no scaling
    got = codecs.control_step(_state(_values(reel_in_scale=math.nan, reel_in_speed=math.nan)))
    assert got.phase == Phase.TRACTION and math.isnan(got.reel_in_speed)
    # a settings schedule's reel-out factor reaches the reeling; NaN: the reeling's own
    assert math.isnan(got.reel_out_factor)
    step = codecs.control_step(_state(_values(reel_in_speed=1.0, reel_out_factor=1.75)))
    assert step.reel_out_factor == 1.75


@pytest.mark.parametrize(
    "values, why",
    [
        (_values(phase_code=7.0), "phase_code"),
        (_values(phase_code=1.5), "phase_code"),
        (_values(phase_code=math.nan), "phase_code"),
        (_values(reel_in_scale=1.5), "reel_in_scale"),
        (_values(reel_in_speed=-1.0), "reel_in_speed"),
        (_values(reel_in_speed=1.0, reel_out_factor=0.0), "reel_out_factor"),
        (_values(reel_in_speed=1.0, reel_out_factor=-2.0), "reel_out_factor"),
        (_values()[:-1], "values"),
    ],
)
def test_control_step_refuses_what_is_not_a_controller_step(values, why):
    got = codecs.control_step(_state(values))
    assert isinstance(got, str) and why in got
