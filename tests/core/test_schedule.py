"""kite_gu.core.schedule and its use by the supervisor and the reeling: interpolation by hand,
refusals naming the field, and a flight whose settings are picked on the estimated wind."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kite_gu.core import control as ctl
from kite_gu.core import runner
from kite_gu.core import schedule as sch
from kite_gu.core.errors import ConfigError
from kite_gu.core.ground_view import ground_view, is_ground_view
from kite_gu.core.params import SystemParams, replace_path
from kite_gu.core.reeling import Reeling


def _sched(**settings) -> sch.Schedule:
    body = {"wind_speed": [4.0, 6.0, 10.0]}
    body.update(settings)
    return sch.load_schedule({"schedule": body})


def test_interpolation_between_and_beyond_the_points_by_hand():
    s = _sched(max_length=[110.0, 130.0, 150.0], theta_ref=[1.0, 1.2, 1.1])
    # 5 m/s: half way between 4 and 6; 8 m/s half way between 6 and 10
    assert s.at(5.0) == {
        "control.supervisor.max_length": pytest.approx(120.0),
        "control.theta_ref": pytest.approx(1.1),
    }
    assert s.at(8.0)["control.supervisor.max_length"] == pytest.approx(140.0)
    assert s.at(8.0)["control.theta_ref"] == pytest.approx(1.15)
    assert s.at(6.5)["control.supervisor.max_length"] == pytest.approx(130.0 + 20.0 * 0.125)
    # at a point exactly, and the end points hold outside
    assert s.at(6.0)["control.theta_ref"] == 1.2
    assert s.at(2.0) == s.point(0) and s.at(4.0) == s.point(0)
    assert s.at(30.0) == s.point(2) and s.at(10.0) == s.point(2)
    assert s.weights(5.0) == (0, 1, 0.5) and s.weights(3.0) == (0, 0, 0.0)
    with pytest.raises(ValueError, match="NaN"):
        s.at(math.nan)


def test_one_point_is_a_constant_schedule():
    s = sch.load_schedule({"schedule": {"wind_speed": [5.0], "reel_out_factor": [2.0]}})
    for w in (1.0, 5.0, 12.0):
        assert s.at(w) == {"control.reeling.traction_torque_factor": 2.0}


@pytest.mark.parametrize(
    "body, words",
    [
        ({"wind_speed": [4.0, 6.0], "eight_wide": [0.3, 0.3]}, "schedule.eight_wide: not a"),
        ({"wind_speed": [4.0, 6.0], "theta_ref": [1.0]}, "schedule.theta_ref: 1 values for 2"),
        ({"wind_speed": [6.0, 4.0], "theta_ref": [1.0, 1.0]}, "schedule.wind_speed[1]"),
        ({"wind_speed": [4.0, 4.0], "theta_ref": [1.0, 1.0]}, "strictly increasing"),
        ({"wind_speed": [0.0, 4.0], "theta_ref": [1.0, 1.0]}, "schedule.wind_speed[0]"),
        ({"wind_speed": [], "theta_ref": []}, "at least one wind speed"),
        ({"theta_ref": [1.0]}, "schedule.wind_speed: missing"),
        ({"wind_speed": [4.0], "theta_ref": [".nan"]}, "schedule.theta_ref[0]"),
        ({"wind_speed": [4.0], "theta_ref": [float("inf")]}, "schedule.theta_ref[0]"),
        ({"wind_speed": [4.0], "theta_ref": [True]}, "schedule.theta_ref[0]"),
        ({"wind_speed": "4", "theta_ref": [1.0]}, "schedule.wind_speed: expected a list"),
        ({"wind_speed": [4.0]}, "no setting given"),
        # a value the parameter refuses, at the second point, named with its wind
        ({"wind_speed": [4.0, 6.0], "theta_ref": [1.0, 1.7]}, "wind_speed[1] = 6 m/s"),
        # a rule between two settings: the line range inverted at the first point
        (
            {"wind_speed": [4.0, 6.0], "min_length": [120.0, 50.0], "max_length": [100.0, 150.0]},
            "wind_speed[0] = 4 m/s: control.supervisor.min_length",
        ),
    ],
)
def test_bad_schedules_are_refused_naming_the_field(body, words):
    with pytest.raises(ConfigError, match=_re(words)):
        sch.load_schedule({"schedule": body})


def test_bad_files_are_refused_naming_the_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read the schedule"):
        sch.load_schedule(tmp_path / "none.yaml")
    p = tmp_path / "s.yaml"
    p.write_text("schedule: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        sch.load_schedule(p)
    p.write_text("wind_speed: [4.0]\ntheta_ref: [1.0]\n")
    with pytest.raises(ConfigError, match=f"{_re(str(p))}: expected one top-level key"):
        sch.load_schedule(p)
    p.write_text("schedule:\n  wind_speed: [4.0]\n  theta_ref: [2.0]\n")
    with pytest.raises(ConfigError, match=f"{_re(str(p))}: schedule at wind_speed"):
        sch.load_schedule(p)


def test_a_schedule_is_checked_against_the_base_it_flies_with():
    """min_length 95 is fine with the default max_length (150) but not with 90."""
    body = {"schedule": {"wind_speed": [5.0], "min_length": [95.0]}}
    sch.load_schedule(body)
    base = replace_path(
        replace_path(SystemParams(), "control.supervisor.min_length", 40.0),
        "control.supervisor.max_length",
        90.0,
    )
    with pytest.raises(ConfigError, match="min_length"):
        sch.load_schedule(body, base)


def test_write_and_read_back(tmp_path):
    s = _sched(reel_out_factor=[1.5, 2.25, 2.0], eight_width=[0.2, 0.25, 0.3])
    sch.write_schedule(s, tmp_path / "s.yaml", "made by a test\nsecond line")
    text = (tmp_path / "s.yaml").read_text()
    assert text.startswith("# made by a test\n# second line\nschedule:\n")
    assert sch.load_schedule(tmp_path / "s.yaml") == s


def test_apply_keeps_the_world_hidden_and_checks_the_whole():
    gv = ground_view(SystemParams())
    p = sch.apply(
        gv, {"control.supervisor.min_length": 100.0, "control.supervisor.max_length": 160.0}
    )
    assert is_ground_view(p)  # set one after the other, 100 > the default max 150 would fail
    assert (p.control.supervisor.min_length, p.control.supervisor.max_length) == (100.0, 160.0)
    assert p.wing == gv.wing and p.control.theta_ref == gv.control.theta_ref
    with pytest.raises(ConfigError, match="control.theta_ref"):
        sch.apply(gv, {"control.theta_ref": 2.0})
    with pytest.raises(ConfigError, match="control"):
        sch.apply(gv, {"wind.speed": 7.0})
    full = sch.apply(SystemParams(), {"control.theta_ref": 1.1})
    assert not is_ground_view(full) and full.control.theta_ref == 1.1


def test_the_settings_paths_are_the_optimizations_variables():
    from kite_gu.optimize import variables

    assert [(v.name, v.path) for v in variables.VARIABLES] == list(sch.SETTINGS)


def test_the_reeling_applies_the_factor_it_is_given():
    """In traction the torque is the factor times the law (eqn:T_mot_opt): a given factor
    replaces the parameter, NaN keeps it."""
    p = replace_path(SystemParams(), "control.reeling.traction_torque_factor", 1.0)
    torques = {}
    for factor in (math.nan, 1.0, 2.0):
        r = Reeling(ground_view(p))
        out = r.update(0.0, ctl.TRACTION, 2.0, 500.0, 1.0, math.nan, factor)
        torques[factor if factor == factor else "nan"] = out.torque
    assert torques["nan"] == torques[1.0]
    lim = p.control.reeling
    assert lim.torque_min < torques[1.0] < torques[2.0] < lim.torque_max  # not at a bound
    assert torques[2.0] == pytest.approx(2.0 * torques[1.0])


def _base(**sets) -> SystemParams:
    p = SystemParams()
    for k, v in {
        "control.supervisor.cycles": 2,
        "control.supervisor.max_length": 110.0,
        **sets,
    }.items():
        p = replace_path(p, k, v)
    return p


def test_a_flight_picks_its_settings_on_the_estimated_wind_at_each_traction_start():
    """W0 = 5 m/s; the anemometer reads 1 m/s high, so the estimated W0 is about 6 m/s and
    the settings are the schedule's at 6 (max_length 125 m, theta_ref 1.15, factor 1.6),
    not at 5 (the simulated wind). They are picked at each traction start: twice in two
    cycles, and held: the line turns at 125 m both times, the retraction flies theta_ref 1.15,
    the reeling brakes with the factor."""
    sched = sch.load_schedule(
        {
            "schedule": {
                "wind_speed": [4.0, 8.0],
                "max_length": [115.0, 135.0],
                "theta_ref": [1.05, 1.25],
                "reel_out_factor": [1.2, 2.0],
            }
        }
    )
    p = _base(**{"sensors.anemometer.speed_bias": 1.0})
    res = runner.run(p, duration=400.0, seed=1, schedule=sched)
    log = res.info["schedule_log"]
    assert len(log) == 2, log
    assert log[0][0] < 1.0  # the first traction: at the first estimate with a wind
    for _, w in log:
        assert 5.7 < w < 6.3, log  # the biased anemometer's estimate, not the true 5 m/s
    done = [c for c in res.cycles if c.complete]
    assert len(done) == 2, res.ended
    s = res.series
    tr = s["phase"] == ctl.PHASES.index(ctl.TRANSITION)
    starts = np.flatnonzero(np.diff(tr.astype(int)) == 1) + 1
    want_max = sched.at(log[0][1])["control.supervisor.max_length"]
    for i in starts:  # the traction ends when the line reaches the scheduled max_length
        assert abs(s["r"][i] - want_max) < 2.0, (s["r"][i], want_max)  # the true line
    # each cycle's retraction flies the theta_ref picked at its traction start
    re = (s["phase"] == ctl.PHASES.index(ctl.RETRACTION)).astype(int)
    begins = np.flatnonzero(np.diff(re) == 1) + 1
    ends = np.flatnonzero(np.diff(re) == -1) + 1
    assert len(begins) == len(ends) == 2
    for (_, w), i, j in zip(log, begins, ends, strict=True):
        assert np.all(s["theta_ref"][i:j] == sched.at(w)["control.theta_ref"])
    assert s["theta_ref"][begins[0]] != s["theta_ref"][begins[1]]  # two winds, two settings


def test_without_a_schedule_nothing_changes():
    """No schedule: the output's reel_out_factor stays NaN (the reeling's own parameter) and
    no settings are logged."""
    p = _base()
    res = runner.run(p, duration=30.0, seed=1)
    assert "schedule_log" not in res.info
    sup = ctl.Supervisor(ground_view(p))
    assert math.isnan(sup._reel_out_factor) and sup.schedule_log == []


def _re(text: str) -> str:
    import re

    return re.escape(text)
