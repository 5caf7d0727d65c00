"""The envelope sweep (kite_gu.apps.envelope): the grid and its veer signs, the reason
classifier on a hand-made series, and the --quick set end to end (outputs present and
consistent; not whether cells pass: the controllers are being tuned)."""

from __future__ import annotations

import csv
import json
from collections import Counter

import numpy as np
import pytest

from kite_gu.apps import envelope as env
from kite_gu.core.metrics import cycle_metrics
from kite_gu.core.runner import PHASE_CODE

# ------------------------------------------------------------------------------------ grid


def test_full_grid_and_the_chessboard_veer_signs():
    cells = env.make_cells()
    assert len(cells) == 8 * 2 * 3 * 2 * 2 * 3
    assert len(set(cells)) == len(cells)
    for c in env.CONTROLLERS:
        mine = [x for x in cells if x.controller == c]
        # every side and every direction (and every W0) meets both signs, equally often
        for axis in ("side", "wind_direction", "wind_speed"):
            for v in {getattr(x, axis) for x in mine}:
                n = Counter(x.veer_sign for x in mine if getattr(x, axis) == v)
                assert n[1] == n[-1] > 0, (axis, v, n)
        for s in env.SIDES:
            for d in env.DIRECTIONS:
                n = Counter(x.veer_sign for x in mine if x.side == s and x.wind_direction == d)
                assert n[1] == n[-1] == 24, (s, d, n)
    # both controllers fly the same sign and seed in the same cell
    by = {}
    for x in cells:
        key = (x.wind_speed, x.wind_direction, x.side, x.turbulence, x.reel_in_speed)
        by.setdefault(key, set()).add((x.veer_sign, x.seed))
    assert all(len(v) == 1 for v in by.values())
    assert len({x.seed for x in cells}) == len(by)  # one seed per cell, none shared


def test_veer_is_the_direction_error_at_the_veer_height():
    setup = env.Setup()
    cell = env.make_cells(wind_speeds=(5.0,), directions=(0.5,), sides=("right",))[1]
    sc = env.cell_scenario(cell, setup)
    p = sc.params
    assert p.wind.shear_exponent == env.SHEAR
    assert p.wind.veer * (env.VEER_HEIGHT - p.wind.reference_height) == pytest.approx(
        cell.veer_sign * env.DIRECTION_ERROR
    )
    assert p.wind.direction == p.sim.initial.phi == 0.5
    assert p.wind.speed == 5.0 and p.sim.seed == cell.seed
    assert p.control.retraction.side == "right"
    assert p.control.reeling.retraction_speed == -cell.reel_in_speed
    assert p.control.supervisor.cycles == env.CYCLES


def test_quick_subset():
    cells = env.quick_cells()
    assert len(cells) == 6
    assert {c.controller for c in cells} == set(env.CONTROLLERS)
    assert any(c.wind_speed == 3.0 for c in cells)
    assert any(c.wind_direction != 0.0 for c in cells)
    assert {c.veer_sign for c in cells} == {1, -1}


# ------------------------------------------------------------------------------ classifier
class _Table:
    """A nominal reel-in table stand-in: the same maximum at every wind and length."""

    def __init__(self, vmax: float):
        self.vmax = vmax

    def max_reel_in(self, wind_speed: float, r: float) -> float:
        return self.vmax


LIMITS = env.Limits(
    controller="elevation",
    theta_ref=1.0,
    requested_reel_in=2.5,
    slowest_reel_in=0.5,
    power_max=10_000.0,
    torque_max=400.0,
    max_length=150.0,
    wind_direction=0.0,
)


def _series(relaunch_done: bool):
    """1 s steps. Cycle 1: traction 0-4 s (power at the 10 kW limit, the wing down to 0.1 rad at
    2 s), transition 5-6 s, retraction 7-9 s (theta 0.7-0.9 for theta_ref 1, force 700 N of the
    traction's 1000 N, wing wind 4 m/s). Cycle 2: traction 10-12 s, then a transition sample
    when the relaunch flew to its end."""
    names = ["traction"] * 5 + ["transition"] * 2 + ["retraction"] * 3 + ["traction"] * 3
    theta = [0.5, 0.3, 0.1, 0.4, 0.6, 0.8, 0.9, 0.7, 0.8, 0.9, 0.6, 0.5, 0.55]
    force = [1000.0] * 5 + [800.0] * 2 + [700.0] * 3 + [1000.0] * 3
    power = [9900.0] * 5 + [-500.0] * 2 + [-1000.0] * 3 + [9900.0] * 3
    if relaunch_done:
        names, theta, force, power = (
            names + ["transition"],
            theta + [0.7],
            force + [800.0],
            power + [-500.0],
        )
    n = len(names)
    wind = np.full(n, 6.0)
    wind[7:10] = 4.0
    s = {
        "t": np.arange(float(n)),
        "phase": np.array([PHASE_CODE[x] for x in names], dtype=float),
        "theta": np.array(theta),
        "phi": np.zeros(n),
        "r": np.full(n, 100.0),
        "force": np.array(force),
        "power": np.array(power),
        "motor_torque": np.full(n, 100.0),
        "theta_ref": np.full(n, 1.0),
        "phi_w": np.full(n, 0.3),
        "wind_speed": wind,
        "reel_speed": np.where(np.array(names) == "retraction", -0.5, 1.0),
        "reel_in_speed": np.full(n, 0.5),
    }
    cyc = cycle_metrics(
        s["t"], np.array(names), s["theta"], s["phi"], s["r"], s["force"], s["power"],
        s["theta_ref"], s["phi_w"], reel_in_speed=s["reel_in_speed"], reel_speed=s["reel_speed"],
    )  # fmt: skip
    return s, cyc


def test_reasons_on_a_hand_made_series():
    s, cyc = _series(relaunch_done=True)
    m = env.evaluate(s, cyc, LIMITS, _Table(0.3), "cycles")
    assert m["complete"] and m["pass_complete"]
    assert m["pass_net_energy"] and m["net_energy"] > 0
    assert m["force_ratio"] == pytest.approx(0.7) and not m["pass_force_ratio"]
    assert m["min_elevation_all"] == pytest.approx(0.1) and not m["pass_min_elevation"]
    assert m["relaunch_min_elevation"] == pytest.approx(0.5)
    assert m["tracking_error"] == pytest.approx(0.2) and not m["pass_tracking"]
    assert not m["pass"]
    assert m["wing_wind_retraction"] == pytest.approx(4.0)
    assert m["direction_error_retraction"] == pytest.approx(0.3)
    assert m["max_feasible_reel_in"] == 0.3
    assert m["power_capped_share"] == 1.0
    r = m["reasons"]
    assert set(r) == {"force_ratio", "min_elevation", "tracking"}
    assert r["force_ratio"] == (
        "traction force capped by the drum's 10 kW limit (at it for 100 % of the traction): "
        "mean traction force 1000 N vs retraction 700 N"
    )
    assert r["min_elevation"] == (
        "min elevation 0.10 rad at t = 2.0 s in phase traction (cycle 1; wing wind 6.0 m/s there)"
    )
    assert r["tracking"].startswith(
        "mean |theta - theta_ref| 0.200 rad > 0.06 rad in retraction (worst 0.30 rad at t = 7.0 s"
    )
    assert (
        "no static position at theta_ref = 1.00 rad for the wing's wind of 4.0 m/s even at the "
        "slowest reel-in (max feasible 0.30 m/s < 0.50 m/s" in r["tracking"]
    )
    for k in r:
        assert f"{k}: {r[k]}" in m["reason"]


def test_reasons_when_the_relaunch_crashes_and_reel_in_is_too_fast():
    s, cyc = _series(relaunch_done=False)
    m = env.evaluate(s, cyc, LIMITS, _Table(2.0), "crash")
    assert not m["complete"]
    assert m["reasons"]["complete"] == (
        "the relaunch (cycle 2's traction) did not fly to its end: the run ended (crash) at "
        "t = 12.0 s in phase traction of cycle 2"
    )
    # 2.5 m/s requested, 2.0 m/s feasible: said where the retraction's numbers are judged
    assert (
        "requested reel-in 2.50 m/s above the max feasible 2.00 m/s for the wing's wind of 4.0"
        in (m["reasons"]["tracking"])
    )
    # nothing flown at all
    empty = {k: v[:0] for k, v in s.items()}
    m = env.evaluate(empty, [], LIMITS, _Table(2.0), "crash")
    assert not m["pass"] and set(m["reasons"]) == set(env.TARGETS)


# ----------------------------------------------------------------------------- end to end
@pytest.mark.slow
def test_quick_envelope_writes_consistent_outputs(tmp_path, capsys):
    out = tmp_path / "env"
    assert env.main(["--out", str(out), "--quick", "--jobs", "2"]) == 0
    printed = capsys.readouterr()
    assert "cells in" in printed.out and "[envelope]" in printed.err
    with (out / "envelope.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(env.CSV_COLUMNS)
    assert len(rows) == 6
    doc = json.loads((out / "envelope.json").read_text())
    assert doc["cells"] == 6 and doc["wall_time_s"] > 0 and len(doc["rows"]) == 6
    assert doc["veer"] == pytest.approx(env.DIRECTION_ERROR / (env.VEER_HEIGHT - 5.0))
    md = (out / "envelope.md").read_text()
    for c in env.CONTROLLERS:
        mine = [r for r in rows if r["controller"] == c]
        assert len(mine) == 3
        n = doc["passing"][c]
        assert n["cells"] == 3
        assert n["pass"] == sum(r["pass"] == "true" for r in mine)
        for k in env.TARGETS:
            assert n[k] == sum(r[f"pass_{k}"] == "true" for r in mine), (c, k)
        assert f"| {c} | 3 | {n['pass']} |" in md
    for r, j in zip(rows, doc["rows"], strict=True):
        passes = [r[f"pass_{k}"] == "true" for k in env.TARGETS]
        assert (r["pass"] == "true") == all(passes)
        assert bool(r["reason"]) == (not all(passes))  # a reason exactly where a target fails
        assert r["seed"] == str(j["seed"]) and r["controller"] == j["controller"]
        assert float(r["reel_in_speed_requested"]) == float(r["reel_in_speed"])
        if r["complete"] == "true":
            assert 0.0 < float(r["reel_in_speed_mean"]) <= float(r["reel_in_speed"]) + 0.05
    failing = sum(r["pass"] != "true" for r in rows)
    assert f"## Failing cells ({failing})" in md
    for name in doc["figures"]:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"]({name})" in md
    assert {f"heat_{k}.png" for k, *_ in env.HEAT_MAPS} == set(doc["figures"])


def test_bad_options_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        env.main(["--out", str(tmp_path), "--wind-speeds", "3,x"])
    assert exc.value.code == 2 and "--wind-speeds" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        env.main(["--out", str(tmp_path), "--quick", "--wind-speeds", "3"])
    assert exc.value.code == 2
    assert env.main(["--out", str(tmp_path), "--wind-speeds", "50", "--controllers",
                     "elevation", "--directions", "0", "--sides", "left", "--turbulences", "0",
                     "--reel-in-speeds", "2.5"]) == 2  # fmt: skip
    assert "--wind-speed" in capsys.readouterr().err
