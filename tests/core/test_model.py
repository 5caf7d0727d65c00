"""Point-mass model (eqn:EqnMot), main drum, actuator (eqn:Actuation_dyn) and the simulator."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from kite_gu.core import model as m
from kite_gu.core.errors import SimulationEnded
from kite_gu.core.params import InitialState, SystemParams, replace_path
from kite_gu.core.reeling import SpeedControl
from kite_gu.core.simulator import Commands, Simulator


def make_params(**changes: Any) -> SystemParams:
    """Default parameters with dotted-path changes, e.g. make_params(**{"wind.speed": 0.0})."""
    p = SystemParams()
    for path, value in changes.items():
        p = replace_path(p, path, value)
    return p


# Conservative system: no air (tiny density, no wind), the drum so heavy that the line length
# stays fixed (J / r_d^2 ~ 4e10 kg against a few kg of kite: r moves by ~1e-9 m), no torque.
NO_AIR_FIXED_LINE = {
    "wind.speed": 0.0,
    "environment.air_density": 1e-9,
    "main_drum.inertia": 1e9,
}


def energy_and_lz(th: float, r: float, thd: float, phd: float, m_i: float, m_g: float, g: float):
    kinetic = 0.5 * m_i * (r * r * thd * thd + r * r * math.cos(th) ** 2 * phd * phd)
    return kinetic + m_g * g * r * math.sin(th), m_i * r * r * math.cos(th) ** 2 * phd


def test_fixed_line_without_air_conserves_energy_and_angular_momentum_in_simulator() -> None:
    """Above the GU a line cannot hold the kite up (it is an inverted pendulum that needs a
    push): with no air the kite always falls (theta_ddot < 0) and the line is taut only while
    the centripetal force exceeds the radial weight. So spin it fast enough (phi_dot = 1 rad/s:
    m_i r cos^2(theta) phi_dot^2 ~ 68 N against m_g g sin(theta) ~ 21 N at the start, and both
    the spin and the fall raise the tension) and follow it until it reaches the ground (~2 s).
    Energy and L_z must hold along the whole way; RK4 with h = 2 ms makes errors ~1e-9.
    """
    p = make_params(**NO_AIR_FIXED_LINE)
    sim = Simulator(p)
    tr = sim.reset(InitialState(theta=0.8, phi=0.3, theta_dot=0.2, phi_dot=1.0, r=50.0))
    g = p.environment.gravity
    a = sim.aux
    m_i, m_g = a["inertia_mass"], a["gravity_mass"]
    # The masses: the wing plus 1/3 (inertia) and 1/2 (gravity) of the three lines.
    m_line = 3 * 970.0 * math.pi * 0.003**2 / 4 * 50.0
    assert m_i == pytest.approx(2.45 + m_line / 3, rel=1e-12)
    assert m_g == pytest.approx(2.45 + m_line / 2, rel=1e-12)
    e0, l0 = energy_and_lz(tr.theta, tr.r, tr.theta_dot, tr.phi_dot, m_i, m_g, g)
    n = 0
    with pytest.raises(SimulationEnded, match="ground"):
        for n in range(1, 6001):  # noqa: B007 (n is used after the loop)
            tr, _ = sim.step(Commands(), 0.01)
            assert tr.taut and tr.line_force > 0.0
            assert tr.r == pytest.approx(50.0, abs=1e-6)
            e, lz = energy_and_lz(tr.theta, tr.r, tr.theta_dot, tr.phi_dot, m_i, m_g, g)
            assert e == pytest.approx(e0, rel=1e-6), n
            assert lz == pytest.approx(l0, rel=1e-6), n
    assert n > 150  # it flew a while (the fall takes about 2 s) before it crashed


def test_hanging_spherical_pendulum_conserves_energy_and_lz_for_60_s() -> None:
    """The model's equations below the GU (theta < 0) are an ordinary spherical pendulum, taut
    throughout. The simulator ends a run at theta <= 0, so integrate model.derivs with a plain
    RK4 (h = 0.01 s, omega ~ sqrt(g/r) ~ 0.44 rad/s: global error ~ (omega h)^4 ~ 4e-10 per
    unit time) for 60 s from theta -0.8, phi 0.3, theta_dot 0.2, phi_dot 0.3, r 50. The
    heavy drum lets r creep by ~2e-6 m (3e-8 relative) in 60 s; 1e-5 relative leaves margin
    for both and catches any wrong term in eqn:EqnMot (those give O(1) drifts)."""
    p = make_params(**NO_AIR_FIXED_LINE)
    pk = m.pack(p)
    w = np.zeros(m.N_WIND)
    w[m.W_ZREF], w[m.W_ZMIN] = 5.0, 0.5
    x = np.zeros(m.N_STATE)
    x[m.TH], x[m.PH], x[m.R], x[m.L] = -0.8, 0.3, 50.0, 50.0
    x[m.THD], x[m.PHD] = 0.2, 0.3
    xdot = np.empty(m.N_STATE)
    aux = np.empty(m.N_AUX)

    def f(state: np.ndarray) -> np.ndarray:
        m.derivs(state, 0.0, 0.0, w, *pk, xdot, aux)
        return xdot.copy()

    def invariants(state: np.ndarray) -> tuple[float, float]:
        f(state)
        assert aux[m.A_TAUT] == 1.0 and aux[m.A_FC] > 0.0
        return energy_and_lz(
            state[m.TH], state[m.R], state[m.THD], state[m.PHD], aux[m.A_MI], aux[m.A_MG], 9.81
        )

    e0, l0 = invariants(x)
    h = 0.01
    theta_min = theta_max = x[m.TH]
    for _ in range(6000):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        e, lz = invariants(x)
        assert e == pytest.approx(e0, rel=1e-5)
        assert lz == pytest.approx(l0, rel=1e-5)
        theta_min, theta_max = min(theta_min, x[m.TH]), max(theta_max, x[m.TH])
    assert x[m.R] == pytest.approx(50.0, abs=1e-4)
    assert theta_max - theta_min > 0.2  # it really swung


def test_swinging_kite_on_a_locked_line_conserves_energy_in_simulator_for_60_s() -> None:
    """A swinging (theta_dot and phi_dot != 0) kite on a locked line without air, through the
    Simulator for 60 s at the default step (2 ms RK4 substeps of 10 ms control steps).

    Above the GU a spherical pendulum cannot swing: theta_ddot = -(g/r) cos(theta) -
    sin(theta) cos(theta) phi_dot^2 < 0 for every state with theta in (0, pi/2) (eqn:EqnMot,
    no aerodynamic force), so the kite rises, stops, falls and reaches the ground, and the line
    stays taut only while v^2 > g r sin(theta). Its time aloft scales as sqrt(r/g): at 9.81
    m/s^2 and 1000 m (the longest validated line) no start of a search over 3000 stayed up on a
    taut line for more than 16 s. g = 0.5 m/s^2 (within the validated range) stretches time by
    sqrt(9.81/0.5) = 4.4 (the equations are invariant under g -> g/k^2, t -> k t): this is a
    13.5 s flight at normal gravity. From theta 0.3 the kite rises to about 1.12 rad and is
    back at about 0.53 rad after 60 s, the line taut throughout.

    Air density must be > 0: 1e-9 kg/m^3 and no wind leave an aerodynamic force of ~1e-7 N,
    whose work (-4.5e-3 J, 4e-7 of the energy) is integrated from the reported force (aux
    f_aero_*) along the velocity and accounted for. The drum (J = 1e12 kg m^2, J/r_d^2 ~ 4e13
    kg) locks the line to ~3e-10 m; with J = 1e9 the line creeps by 3e-7 m, and because the
    line-mass shares of eqn:APP_L_Fg follow r, that shows as a 2.5e-10 energy error. Measured:
    |E - E0 - W_aero| / E0 <= 5e-13 over the run (RK4 truncation with omega h ~ 1e-4 is far
    below round-off). The tolerance 1e-10 leaves a factor 200, is 4000 times below the
    unaccounted aerodynamic work and catches any wrong term of the equations of motion (those
    give relative drifts of order 1).

    E = 1/2 m_i |v|^2 + m_g g z + 1/2 (J / r_d^2) l_dot^2: wing plus 1/3 (inertia) and 1/2
    (gravity) of the line mass (docs/model.md), and the drum.
    """
    p = make_params(
        **{
            **NO_AIR_FIXED_LINE,
            "main_drum.inertia": 1e12,
            "environment.gravity": 0.5,
        }
    )
    g = p.environment.gravity
    m_drum = p.main_drum.inertia / p.main_drum.radius**2
    sim = Simulator(p)
    tr = sim.reset(InitialState(theta=0.3, phi=0.3, r=1000.0, theta_dot=0.04, phi_dot=0.015))
    a = sim.aux
    m_i, m_g = a["inertia_mass"], a["gravity_mass"]
    m_line = 3 * 970.0 * math.pi * 0.003**2 / 4 * 1000.0
    assert m_i == pytest.approx(2.45 + m_line / 3, rel=1e-12)
    assert m_g == pytest.approx(2.45 + m_line / 2, rel=1e-12)

    def energy(tr) -> float:
        v2 = sum(c * c for c in tr.velocity)
        return 0.5 * m_i * v2 + m_g * g * tr.position[2] + 0.5 * m_drum * tr.reel_speed**2

    def aero_power(tr, a) -> float:
        v_local = (tr.r * tr.theta_dot, tr.r * math.cos(tr.theta) * tr.phi_dot, -tr.r_dot)
        f_local = (a["f_aero_n"], a["f_aero_e"], a["f_aero_d"])
        return sum(f * v for f, v in zip(f_local, v_local, strict=True))

    dt = 0.01
    assert sim.substeps(dt) == (5, p.sim.step)
    e0, power, work = energy(tr), aero_power(tr, a), 0.0
    thetas, worst = [tr.theta], 0.0
    for _ in range(6000):
        tr, _ = sim.step(Commands(), dt)
        a = sim.aux
        assert tr.taut and tr.line_force > 0.0
        new_power = aero_power(tr, a)
        work += 0.5 * dt * (power + new_power)  # trapezoid
        power = new_power
        worst = max(worst, abs(energy(tr) - e0 - work) / e0)
        thetas.append(tr.theta)
    assert tr.t == pytest.approx(60.0)
    assert worst < 1e-10, worst
    assert tr.r == pytest.approx(1000.0, abs=1e-8)
    # It really swung: up from 0.3 rad, over the top and most of the way down again.
    assert max(thetas) - min(thetas) > 0.2
    assert max(thetas) > thetas[0] + 0.5 and thetas[-1] < max(thetas) - 0.5
    # The air was there, and accounting for it mattered at this tolerance.
    assert work < 0.0 and abs(work) / e0 > 100 * 1e-10


def _run(sim: Simulator, cmd: Commands, steps: int, dt: float = 0.01):
    out = []
    for _ in range(steps):
        tr, _ = sim.step(cmd, dt)
        out.append((tr, sim.aux))
    return out


def test_constant_pull_in_torque_reels_in_and_force_stays_non_negative() -> None:
    p = make_params(**{"wind.speed": 3.0})
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.6, r=50.0))
    run = _run(sim, Commands(0.0, 400.0), 100)
    for tr, a in run:
        assert tr.line_force >= 0.0
        assert a["line_force"] >= 0.0
        assert tr.r <= tr.line_released
    tr = run[-1][0]
    assert tr.reel_speed < -1.0  # reeling in
    assert tr.line_released < 50.0 - 0.5
    assert tr.taut


def test_free_drum_identity_force_equals_drum_inertia_times_acceleration() -> None:
    """Zero torque, strong wind: the kite pulls the line out and the drum accelerates with
    F_c = T_m/r_d + (J/r_d^2) l_ddot (T_m = 0, no friction)."""
    p = make_params(**{"wind.speed": 10.0})
    J, rd = p.main_drum.inertia, p.main_drum.radius
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.6, r=50.0))
    run = _run(sim, Commands(0.0, 0.0), 10)
    speeds = [tr.reel_speed for tr, _ in run]
    assert all(b > a for a, b in zip(speeds, speeds[1:], strict=False))  # accelerating out
    for tr, a in run:
        assert tr.taut
        assert a["motor_torque"] == 0.0
        assert a["l_ddot"] > 0.0 and a["l_ddot"] == a["r_ddot"]
        assert a["line_force"] == pytest.approx(J / rd**2 * a["l_ddot"], rel=1e-12)
    # With a torque the identity holds with the T_m/r_d term.
    sim.reset(InitialState(theta=0.6, r=50.0))
    for tr, a in _run(sim, Commands(0.0, 150.0), 20):
        assert tr.taut
        expected = a["motor_torque"] / rd + J / rd**2 * a["l_ddot"]
        assert a["line_force"] == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_reel_out_torque_overruns_the_kite_and_the_line_goes_slack() -> None:
    p = make_params(**{"wind.speed": 8.0})
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.6, r=50.0))
    slack = 0
    for tr, a in _run(sim, Commands(0.0, -480.0), 100):
        assert tr.r <= tr.line_released  # the kite never goes beyond the released line
        if not tr.taut:
            slack += 1
            assert tr.line_force == 0.0
            assert a["line_force"] == 0.0
    assert slack > 50
    assert tr.line_released - tr.r > 1.0
    assert tr.reel_speed > tr.r_dot


def test_motor_torque_and_power_limits() -> None:
    p = make_params(**{"wind.speed": 8.0})
    tmax, pmax, rd = p.main_drum.torque_max, p.main_drum.power_max, p.main_drum.radius
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.6, r=50.0))
    powers = []
    for tr, _ in _run(sim, Commands(0.0, -1e4), 100):
        omega = abs(tr.reel_speed) / rd
        assert abs(tr.motor_torque) <= tmax
        assert abs(tr.motor_torque * omega) <= pmax * (1 + 1e-12)
        powers.append(abs(tr.motor_torque * omega))
    assert max(powers) == pytest.approx(pmax, rel=1e-9)  # the power limit was active
    # Torque limit at low speed (both signs).
    sim.reset(InitialState(theta=0.6, r=50.0))
    tr, _ = sim.step(Commands(0.0, 1e4), 0.002)
    assert tr.motor_torque == tmax
    sim.reset(InitialState(theta=0.6, r=50.0))
    tr, _ = sim.step(Commands(0.0, -1e4), 0.002)
    assert tr.motor_torque == -tmax
    # The limiter itself.
    pk = m.pack(p)[0]
    assert m.limit_torque(100.0, 0.0, pk) == 100.0
    assert m.limit_torque(-1e5, 1.0, pk) == -tmax
    assert m.limit_torque(300.0, 8.0, pk) == pytest.approx(pmax / (8.0 / rd))  # 200 N m


def test_actuator_small_step_matches_second_order_response() -> None:
    """eqn:Actuation_dyn: delta_m'' = w^2 (ref - delta_m) - 2 zeta w delta_m'. A 0.05 m step
    peaks at about 1.8 m/s, below the 3 m/s rate limit, so the response is the linear one:
    delta(t) = A [1 - exp(-zeta w t) (cos(w_d t) + zeta / sqrt(1 - zeta^2) sin(w_d t))].
    RK4 with h = 1 ms (w h = 0.078) is exact to ~1e-9 m here."""
    p = make_params()
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.5, r=50.0))
    amp, w, z = 0.05, 78.0, 0.7
    wd = w * math.sqrt(1 - z * z)
    for k in range(1, 201):
        tr, _ = sim.step(Commands(amp, 0.0), 0.001)
        t = k * 0.001
        decay = math.exp(-z * w * t)
        expected = amp * (
            1 - decay * (math.cos(wd * t) + z / math.sqrt(1 - z * z) * math.sin(wd * t))
        )
        expected_rate = amp * w / math.sqrt(1 - z * z) * decay * math.sin(wd * t)
        assert tr.delta == pytest.approx(expected, abs=1e-7)
        assert tr.delta_dot == pytest.approx(expected_rate, abs=1e-5)
        assert abs(tr.delta_dot) < p.actuator.delta_rate_max
    assert tr.delta == pytest.approx(amp, abs=1e-6)


def test_actuator_large_step_is_rate_and_position_limited() -> None:
    p = make_params()
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.5, r=50.0))
    rates, deltas = [], []
    for _ in range(500):
        tr, _ = sim.step(Commands(5.0, 0.0), 0.001)
        rates.append(tr.delta_dot)
        deltas.append(tr.delta)
        assert abs(tr.delta_dot) <= p.actuator.delta_rate_max
        assert abs(tr.delta) <= p.actuator.delta_max
    assert max(rates) == pytest.approx(p.actuator.delta_rate_max)  # the rate limit acted
    # At 3 m/s the first 0.2 s cover at most 0.6 m; the reference is clipped to delta_max.
    assert deltas[199] <= 0.2 * p.actuator.delta_rate_max + 1e-9
    assert deltas[-1] == pytest.approx(p.actuator.delta_max, abs=1e-6)
    # And the other way.
    for _ in range(1000):
        tr, _ = sim.step(Commands(-5.0, 0.0), 0.001)
        assert tr.delta_dot >= -p.actuator.delta_rate_max
        assert tr.delta >= -p.actuator.delta_max
    assert tr.delta == pytest.approx(-p.actuator.delta_max, abs=1e-6)


def _steering_params(**changes: Any) -> SystemParams:
    """Crosswind flight at 8 m/s wind on a held line (heavy drum: l_dot ~ 1e-8 m/s), each
    steering line carrying 10 % of the line force (~200 N at ~2 kN) and a 20 W steering
    motor: a power-limited line speed P_max / (0.1 F) of ~0.1 m/s."""
    return make_params(
        **{
            "wind.speed": 8.0,
            "main_drum.inertia": 1e9,
            "steering_drums.tension_fraction": 0.1,
            "steering_drums.power_max": 20.0,
            **changes,
        }
    )


def _steering_limit(tr, p: SystemParams) -> float:
    """Steering rate the motors allow, by hand: each line runs at l_dot -+ delta_dot / 2 and
    at most at v_p = P_max / (tension_fraction F), so |delta_dot| <= 2 (v_p - |l_dot|)."""
    s = p.steering_drums
    v_p = s.power_max / (s.tension_fraction * tr.line_force)
    return min(p.actuator.delta_rate_max, max(0.0, 2.0 * (v_p - abs(tr.reel_speed))))


def _check_steering_outputs(tr, a, p: SystemParams) -> None:
    """Torques and powers of both motors: within the limits, power = torque * pull-in speed,
    and the torque is the line's load tension_fraction F r_s unless a limit cut it."""
    s = p.steering_drums
    rs = s.radius
    speeds = (tr.reel_speed - 0.5 * tr.delta_dot, tr.reel_speed + 0.5 * tr.delta_dot)
    load = s.tension_fraction * tr.line_force * rs
    assert tr.steering_tension == pytest.approx(s.tension_fraction * tr.line_force, rel=1e-15)
    names = ("left", "right")
    for torque, power, v, side in zip(
        tr.steering_torques, tr.steering_powers, speeds, names, strict=True
    ):
        omega = -v / rs  # drum speed in the pull-in direction of the torque
        assert power == pytest.approx(torque * omega, rel=1e-12, abs=1e-12)
        assert a[f"steering_torque_{side}"] == torque
        assert a[f"steering_power_{side}"] == power
        assert 0.0 <= torque <= s.torque_max
        assert abs(power) <= s.power_max * (1 + 1e-12)
        if load <= s.torque_max and abs(load * omega) <= s.power_max:
            assert torque == pytest.approx(load, rel=1e-12)


def test_steering_motors_without_line_share_change_nothing() -> None:
    """tension_fraction = 0 (default): no load on the steering motors and the actuator's own
    rate limit (the actuator tests above pin down the unchanged response)."""
    p = make_params(**{"wind.speed": 8.0})
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.5, r=50.0))
    for _ in range(50):
        tr, _ = sim.step(Commands(5.0, 0.0), 0.002)
        assert tr.steering_torques == (0.0, 0.0)
        assert tr.steering_powers == (0.0, 0.0)
        assert sim.aux["steering_rate_limit"] == p.actuator.delta_rate_max
    assert tr.delta_dot == pytest.approx(p.actuator.delta_rate_max)


def test_steering_step_is_rate_limited_to_the_steering_motor_power() -> None:
    """A 0.8 m steering step that the actuator alone would take at its 3 m/s rate limit moves
    at the power-limited rate 2 P_max / (tension_fraction F) ~ 0.2 m/s (the main line is held,
    l_dot ~ 1e-8 m/s): the line that is pulled in takes +P_max, the other one gives -P_max.
    The rate limit follows F and is applied at the end of each 2 ms substep from the last
    RK4 stage, hence the 2e-3 tolerance (F falls by 30 % in the first 0.2 s)."""
    p = _steering_params()
    sim = Simulator(p)
    tr = sim.reset(InitialState(theta=0.5, r=100.0, phi_dot=0.27))
    pmax = p.steering_drums.power_max
    limits, rates = [], []
    for _ in range(100):  # 0.5 s: delta rises to ~0.7 m, short of the 0.8 m step
        tr, _ = sim.step(Commands(0.8, 0.0), 0.005)
        a = sim.aux
        limit = _steering_limit(tr, p)
        assert a["steering_rate_limit"] == pytest.approx(limit, rel=1e-12)
        assert 0.0 < tr.delta_dot <= limit * (1 + 2e-3)
        _check_steering_outputs(tr, a, p)
        limits.append(limit)
        rates.append(tr.delta_dot)
    assert max(limits) < 0.25  # far below the actuator's 3 m/s
    # After the first 10 ms the step runs at the limit.
    np.testing.assert_allclose(rates[2:], limits[2:], rtol=2e-3)
    assert tr.delta < 0.8
    # The left line (shortened, delta > 0) is pulled in at the power limit, the right one
    # paid out against the motor.
    left, right = tr.steering_powers
    assert left == pytest.approx(pmax, rel=2e-3)
    assert right == pytest.approx(-pmax, rel=2e-3)
    # Without the power limit the same step runs at the actuator's rate limit.
    sim = Simulator(_steering_params(**{"steering_drums.power_max": 5000.0}))
    sim.reset(InitialState(theta=0.5, r=100.0, phi_dot=0.27))
    rates = [sim.step(Commands(0.8, 0.0), 0.005)[0].delta_dot for _ in range(20)]
    assert max(rates) == pytest.approx(p.actuator.delta_rate_max)


def test_steering_rate_limit_relative_to_the_main_line_goes_to_zero_not_below() -> None:
    """A free drum in 10 m/s wind pays the main line out at up to ~8 m/s; with a 50 W motor on
    ~30 N of steering line tension the lines can run at most at v_p ~ 1.5 m/s, so the steering
    rate limit 2 (v_p - |l_dot|) shrinks as the line speeds up, is zero while |l_dot| >= v_p
    (delta stays put, both motors at -P_max: they brake the line they cannot hold) and comes
    back when the force drops."""
    p = make_params(
        **{
            "wind.speed": 10.0,
            "steering_drums.tension_fraction": 0.1,
            "steering_drums.power_max": 50.0,
        }
    )
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.6, r=50.0))
    frozen = []
    tr = sim.truth
    for _ in range(60):
        before = tr.delta
        tr, _ = sim.step(Commands(0.8, 0.0), 0.005)
        a = sim.aux
        limit = _steering_limit(tr, p)
        assert a["steering_rate_limit"] == pytest.approx(limit, rel=1e-12, abs=1e-15)
        assert a["steering_rate_limit"] >= 0.0
        assert tr.delta_dot <= limit * (1 + 1e-2) + 1e-12
        _check_steering_outputs(tr, a, p)
        if limit == 0.0:
            frozen.append(tr.delta - before)
            assert tr.delta_dot == 0.0
            assert tr.steering_powers == pytest.approx((-50.0, -50.0), rel=1e-12)
    assert len(frozen) > 20
    assert max(abs(d) for d in frozen[1:]) == 0.0  # delta held while the limit is zero
    assert tr.delta_dot == pytest.approx(p.actuator.delta_rate_max)  # back at the end


def test_steering_load_beyond_the_motor_torque_limit_freezes_the_steering() -> None:
    """A load torque tension_fraction F r_s ~ 20 N m above a 5 N m torque limit cannot be held
    at any speed: the steering rate limit is zero, the motors give 5 N m."""
    p = _steering_params(**{"steering_drums.torque_max": 5.0, "steering_drums.power_max": 5000.0})
    sim = Simulator(p)
    tr = sim.reset(InitialState(theta=0.5, r=100.0, phi_dot=0.27))
    for _ in range(50):
        tr, _ = sim.step(Commands(0.8, 0.0), 0.005)
        assert 0.1 * tr.line_force * 0.1 > 5.0
        assert sim.aux["steering_rate_limit"] == 0.0
        assert tr.delta == 0.0 and tr.delta_dot == 0.0
        assert tr.steering_torques == (5.0, 5.0)
        _check_steering_outputs(tr, sim.aux, p)
    assert m.steering_rate_limit(0.0, 0.0, m.pack(p)[0]) == p.actuator.delta_rate_max


def _gamma(tr) -> float:
    return math.atan2(math.cos(tr.theta) * tr.phi_dot, tr.theta_dot)


def test_positive_delta_turns_counter_clockwise() -> None:
    """Crosswind flight east (gamma = pi/2) at theta 0.5, r 100, 8 m/s wind, line held by a
    heavy drum: delta > 0 must give gamma_dot > 0 (eqn:GammaDotLaw, K > 0)."""
    p = make_params(**{"wind.speed": 8.0, "main_drum.inertia": 1e9})
    gammas = {}
    for d in (0.0, 0.3, -0.3):
        sim = Simulator(p)
        tr = sim.reset(InitialState(theta=0.5, r=100.0, phi_dot=0.27))  # ~24 m/s east
        assert _gamma(tr) == pytest.approx(math.pi / 2)
        for _ in range(30):
            tr, _ = sim.step(Commands(d, 0.0), 0.01)
        gammas[d] = _gamma(tr)
    assert gammas[0.3] - gammas[0.0] > 0.3
    assert gammas[-0.3] - gammas[0.0] < -0.3


def test_crash_ends_the_run() -> None:
    p = make_params(**{"wind.speed": 0.0})
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.3, r=30.0))
    with pytest.raises(SimulationEnded) as info:
        for _ in range(2000):
            sim.step(Commands(), 0.01)
    assert "elevation" in info.value.reason and "ground" in info.value.reason
    tr = sim.truth
    values = [v for v in vars_of(tr) if isinstance(v, float)]
    assert all(math.isfinite(v) for v in values)
    assert tr.theta > 0.0
    assert sim.ended is not None
    with pytest.raises(SimulationEnded):
        sim.step(Commands(), 0.01)
    # reset() starts again.
    assert sim.reset().theta == p.sim.initial.theta
    sim.step(Commands(), 0.01)


def vars_of(tr) -> list[Any]:
    return [getattr(tr, name) for name in tr.__slots__]


@pytest.mark.parametrize(
    "cmd", [Commands(math.nan, 0.0), Commands(0.0, math.inf), Commands(0.0, -math.inf)]
)
def test_non_finite_commands_are_refused(cmd: Commands) -> None:
    sim = Simulator()
    with pytest.raises(ValueError, match="finite"):
        sim.step(cmd, 0.01)
    with pytest.raises(ValueError, match="dt"):
        sim.step(Commands(), math.nan)
    with pytest.raises(ValueError, match="dt"):
        sim.step(Commands(), 0.0)


def _record(seed: int, steps: int = 500):
    p = make_params(**{"wind.turbulence_intensity": 0.1, "wind.speed": 8.0})
    sim = Simulator(p, seed=seed)
    sim.reset(InitialState(theta=0.6, r=50.0))
    hold = SpeedControl(p.main_drum.radius)
    truths, meas = [], []
    tr = sim.truth
    for _ in range(steps):
        # The line held by the speed loop on the true speed and force (deterministic too).
        cmd = Commands(0.0, hold.torque(tr.reel_speed, 0.0, tr.line_force))
        tr, me = sim.step(cmd, 0.01)
        truths.append(tr)
        meas.append(me)
    return truths, meas


def test_same_seed_is_deterministic_and_seeds_differ() -> None:
    t1, m1 = _record(5)
    t2, m2 = _record(5)
    assert t1 == t2  # dataclass equality: every field bit-identical
    assert m1 == m2
    assert sum(me.line_angles is not None for me in m1) == 500
    _, m3 = _record(6)
    la1 = [me.line_angles.phi for me in m1 if me.line_angles]
    la3 = [me.line_angles.phi for me in m3 if me.line_angles]
    assert la1 != la3
    assert m1[0].load_cell != m3[0].load_cell


def test_step_batch_equals_step_row_by_row() -> None:
    p = make_params(**{"wind.speed": 8.0, "wind.turbulence_intensity": 0.1})
    pk = m.pack(p)
    rng = np.random.default_rng(11)
    n = 6
    xs = np.zeros((n, m.N_STATE))
    xs[:, m.TH] = rng.uniform(0.3, 0.9, n)
    xs[:, m.PH] = rng.uniform(-0.8, 0.8, n)
    xs[:, m.R] = rng.uniform(40.0, 150.0, n)
    xs[:, m.THD] = rng.normal(0.0, 0.1, n)
    xs[:, m.PHD] = rng.normal(0.0, 0.2, n)
    xs[:, m.L] = xs[:, m.R]
    xs[:, m.DM] = rng.uniform(-0.2, 0.2, n)
    xs[0, m.TH] = 0.01  # this one crashes within the step
    xs[0, m.THD] = -1.0
    ws = np.zeros((n, m.N_WIND))
    for i in range(n):
        ws[i] = Simulator(p, seed=i).wind.vector
    delta_ref = rng.uniform(-0.5, 0.5, n)
    torque = rng.uniform(-200.0, 480.0, n)
    args = (0.002, 5, p.sim.min_tether_length, p.sim.max_elevation)

    xb, auxb, status = xs.copy(), np.zeros((n, m.N_AUX)), np.zeros(n, dtype=np.int64)
    xr, auxr, status_r = xs.copy(), np.zeros((n, m.N_AUX)), np.zeros(n, dtype=np.int64)
    for _ in range(3):
        m.step_batch(xb, delta_ref, torque, ws, *pk, *args, auxb, status)
        for i in range(n):
            if status_r[i] == m.OK:
                status_r[i] = m.step(xr[i], delta_ref[i], torque[i], ws[i], *pk, *args, auxr[i])
    np.testing.assert_array_equal(status, status_r)
    np.testing.assert_array_equal(xb, xr)
    np.testing.assert_array_equal(auxb, auxr)
    assert status[0] == m.CRASH and np.all(status[1:] == m.OK)
    assert not np.array_equal(xb[1:], xs[1:])  # it did move


def test_truth_at_the_end_of_a_run_is_the_last_valid_substep() -> None:
    """A run that ends inside a control step keeps the time of its last valid substep."""
    sim = Simulator(replace_path(SystemParams(), "wind.speed", 0.0))
    sim.reset(InitialState(theta=0.05, phi=0.0, r=50.0))
    h = sim.params.sim.step
    t_before = 0.0
    with pytest.raises(SimulationEnded) as info:
        for _ in range(1000):
            t_before = sim.t
            sim.step(Commands(), 0.05)
    assert t_before <= sim.truth.t < t_before + 0.05
    assert info.value.t == pytest.approx(sim.truth.t + h)
    assert sim.truth.theta > 0.0
