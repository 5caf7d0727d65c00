"""The power-cycle optimization (kite_gu.optimize): the variables and their bounds, the
objective on hand-checked cases, a tiny search on a local cluster of two workers that improves
on its start, the journal's resume, and the command line's refusals."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mainrun import run_main

from kite_gu import scenario
from kite_gu.core.errors import ConfigError
from kite_gu.core.metrics import CycleMetrics
from kite_gu.core.params import SystemParams
from kite_gu.optimize import objective as obj
from kite_gu.optimize import search
from kite_gu.optimize import variables as var


def _cycle(k: int, start: float, end: float, net: float, complete: bool = True) -> CycleMetrics:
    """A cycle with what the objective reads (the rest NaN)."""
    names = [f.name for f in dataclasses.fields(CycleMetrics)]
    values = dict.fromkeys(names, math.nan)
    values.update(cycle=k, start=start, end=end, complete=complete, net_energy=net)
    return CycleMetrics(**values)


# ------------------------------------------------------------------------------- variables
def test_the_bounds_lie_in_the_parameters_ranges_and_hold_the_defaults():
    var.check_bounds()
    x = var.values(SystemParams())
    u = var.encode(x)
    assert np.all((u >= 0.0) & (u <= 1.0)), dict(
        zip([v.name for v in var.VARIABLES], u, strict=True)
    )
    assert np.allclose(var.decode(u), x)
    assert var.apply(SystemParams(), x) == SystemParams()  # the defaults put back are the same
    assert all(v.path.startswith("control.") for v in var.VARIABLES)  # the ground unit's only


def test_a_setting_outside_its_bounds_is_refused_naming_the_variable():
    x = var.values(SystemParams())
    x[0] = 9.0
    with pytest.raises(ConfigError, match="reel_out_factor = 9.0 outside its bounds"):
        var.apply(SystemParams(), x)
    with pytest.raises(ConfigError, match="expected 8 settings"):
        var.apply(SystemParams(), x[:3])


def test_the_line_range_coupling():
    x = var.values(SystemParams())
    by = {v.name: i for i, v in enumerate(var.VARIABLES)}
    assert var.coupling(x) == {"line_range": 0.0}  # 50 -> 150 m
    x[by["min_length"]], x[by["max_length"]] = 80.0, 95.0  # 15 m of 30
    assert var.coupling(x) == {"line_range": pytest.approx(0.5)}


def test_the_reel_out_factor_scales_the_traction_torque():
    from kite_gu.core.params import replace_path
    from kite_gu.core.reeling import Reeling

    base = SystemParams()
    twice = replace_path(base, "control.reeling.traction_torque_factor", 2.0)
    # 1.5 m/s of reel-out: the law's torque (above torque_min, below torque_max) doubles
    a = Reeling(base).update(0.0, "traction", 1.5, 500.0).torque
    b = Reeling(twice).update(0.0, "traction", 1.5, 500.0).torque
    assert base.control.reeling.torque_min < a < base.control.reeling.torque_max / 2
    assert b == pytest.approx(2.0 * a, rel=1e-12)


# ------------------------------------------------------------------------------- objective
def test_the_power_is_the_complete_cycles_net_energy_over_their_time():
    cycles = [
        _cycle(1, 0.0, 100.0, 30e3),
        _cycle(2, 100.0, 220.0, 30e3),
        _cycle(3, 220, 240, 9e9, False),
    ]
    assert obj.cycle_energy(cycles) == (60e3, 220.0, 2)
    rows = [
        {"energy": 60e3, "duration": 220.0, "violations": {"complete": 0.0}},
        {"energy": 20e3, "duration": 180.0, "violations": {"complete": 0.0}},
    ]
    e = obj.combine((1.0,), rows)
    assert e.power == pytest.approx(80e3 / 400.0)  # pooled: 200 W, not the mean of the rates
    assert e.feasible and e.score == pytest.approx(-200.0)
    rows[1]["violations"] = {"complete": 0.5, "slack": 0.25}
    bad = obj.combine((1.0,), rows)
    assert not bad.feasible and bad.score == pytest.approx(obj.PENALTY * 1.75)
    assert bad.why() == "complete 0.5, slack 0.25"
    assert bad.score > -1e4  # worse than any feasible power


def test_the_constraints_of_a_hand_made_run():
    p = SystemParams()
    n = 1000  # 10 s at 100 Hz
    t = np.arange(n) * 0.01
    series = {
        "t": t,
        "theta": np.full(n, 0.5),
        "motor_torque": np.full(n, 100.0),
        "power": np.full(n, 2000.0),
        "force": np.full(n, 500.0),
    }
    cycles = [_cycle(1, 0.0, 10.0, 1e3)]
    v = obj.violations(series, cycles, 1, p)
    assert v == {
        "complete": 0.0,
        "min_elevation": 0.0,
        "torque": 0.0,
        "power": 0.0,
        "slack": 0.0,
    }
    series["theta"][500] = 0.2  # 0.05 rad under the envelope's 0.25
    series["motor_torque"][600] = 1.5 * p.main_drum.torque_max
    series["power"][700] = -1.2 * p.main_drum.power_max  # the limit holds both ways
    series["force"][100:350] = 0.0  # 2.5 s slack, 1 s allowed per cycle
    v = obj.violations(series, cycles, 2, p)  # two wanted, one flown
    assert v["complete"] == pytest.approx(0.5)
    assert v["min_elevation"] == pytest.approx(0.05 / 0.25)
    assert v["torque"] == pytest.approx(0.5)
    assert v["power"] == pytest.approx(0.2)
    assert v["slack"] == pytest.approx((2.5 - 2.0) / 2.0)  # two cycles wanted: 2 s allowed


def test_a_drum_held_at_its_limit_keeps_the_limit():
    """A power-capped reel-out peaks at the limit to a rounding error (2.2e-16 over it, seen at
    W0 = 8, 9 and 10 m/s): that keeps the constraint; 1e-6 over does not. Rows of a journal written
    before the tolerance are pooled with it."""
    p = SystemParams()
    pmax = p.main_drum.power_max
    series = {
        "t": np.arange(10) * 0.01,
        "theta": np.full(10, 0.5),
        "motor_torque": np.full(10, 100.0),
        "power": np.full(10, pmax),
        "force": np.full(10, 500.0),
    }
    series["power"][3] = pmax * (1.0 + 2.220446049250313e-16)
    series["motor_torque"][4] = np.nextafter(p.main_drum.torque_max, np.inf)
    v = obj.violations(series, [_cycle(1, 0.0, 10.0, 1e3)], 1, p)
    assert v["power"] == 0.0 and v["torque"] == 0.0
    series["power"][3] = pmax * (1.0 + 1e-6)
    assert obj.violations(series, [_cycle(1, 0.0, 10.0, 1e3)], 1, p)["power"] > 0.0
    row = {"energy": 1e4, "duration": 50.0, "violations": {"power": 6.66e-16, "torque": 0.0}}
    old = obj.combine((1.0,), [row])
    assert old.feasible and old.violations["power"] == 0.0
    row["violations"]["power"] = 0.01
    assert not obj.combine((1.0,), [row]).feasible


# ------------------------------------------------------------------------------ the search
#: a cheap search: two variables, one short cycle (50 -> 80 m), no turbulence, a poor start
TINY_VARS = (var.VARIABLES[0], var.VARIABLES[1])  # reel_out_factor, target_elevation


def _tiny(generations: int) -> search.Setup:
    base = scenario.build(
        None, ("control.supervisor.max_length=80",), wind_speed=5.0, cycles=1
    ).params
    return search.Setup(base, (1,), generations, 4, sigma0=0.3, x0=(0.4, 0.5), variables=TINY_VARS)


@pytest.fixture(scope="module")
def on_cluster(tmp_path_factory):
    """Two generations on a local Dask cluster of two workers."""
    path = tmp_path_factory.mktemp("opt") / "journal.jsonl"
    return path, search.optimize(_tiny(2), path, jobs=2)


def test_a_tiny_search_on_two_workers_improves_on_its_start(on_cluster):
    _, res = on_cluster
    assert res.start.feasible, res.start.why()
    assert res.best.feasible
    assert res.best.power > res.start.power + 1.0, (res.start.power, res.best.power)
    assert res.flown == 1 + 2 * 4 and res.reused == 0
    assert res.best.x != res.start.x


def test_a_search_resumed_from_its_journal_ends_where_an_uninterrupted_one_does(
    on_cluster, tmp_path
):
    path, whole = on_cluster
    journal = tmp_path / "journal.jsonl"
    first = search.optimize(_tiny(1), journal, jobs=1)  # in this process: the same numbers
    assert first.flown == 5
    again = search.optimize(_tiny(2), journal, jobs=1)
    assert again.reused == 5 and again.flown == 4  # only generation 2 flown
    assert again.best.x == whole.best.x and again.best.power == whole.best.power
    rows = [json.loads(line) for line in journal.read_text().splitlines()[1:]]
    assert len(rows) == 9 and {r["generation"] for r in rows} == {0, 1, 2}
    # a journal cut in the middle of its last line: that seed is flown again
    text = journal.read_text()
    journal.write_text(text[: text.rstrip("\n").rfind("\n") + 20])
    cut = search.optimize(_tiny(2), journal, jobs=1)
    assert cut.flown == 1 and cut.best.x == whole.best.x


def test_the_start_and_the_best_flown_on_seeds_the_search_did_not_use(on_cluster):
    _, res = on_cluster
    setup = _tiny(2)
    start, best = search.held_out(setup, [res.start.x, res.best.x], (2,), jobs=1)
    assert [r["seed"] for r in start.rows] == [2] and best.x == res.best.x
    assert best.feasible and best.power > start.power  # no turbulence: seed 2 is noise only
    with pytest.raises(ConfigError, match=r"held-out seeds \[1\] were used"):
        search.held_out(setup, [res.best.x], (1, 2), jobs=1)


def test_a_journal_of_another_search_is_refused(on_cluster):
    path, _ = on_cluster
    other = _tiny(2)
    other = search.Setup(other.base, (1, 2), 2, 4, sigma0=0.3, x0=(0.4, 0.5), variables=TINY_VARS)
    with pytest.raises(ConfigError, match=r"journal of another search \(seeds differ\)"):
        search.optimize(other, path, jobs=1)


# ---------------------------------------------------------------------------- command line
def _refused(*args: str) -> subprocess.CompletedProcess:
    """``kite_gu.apps.optimize.main(args)`` in this process (a refusal is the parser's or
    main's, before any flight; the module's ``python -m`` entry is run by the schedule test
    below)."""
    from kite_gu.apps import optimize

    return run_main(optimize.main, args)


@pytest.mark.parametrize(
    ("args", "why"),
    [
        ((), "--wind-speed"),
        (("--wind-speed", "x"), "expected a number"),
        (("--wind-speed", "5", "--seeds", "0"), "expected an integer >= 1"),
        (("--wind-speed", "5", "--turbulence", "-1"), "--turbulence: expected >= 0"),
        (("--wind-speed", "5", "--set", "control.theta_ref=3"), "control.theta_ref"),
        (("--wind-speed", "5", "--sigma0", "2"), "sigma0 must be in"),
        (("--schedule", "5,4"), "expected increasing wind speeds"),
        (("--schedule", "4,x"), "expected wind speeds W,W"),
        (("--schedule", "0,4"), "expected increasing wind speeds > 0"),
        (("--wind-speed", "5", "--schedule", "4,6"), "not allowed with argument"),
    ],
)
def test_bad_options_are_refused_with_exit_2(args, why):
    p = _refused(*args)
    assert p.returncode == 2 and why in p.stderr, p.stderr


@pytest.mark.parametrize(
    ("args", "why"),
    [
        (("--wind-speed", "5"), "holds no journal.jsonl"),
        (("--schedule", "4,6"), "holds no schedule.json or w*/journal.jsonl"),
    ],
)
def test_an_out_directory_holding_something_else_is_refused(tmp_path: Path, args, why):
    (tmp_path / "bag").mkdir()
    p = _refused(*args, "--out", str(tmp_path))
    assert p.returncode == 2 and why in p.stderr, p.stderr


def test_a_schedule_of_two_winds_from_the_command_line(tmp_path: Path):
    """--schedule 4,6 (one generation of two, one seed, one short cycle): a search per wind in
    DIR/w4 and DIR/w6, and DIR/schedule.yaml holding each wind's best, which the schedule
    loader takes and which gives those settings back at its points."""
    from kite_gu.core import schedule as sch

    out = tmp_path / "opt"
    args = ["--schedule", "4,6", "--generations", "1", "--popsize", "2", "--seeds", "1"]
    args += ["--cycles", "1", "--held-out", "0", "--jobs", "1", "--turbulence", "0"]
    args += ["--set", "control.supervisor.max_length=80", "--out", str(out)]
    p = subprocess.run(
        [sys.executable, "-m", "kite_gu.apps.optimize", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr[-3000:]
    summary = json.loads((out / "schedule.json").read_text())
    assert summary["wind_speeds"] == [4.0, 6.0] and summary["without_feasible_settings"] == []
    sched = sch.load_schedule(out / "schedule.yaml")
    assert sched.wind_speed == (4.0, 6.0)
    for k, w in enumerate((4, 6)):
        best = json.loads((out / f"w{w}" / "best.json").read_text())["best"]
        assert best["feasible"] and sched.point(k) == pytest.approx(best["settings"])
    assert [name for name, _ in sched.settings] == [name for name, _ in sch.SETTINGS]
    # cut before its end (the winds' journals, no schedule yet), started again: every flight
    # comes from the journals and the same schedule is written
    (out / "schedule.json").unlink()
    (out / "schedule.yaml").unlink()
    again = subprocess.run(
        [sys.executable, "-m", "kite_gu.apps.optimize", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert again.returncode == 0 and again.stderr.count("0 flights, 3 from the journal") == 2, (
        again.stderr[-3000:]
    )
    assert sch.load_schedule(out / "schedule.yaml") == sched
