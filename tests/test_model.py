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
