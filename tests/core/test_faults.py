"""Fault syntax and injection (core/faults.py): hand-made samples and commands."""

import math

import pytest

from kite_gu.core.errors import ConfigError
from kite_gu.core.faults import (
    FOREVER,
    FaultInjector,
    ProcessFault,
    fault_text,
    parse_fault,
    with_faults,
)
from kite_gu.core.params import DirectionChange, FaultSpec, Gust, SystemParams, load_params
from kite_gu.core.sensors import (
    AnemometerSample,
    DrumSample,
    LineAngleSample,
    LoadCellSample,
    Measurements,
)


def _meas(t, phi=0.1, theta=0.5):
    return Measurements(
        line_angles=LineAngleSample(t, phi, theta),
        drums=DrumSample(t, (100.0, 100.1, 100.2), (1.0, 1.0, 1.0)),
        load_cell=LoadCellSample(t, 400.0),
        anemometer=AnemometerSample(t, 4.0, 0.2),
    )


def test_parse_every_form_and_round_trip():
    f = parse_fault("dropout:line_angles@60+5")
    assert f == FaultSpec(kind="dropout", target="line_angles", start=60.0, duration=5.0)
    assert parse_fault("bias:line_angles.elevation@10=0.05").duration == FOREVER
    assert parse_fault("spike:drums.speed@3=2").duration < 1e-3
    assert parse_fault("saturate:steering@70+3=-1").value == -1.0
    assert parse_fault("limit:main_drum@80+10=100").value == 100.0
    g = parse_fault("gust@60+5")
    assert isinstance(g, Gust) and (g.t_start, g.duration, g.speed_gain) == (60.0, 5.0, 0.5)
    assert g.rise_time == 0.0
    d = parse_fault("wind_shift@30+2=0.5")
    assert isinstance(d, DirectionChange) and (d.t_start, d.ramp_time, d.change) == (30, 2, 0.5)
    assert parse_fault("kill:controller_node@40") == ProcessFault("kill", "controller_node", 40, 2)
    assert parse_fault("stop:estimator_node@40+3").duration == 3.0
    for text in (
        "nan:anemometer.speed@1+2",
        "stuck:steering@5+1",
        "gust@1+2=0.3",
        "wind_shift@1+0=-0.4",
        "kill:reeling_node@9+0",
        "stop:sim_node@9+1.5",
    ):
        assert parse_fault(fault_text(parse_fault(text))) == parse_fault(text)


@pytest.mark.parametrize(
    "text, words",
    [
        ("dropout:line_angles", "expected KIND:TARGET@START"),
        ("dropout:radar@1+1", "not allowed"),
        ("melt:line_angles@1+1", "not allowed"),
        ("bias:line_angles@x=1", "START must be a number"),
        ("bias:line_angles@1", "VALUE is missing"),
        ("dropout:line_angles@1+1=3", "takes no =VALUE"),
        ("saturate:steering@1+1=0.5", "+1 or -1"),
        ("limit:main_drum@1+1=-5", "torque bound"),
        ("nan:steering@1+1", "does not apply"),
        ("dropout:drums.speed@1+1", "whole stream"),
        ("stop:controller_node@1", "DURATION is missing"),
        ("kill:rviz@1", "NODE must be one of"),
        ("kill:sim_node@1", "NODE must be one of estimator_node"),
        ("dropout@1+1", "needs a target"),
        ("dropout:drums@-1+1", ">= 0"),
    ],
)
def test_bad_specs_are_refused_with_the_reason(text, words):
    with pytest.raises(ConfigError) as exc:
        parse_fault(text)
    assert words in str(exc.value)
    assert text in str(exc.value)


def test_with_faults_sorts_faults_into_params_and_process_faults():
    p, procs = with_faults(
        SystemParams(),
        ["dropout:drums@1+2", "gust@5+3=0.5", "wind_shift@9=0.3", "stop:reeling_node@4+2"],
    )
    assert [f.target for f in p.sim.faults] == ["drums"]
    assert p.wind.gusts[0].t_start == 5.0 and p.wind.direction_changes[0].change == 0.3
    assert procs == [ProcessFault("stop", "reeling_node", 4.0, 2.0)]


def test_faults_load_from_yaml_mapping():
    p = load_params({"sim": {"faults": [{"kind": "nan", "target": "load_cell", "start": 3.0}]}})
    assert p.sim.faults[0] == FaultSpec(kind="nan", target="load_cell", start=3.0, duration=1.0)
    with pytest.raises(ConfigError, match="sim.faults"):
        load_params({"sim": {"faults": [{"kind": "nan", "target": "steering"}]}})


def test_sensor_faults_act_on_their_window_only():
    inj = FaultInjector(
        (
            FaultSpec(kind="dropout", target="line_angles", start=1.0, duration=0.5),
            FaultSpec(kind="nan", target="anemometer.speed", start=1.0, duration=0.5),
            FaultSpec(
                kind="bias", target="line_angles.elevation", start=2.0, duration=FOREVER, value=0.1
            ),
            FaultSpec(kind="inf", target="load_cell", start=1.2, duration=0.1),
        ),
        delta_max=0.2,
    )
    m = inj.measurements(_meas(0.99))
    assert m.line_angles.theta == 0.5 and m.anemometer.speed == 4.0
    m = inj.measurements(_meas(1.0))
    assert m.line_angles is None
    assert math.isnan(m.anemometer.speed) and m.anemometer.direction == 0.2
    assert m.drums.lengths == (100.0, 100.1, 100.2)
    assert m.load_cell.force == 400.0
    assert math.isinf(inj.measurements(_meas(1.25)).load_cell.force)
    m = inj.measurements(_meas(1.5))  # the dropout window is half-open
    assert m.line_angles.theta == 0.5 and m.anemometer.speed == 4.0
    m = inj.measurements(_meas(2.0))
    assert m.line_angles.theta == pytest.approx(0.6) and m.line_angles.phi == 0.1
    assert inj.active(1.25) == [
        "dropout:line_angles@1+0.5",
        "nan:anemometer.speed@1+0.5",
        "inf:load_cell@1.2+0.1",
    ]


def test_stuck_sensor_repeats_the_last_good_value_with_new_stamps():
    inj = FaultInjector(
        (FaultSpec(kind="stuck", target="line_angles", start=1.0, duration=1.0),), 0.2
    )
    inj.measurements(_meas(0.99, phi=0.3, theta=0.7))
    for t in (1.0, 1.5, 1.99):
        s = inj.measurements(_meas(t, phi=t, theta=t)).line_angles
        assert (s.stamp, s.phi, s.theta) == (t, 0.3, 0.7)
    assert inj.measurements(_meas(2.0, phi=2.0)).line_angles.phi == 2.0


def test_a_spike_hits_one_sample_and_all_drums_of_a_drum_field():
    inj = FaultInjector(
        (FaultSpec(kind="spike", target="drums.speed", start=1.005, duration=1e-6, value=3.0),), 0.2
    )
    assert inj.measurements(_meas(1.0)).drums.speeds == (1.0, 1.0, 1.0)
    assert inj.measurements(_meas(1.01)).drums.speeds == (4.0, 4.0, 4.0)
    assert inj.measurements(_meas(1.02)).drums.speeds == (1.0, 1.0, 1.0)


def test_actuator_faults():
    inj = FaultInjector(
        (
            FaultSpec(kind="stuck", target="steering", start=1.0, duration=1.0),
            FaultSpec(kind="saturate", target="steering", start=3.0, duration=1.0, value=-1.0),
            FaultSpec(kind="limit", target="main_drum", start=0.0, duration=FOREVER, value=100.0),
        ),
        delta_max=0.2,
    )
    assert inj.commands(0.9, 0.05, 300.0) == (0.05, 100.0)
    assert inj.commands(1.0, -0.1, -300.0) == (0.05, -100.0)  # held at the value before
    assert inj.commands(1.99, 0.1, 50.0) == (0.05, 50.0)
    assert inj.commands(2.0, 0.1, 50.0) == (0.1, 50.0)
    assert inj.commands(3.5, 0.1, 50.0) == (-0.2, 50.0)


def test_no_faults_passes_everything_through_unchanged():
    inj = FaultInjector((), 0.2)
    m = _meas(1.0)
    assert inj.measurements(m) is m
    assert inj.commands(1.0, 0.03, 12.0) == (0.03, 12.0)


def test_a_safe_interruption_of_traction_does_not_start_a_new_cycle():
    import numpy as np

    from kite_gu.core.metrics import cycle_metrics

    phase = ["traction"] * 4 + ["safe"] * 2 + ["traction"] * 2 + ["retraction"] * 2 + ["traction"]
    n = len(phase)
    t = np.arange(n, dtype=float)
    one = np.ones(n)
    cycles = cycle_metrics(t, np.array(phase), 0.5 * one, 0 * one, 100 * one, one, one, 1.0, 0.0)
    assert len(cycles) == 2
    assert cycles[0].complete and cycles[0].start == 0.0 and cycles[0].retraction_start_time == 8
    # a safe interruption of the retraction: traction after it starts the next cycle as usual
    phase = ["traction"] * 3 + ["retraction"] * 2 + ["safe"] + ["traction"] * 2
    t = np.arange(len(phase), dtype=float)
    one = np.ones(len(phase))
    cycles = cycle_metrics(t, np.array(phase), one, one, one, one, one, 1.0, 0.0)
    assert [c.start for c in cycles] == [0.0, 6.0]
