"""The reel-in table (kite_gu.core.reel_limit): solver, interpolation, cache, and the measured-load
laws of Proposition 1 against the model at its static border positions."""

from __future__ import annotations

import json
import math

import pytest

from kite_gu.core import equilibrium as eqm
from kite_gu.core import laws
from kite_gu.core import reel_limit as rl
from kite_gu.core.control import NominalMasses
from kite_gu.core.ground_view import design_plant
from kite_gu.core.params import SystemParams, replace_path

PARAMS = SystemParams()


def test_speed_at_walks_the_curve_to_the_first_crossing():
    f = rl.FRACTIONS  # 0, 0.25, 0.5, 0.75, 0.9, 1
    assert rl._speed_at(2.0, (0.5, 1.0, 1.4, 1.8, 2.0, 2.2), 1.6) == pytest.approx(
        2.0 * (0.5 + 0.25 * 0.5)
    )
    # no static position at the slow speeds: they do not limit
    nan = math.nan
    assert rl._speed_at(2.0, (nan, nan, 1.4, 1.8, 2.0, 2.2), 1.6) == pytest.approx(1.25)
    # a branch that comes back below the limit after a crossing: the first crossing counts
    assert rl._speed_at(2.0, (0.5, 1.7, 1.4, 1.8, 2.0, 2.2), 1.6) == pytest.approx(
        2.0 * f[1] * (1.6 - 0.5) / (1.7 - 0.5)
    )
    assert rl._speed_at(0.0, (nan,) * 6, 1.6) == 0.0


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    import os

    old = os.environ.get("KITE_CACHE_DIR")
    os.environ["KITE_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
    rl._MEMO.clear()
    try:
        yield rl.reel_in_table(PARAMS), os.environ["KITE_CACHE_DIR"]
    finally:
        rl._MEMO.clear()
        if old is None:
            os.environ.pop("KITE_CACHE_DIR")
        else:
            os.environ["KITE_CACHE_DIR"] = old


@pytest.mark.slow
def test_table_agrees_with_the_solver_and_is_cached_on_disk(table):
    tb, cache = table
    for w in (4.0, 6.0, 10.0):
        i = tb.wind_speeds.index(w)
        for j, r in enumerate(tb.lengths):
            plant = design_plant(PARAMS, w)
            assert tb.max_speed[i][j] == eqm.max_reel_in_speed(plant, 1.0, r, w, upper=1.2 * w + 1)
    # faster wind, more reel-in: monotone over the grid at every length
    for j in range(len(tb.lengths)):
        col = [row[j] for row in tb.max_speed]
        assert all(b >= a for a, b in zip(col, col[1:], strict=False)), col
    # the static azimuth at the full speed is upwind of the border (reeling in pushes it there)
    assert tb.static_azimuth(6.0, 150.0, tb.max_reel_in(6.0, 150.0)) > 0.5 * math.pi
    files = list(__import__("pathlib").Path(cache).glob("reel_in_table_*.json"))
    assert len(files) == 1
    data = json.loads(files[0].read_text())
    assert data["inputs"]["theta"] == PARAMS.control.theta_ref
    # a second process reads the file: the same table without solving
    rl._MEMO.clear()
    again = rl.reel_in_table(PARAMS)
    assert again.max_speed == tb.max_speed
    # a different wing is a different table
    other = __import__("dataclasses").replace(
        PARAMS, wing=__import__("dataclasses").replace(PARAMS.wing, mass=3.0)
    )
    assert rl._inputs(other, 1.0, rl.table_lengths(other)) != data["inputs"]


@pytest.mark.slow
@pytest.mark.parametrize("wind", [5.0, 8.0, 12.0])
@pytest.mark.parametrize("r", [50.0, 150.0])
def test_measured_load_laws_follow_the_model_near_the_border(wind, r):
    """Model versus law: at the static positions the reel-in schedule flies (at most 0.8 of the
    maximum speed, at most 1.9 rad from the wind), the plant gain from the measured line force
    is the model's -d theta_ddot / d delta within 15 % and the load feed-forward the
    equilibrium steering within 10 %."""
    plant = design_plant(PARAMS, wind)
    vmax = eqm.max_reel_in_speed(plant, 1.0, r, wind, upper=1.2 * wind + 1)
    v = 0.8 * vmax
    eq = eqm.steering_for_elevation(plant, 1.0, r, -v, wind)
    while eq.phi > 1.9:
        v -= 0.05 * vmax
        eq = eqm.steering_for_elevation(plant, 1.0, r, -v, wind)
    assert eq.phi > 1.2  # near or past the border
    pb = eqm._Problem(plant, r, eq.r_dot, wind)
    h = 1e-3
    c_model = -(
        pb.accel(eq.theta, eq.phi, eq.delta + h)[0] - pb.accel(eq.theta, eq.phi, eq.delta - h)[0]
    ) / (2 * h)
    m = NominalMasses(plant)
    c_hat = laws.measured_elevation_gain(
        eq.line_force, eq.theta, r, m.inertia(r), m.gravity(r), m.span, m.g
    )
    ff = laws.load_feedforward(eq.line_force, eq.theta, m.gravity(r), m.span, m.g)
    assert c_hat / c_model == pytest.approx(1.0, abs=0.15), (c_hat, c_model)
    assert ff / eq.delta == pytest.approx(1.0, abs=0.10), (ff, eq.delta)


def test_a_length_written_as_an_integer_is_the_same_table():
    as_int = replace_path(PARAMS, "control.supervisor.max_length", 80)
    as_float = replace_path(PARAMS, "control.supervisor.max_length", 80.0)
    assert as_int.control.supervisor.max_length == 80 and isinstance(
        as_int.control.supervisor.max_length, int
    )
    keys = [
        json.dumps(rl._inputs(p, 1, rl.table_lengths(p)), sort_keys=True)
        for p in (as_int, as_float)
    ]
    assert keys[0] == keys[1]
