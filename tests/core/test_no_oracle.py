"""No oracle: the estimator, supervisor with its controllers and the reeling never see the
simulated world (wind, sensor errors, faults, simulation settings), in-process or in a node."""

from __future__ import annotations

import dataclasses
import math

import pytest

from kite_gu.core import control as ctl
from kite_gu.core import runner
from kite_gu.core.estimator import Estimator
from kite_gu.core.ground_view import (
    HIDDEN_SECTIONS,
    Hidden,
    OracleError,
    design_plant,
    ground_view,
    is_ground_view,
)
from kite_gu.core.params import SystemParams, replace_path
from kite_gu.core.reeling import Reeling
from kite_gu.core.simulator import Commands, Simulator

PARAMS = SystemParams()


def test_the_view_hides_the_simulated_world_and_keeps_the_ground_unit():
    gv = ground_view(PARAMS)
    assert is_ground_view(gv) and not is_ground_view(PARAMS)
    for section in HIDDEN_SECTIONS:
        assert isinstance(getattr(gv, section), Hidden)
        with pytest.raises(OracleError, match=section):
            _ = getattr(gv, section).speed
    assert gv.wing == PARAMS.wing and gv.control == PARAMS.control
    assert gv.estimator == PARAMS.estimator and gv.main_drum == PARAMS.main_drum
    assert ground_view(gv) is gv
    # a copy of the view would have to read the hidden sections: refused
    with pytest.raises(Exception):  # noqa: B017 - the record's validation or OracleError
        dataclasses.replace(gv, control=PARAMS.control)


def test_design_plant_is_the_ground_unit_in_a_uniform_design_wind():
    world = replace_path(replace_path(PARAMS, "wind.shear_exponent", 0.3), "wind.direction", 1.0)
    plant = design_plant(ground_view(world), 7.0)
    assert plant.wind.speed == 7.0 and plant.wind.shear_exponent == 0.0
    assert plant.wind.direction == 0.0 and plant.wing == world.wing


def test_the_ground_units_objects_hold_views():
    assert is_ground_view(ctl.Supervisor(PARAMS).params)
    assert is_ground_view(Reeling(PARAMS).params)


def _world(**changes) -> SystemParams:
    p = PARAMS
    for k, v in changes.items():
        p = replace_path(p, k, v)
    return p


def test_the_controllers_decide_alike_whatever_the_simulated_world_says():
    """Two configurations that differ only in the simulated world (wind, sensors, seed, faults,
    mode) give the ground unit's objects the same inputs-to-outputs map: the same estimate
    sequence, fed to both, gives bit-identical estimates, commands and torques. A controller
    that read a simulated-wind parameter would fail here (and raise OracleError first)."""
    a = PARAMS
    b = _world(
        **{
            "wind.speed": 9.0,
            "wind.direction": 0.7,
            "wind.shear_exponent": 0.2,
            "wind.veer": 0.003,
            "wind.turbulence_intensity": 0.2,
            "sensors.anemometer.direction_bias": 0.3,
            "sensors.load_cell.bias": 40.0,
            "sim.seed": 99,
            "sim.mode": "realtime",
        }
    )
    # one flight in a's world, closed loop, its measurements kept; then the same measurements
    # replayed into objects made from b's configuration
    sim = Simulator(a, seed=3)
    meas = []
    outs = []
    for params, feed in ((a, None), (b, meas)):
        gv = ground_view(params)
        est, sup, reel = Estimator(gv.estimator), ctl.Supervisor(gv), Reeling(gv)
        cmd = Commands(0.0, params.control.reeling.torque_min)
        seq = []
        for k in range(4000):
            t = 0.01 * (k + 1)
            if feed is None:
                _, m = sim.step(cmd, 0.01)
                meas.append(m)
            else:
                m = feed[k]
            e = est.update(t, m, sup.phase == ctl.TRACTION)
            o = sup.update(t, e)
            speed = m.drums.speeds[0] if m.drums is not None else math.nan
            force = m.load_cell.force if m.load_cell is not None else math.nan
            ro = reel.update(t, o.phase, speed, force, o.reel_in_scale, o.reel_in_speed)
            cmd = Commands(o.delta_ref, ro.torque)
            seq.append((e, o, ro.torque))
        outs.append(seq)
    assert repr(outs[0]) == repr(outs[1])  # NaN-safe, bit for bit (repr round-trips floats)


def test_a_closed_loop_run_never_reads_the_world_from_the_ground_unit():
    """The in-process runner builds the estimator, supervisor and reeling from the view: a
    full cycle with shear, veer, turbulence and an anemometer fault flies without OracleError,
    and the supervisor's design does not change with the simulated wind."""
    p = _world(
        **{
            "wind.speed": 6.0,
            "wind.shear_exponent": 0.14,
            "wind.veer": 0.002,
            "wind.turbulence_intensity": 0.05,
            "sensors.anemometer.direction_bias": 0.3,
            "control.supervisor.cycles": 1,
        }
    )
    res = runner.run(p, duration=300.0)
    assert res.ended == "cycles", res.ended
    assert res.design == ctl.design_elevation(ground_view(PARAMS))
