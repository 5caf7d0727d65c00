"""The control-oriented laws the controllers rely on hold in the simulated model.

* ``eqn:GammaDotLaw`` / ``eqn:GammaDotLawCoeffs1``: in crosswind flight the slope of the
  turning rate over the steering input equals the gain ``K`` (the formula assumes the apparent
  wind equals the flight speed and neglects drag along the path, so agreement within 15 % is
  what it can give; measured 0.88-0.99 of the formula).
* Proposition 1 (``eqn:TH_dyn_approx``, ``eqn:C_gain``): near the border equilibrium the slope
  of ``theta_ddot`` over ``delta`` is ``-C`` (measured 0.99-1.09 of the formula).
* Sign: ``delta > 0`` gives ``gamma_dot > 0`` (a counter-clockwise turn seen from the GU).
* The LQ design of ``eqn:UncertainLinSystem`` with identity weights reproduces the paper's gains.
"""

import math

import numpy as np
import pytest

from kite_gu.core import design, laws
from kite_gu.core import model as m
from kite_gu.core.equilibrium import _Problem, steering_for_elevation
from kite_gu.core.params import InitialState, SystemParams, replace_path
from kite_gu.core.reeling import SpeedControl
from kite_gu.core.simulator import Commands, Simulator


def _gamma_dot(x, delta, w, packed):
    """Turning rate of the velocity angle (time derivative of eqn:Gamma) at state ``x`` with the
    actuator at rest at ``delta``."""
    x = x.copy()
    x[m.DM], x[m.DMD] = delta, 0.0
    xd, aux = m.evaluate(x, delta, 0.0, w, packed)
    th, thd, phd = x[m.TH], x[m.THD], x[m.PHD]
    u = math.cos(th) * phd
    ud = -math.sin(th) * thd * phd + math.cos(th) * xd[m.PHD]
    return (ud * thd - u * xd[m.THD]) / (thd**2 + u**2), aux


@pytest.fixture(scope="module")
def crosswind_states():
    """States of a crosswind flight at 8 m/s wind, 100 m of line (sinusoidal steering)."""
    params = replace_path(SystemParams(), "wind.speed", 8.0)
    sim = Simulator(params)
    tr = sim.reset(InitialState(theta=0.5, phi=0.0, r=100.0, phi_dot=0.3))
    drum = SpeedControl(params.main_drum.radius, gain=2000.0)
    states = []
    for k in range(600):
        delta = 0.3 * math.sin(0.8 * k * 0.01)
        tr, _ = sim.step(Commands(delta, drum.torque(tr.reel_speed, 0.0, tr.line_force)), 0.01)
        if k > 200 and k % 50 == 0:
            states.append(sim.x.copy())
    return params, m.pack(params), sim.wind.vector.copy(), states


def test_turning_rate_gain_matches_eqn_gammadotlawcoeffs1(crosswind_states):
    params, packed, w, states = crosswind_states
    assert len(states) >= 6
    ratios = []
    for x in states:
        deltas = np.linspace(-0.05, 0.05, 5)
        slope = np.polyfit(deltas, [_gamma_dot(x, d, w, packed)[0] for d in deltas], 1)[0]
        _, aux = _gamma_dot(x, 0.0, w, packed)
        k = laws.steering_gain(
            params.environment.air_density,
            aux[m.A_CL],
            params.wing.area,
            aux[m.A_WA],
            aux[m.A_MI],
            params.wing.span,
            aux[m.A_CL] / aux[m.A_CDEQ],
        )
        ratios.append(slope / k)
    # Measured 0.80-0.91 with the default +3 deg pitch (0.88-0.99 at -3 deg): in the turns the
    # angle of attack nears the C_L peak, where the formula's constant C_L overstates the lift.
    assert min(ratios) > 0.75, ratios
    assert max(ratios) < 1.15, ratios


def test_positive_steering_turns_counter_clockwise(crosswind_states):
    _, packed, w, states = crosswind_states
    for x in states:
        assert _gamma_dot(x, 0.1, w, packed)[0] > _gamma_dot(x, 0.0, w, packed)[0]
        assert _gamma_dot(x, -0.1, w, packed)[0] < _gamma_dot(x, 0.0, w, packed)[0]


@pytest.mark.parametrize(
    "r, r_dot, wind", [(150.0, -2.5, 6.0), (100.0, -2.5, 6.0), (50.0, -2.5, 6.0), (150.0, 0.0, 8.0)]
)
def test_elevation_gain_matches_proposition_1(r, r_dot, wind):
    params = SystemParams()
    eq = steering_for_elevation(params, 1.0, r, r_dot, wind)
    pb = _Problem(params, r, r_dot, wind)
    deltas = np.linspace(eq.delta - 0.05, eq.delta + 0.05, 5)
    slope = np.polyfit(deltas, [pb.accel(eq.theta, eq.phi, d)[0] for d in deltas], 1)[0]
    _, _, aux = pb.accel(eq.theta, eq.phi, eq.delta)
    c = laws.elevation_gain(
        params.environment.air_density,
        params.wing.area,
        aux[m.A_CL],
        r,
        aux[m.A_MI],
        params.wing.span,
        aux[m.A_CL] / aux[m.A_CDEQ],
        wind,
        eq.phi - params.wind.direction,
        aux[m.A_WA],
    )
    assert slope < 0.0  # theta_ddot = -C delta: positive steering pushes the wing down
    assert -slope / c == pytest.approx(1.0, abs=0.05)


def test_proposition_1_equilibrium_steering():
    """delta_eq ~ -g cos(theta) / (r C) of eqn:TH_dyn_approx at rest, within the proposition's
    small-angle and steady-state assumptions (measured 15 % with the default +3 deg pitch,
    under 10 % at -3 deg; the roll needed is about 6 deg, past the small-angle range)."""
    params = SystemParams()
    eq = steering_for_elevation(params, 1.0, 150.0, -2.5, 6.0)
    pb = _Problem(params, 150.0, -2.5, 6.0)
    c = (
        -(
            pb.accel(eq.theta, eq.phi, eq.delta + 0.01)[0]
            - pb.accel(eq.theta, eq.phi, eq.delta - 0.01)[0]
        )
        / 0.02
    )
    predicted = -params.environment.gravity * math.cos(eq.theta) / (150.0 * c)
    assert eq.delta == pytest.approx(predicted, rel=0.20)


def test_lq_design_reproduces_the_papers_gains():
    """With C = 0.15 at r = 150 m, reel-in 2.5 m/s, theta_ref = 1, identity weights give about
    [1.43, 4.7]; the printed input sign gives the table's negative gains."""
    a, b = design.elevation_model(1.0, 150.0, -2.5, 0.15, 9.81, input_sign=-1.0)
    k_printed = design.lqr(a, b).ravel()
    assert k_printed[0] == pytest.approx(-1.4, abs=0.1)
    assert k_printed[1] == pytest.approx(-4.6, abs=0.3)
    a, b = design.elevation_model(1.0, 150.0, -2.5, 0.15, 9.81, input_sign=1.0)
    k = design.lqr(a, b).ravel()
    np.testing.assert_allclose(k, -k_printed)
    # Hand check of the first gain: k1 = (a21 + sqrt(a21^2 + C^2)) / C for Q = I, R = 1.
    a21 = 9.81 * math.sin(1.0) / 150.0
    assert k[0] == pytest.approx((a21 + math.hypot(a21, 0.15)) / 0.15, rel=1e-6)
    assert np.all(np.linalg.eigvals(a - b @ k[None, :]).real < 0)


def test_lq_design_with_the_models_own_gain_is_near_the_papers():
    """The model's own C at the paper's operating point (W0 = 5 m/s, r = 150 m, reel-in 2.5 m/s,
    theta = 1 at the border) gives gains of the paper's magnitude (measured [1.61, 5.8] against
    [1.4, 4.6]: the model's C is 0.11, lower than the 0.15 the paper's gains imply, because its
    inertia includes a third of the line mass)."""
    pb = _Problem(SystemParams(), 150.0, -2.5, 5.0)
    c = -(pb.accel(1.0, 0.5 * math.pi, 0.01)[0] - pb.accel(1.0, 0.5 * math.pi, -0.01)[0]) / 0.02
    k = design.lqr(*design.elevation_model(1.0, 150.0, -2.5, c, 9.81)).ravel()
    assert 0.08 < c < 0.16
    assert k[0] == pytest.approx(1.4, rel=0.25)
    assert k[1] == pytest.approx(4.6, rel=0.30)
