"""Border equilibria of the point-mass model (ssec:Velocity_Angle_Based_Retraction) and the
open-loop flight at them.

Finding, checked here rather than assumed: with the default wing these equilibria exist but
are open-loop UNSTABLE (one real eigenvalue of about +0.3 1/s), unlike the paper's remark; the
paper's own linearization eqn:UncertainLinSystem has the destabilizing term g sin(theta)/r, and
the lift-slope coupling between azimuth and elevation adds to it. The simulation departs at the
rate the linearization predicts, which is what the tests below pin down.
"""

import math

import numpy as np
import pytest

from kite_gu.apps import open_loop
from kite_gu.core.equilibrium import (
    NoEquilibrium,
    _Problem,
    border_equilibrium,
    steering_for_elevation,
)
from kite_gu.core.params import SystemParams, replace_path


@pytest.fixture(scope="module")
def params():
    return SystemParams()


def test_solution_is_an_equilibrium_of_the_model(params):
    eq = steering_for_elevation(params, 1.0, 100.0, -2.5, 6.0)
    thdd, phdd, _ = _Problem(params, 100.0, -2.5, 6.0).accel(eq.theta, eq.phi, eq.delta)
    assert abs(thdd) < 1e-9 and abs(phdd) < 1e-9
    assert eq.delta < 0.0  # holding against gravity at the left border needs delta < 0
    assert eq.phi > 0.5 * math.pi  # reeling in: the wing passes the GU upwind (sec:results)
    assert eq.line_force > 0.0


def test_the_two_solvers_agree(params):
    eq = steering_for_elevation(params, 0.9, 100.0, -2.5, 6.0)
    back = border_equilibrium(params, eq.delta, 100.0, -2.5, 6.0, guess=(0.8, eq.phi))
    assert back.theta == pytest.approx(0.9, abs=1e-7)
    assert back.phi == pytest.approx(eq.phi, abs=1e-7)


def test_right_side_is_the_mirror_image(params):
    left = steering_for_elevation(params, 1.0, 100.0, -2.5, 6.0, side="left")
    right = steering_for_elevation(params, 1.0, 100.0, -2.5, 6.0, side="right")
    assert right.delta == pytest.approx(-left.delta, abs=1e-7)
    assert right.phi == pytest.approx(-left.phi, abs=1e-7)
    assert right.line_force == pytest.approx(left.line_force, rel=1e-6)


def test_wind_direction_rotates_the_equilibrium(params):
    base = steering_for_elevation(params, 1.0, 100.0, -2.5, 6.0)
    turned = steering_for_elevation(
        replace_path(params, "wind.direction", 0.4), 1.0, 100.0, -2.5, 6.0
    )
    assert turned.phi - 0.4 == pytest.approx(base.phi, abs=1e-7)
    assert turned.delta == pytest.approx(base.delta, abs=1e-7)


def test_reeling_in_too_fast_leaves_no_equilibrium(params):
    with pytest.raises(NoEquilibrium, match="no steering holds"):
        steering_for_elevation(params, 1.0, 50.0, -4.0, 4.0)


def test_stronger_steering_lowers_the_equilibrium(params):
    """Prop. 1: theta_ddot = -C delta - g cos(theta)/r, so more negative delta holds higher."""
    hi = steering_for_elevation(params, 1.0, 100.0, -2.5, 6.0)
    lo = steering_for_elevation(params, 0.7, 100.0, -2.5, 6.0)
    assert hi.delta > lo.delta  # theta_eq rises as delta_eq becomes less negative


@pytest.mark.parametrize("theta, r, wind", [(0.8, 100.0, 5.0), (0.6, 50.0, 8.0)])
def test_open_loop_departure_matches_the_linearization(params, theta, r, wind):
    p = replace_path(params, "wind.speed", wind)
    res = open_loop.fly(p, theta, r, duration=60.0)
    unstable = max(ev.real for ev in res.equilibrium.eigenvalues)
    assert not res.equilibrium.stable
    assert res.growth_rate is not None
    assert res.growth_rate == pytest.approx(unstable, rel=0.25)


def test_started_exactly_at_the_equilibrium_the_wing_stays_for_a_while(params):
    """The residual of the solution only seeds the instability: after 5 s the wing is still
    within a milliradian of the predicted position."""
    res = open_loop.fly(params, 0.8, 100.0, perturbation=0.0, duration=5.0)
    assert res.ended is None
    assert res.max_deviation < 1e-3
    assert np.all(np.isfinite(res.deviations))


def test_open_loop_main_prints_a_summary(capsys):
    assert open_loop.main(["--duration", "30"]) == 0
    out = capsys.readouterr().out
    assert "equilibrium (solver)" in out and "eigenvalues" in out and "result:" in out


def test_open_loop_main_refuses_a_bad_parameter_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("wing:\n  area: -3\n")
    assert open_loop.main(["--params", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "wing.area" in err and "-3" in err


@pytest.mark.parametrize("theta", [0.0, -0.2, 1.6, 3.0])
def test_an_elevation_outside_the_quarter_sphere_is_refused(params, theta, capsys):
    with pytest.raises(ValueError, match="theta must be an elevation"):
        steering_for_elevation(params, theta, 100.0)
    assert open_loop.main(["--theta", str(theta)]) == 2
    assert f"got {theta}" in capsys.readouterr().err
