"""Wind field (shear, veer, gusts, direction changes, turbulence) and ground sensors."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from kite_gu.core import model as m
from kite_gu.core.params import (
    DirectionChange,
    Gust,
    InitialState,
    SensorParams,
    SystemParams,
    WindParams,
    replace_path,
)
from kite_gu.core.reeling import SpeedControl
from kite_gu.core.sensors import SensorSuite
from kite_gu.core.simulator import Commands, Simulator
from kite_gu.core.wind import WindField


def make_params(**changes: Any) -> SystemParams:
    p = SystemParams()
    for path, value in changes.items():
        p = replace_path(p, path, value)
    return p


def field(**kw: Any) -> WindField:
    return WindField(WindParams(**kw), np.random.default_rng(0))


def speed_dir(v: np.ndarray) -> tuple[float, float]:
    return math.hypot(v[0], v[1]), math.atan2(v[1], v[0])


def test_power_law_shear_hand_value() -> None:
    # W(100 m) = 5 (100 / 5)^0.2 = 5 * 20^0.2 = 5 * exp(0.2 ln 20) = 5 * 1.820564 = 9.10282 m/s
    w = field(speed=5.0, reference_height=5.0, shear_exponent=0.2)
    v = w.at_height(100.0)
    assert speed_dir(v)[0] == pytest.approx(9.10282, abs=1e-5)
    assert v[2] == 0.0
    assert speed_dir(w.at_height(5.0))[0] == pytest.approx(5.0, rel=1e-15)
    # Below min_height the wind at min_height is used: 5 (0.5 / 5)^0.2 = 3.15479 m/s.
    assert speed_dir(w.at_height(0.1))[0] == pytest.approx(3.15479, abs=1e-5)
    assert speed_dir(w.at_height(-3.0))[0] == pytest.approx(3.15479, abs=1e-5)
    # No shear: uniform, the paper's eqn:L_W.
    flat = field(speed=5.0, direction=0.4)
    np.testing.assert_allclose(flat.at_height(250.0), [5 * math.cos(0.4), 5 * math.sin(0.4), 0])


def test_veer_turns_the_wind_with_height() -> None:
    veer, phi_w = 0.002, 0.3
    w = field(speed=8.0, direction=phi_w, veer=veer, reference_height=5.0)
    s5, d5 = speed_dir(w.at_height(5.0))
    s100, d100 = speed_dir(w.at_height(100.0))
    assert d5 == pytest.approx(phi_w, abs=1e-14)
    assert d100 - d5 == pytest.approx(veer * 95.0, abs=1e-12)  # 0.19 rad
    assert s5 == pytest.approx(s100)  # no shear: only the direction changes

    # In the simulator: the kite at 100 m (r 200, theta pi/6) and the anemometer at 5 m.
    p = make_params(
        **{
            "wind.speed": 8.0,
            "wind.direction": phi_w,
            "wind.veer": veer,
            "sensors.anemometer.direction_noise_std": 0.0,
            "sensors.anemometer.speed_noise_std": 0.0,
        }
    )
    sim = Simulator(p)
    tr = sim.reset(InitialState(theta=math.pi / 6, r=200.0))
    _, dk = speed_dir(np.array(tr.wind_at_kite))
    _, da = speed_dir(np.array(tr.wind_at_anemometer))
    assert dk - da == pytest.approx(veer * (200.0 * math.sin(math.pi / 6) - 5.0), abs=1e-12)
    for _ in range(10):  # the 10 Hz anemometer's first sample is at t = 0.1 s
        _, me = sim.step(Commands(), 0.01)
    assert me.anemometer is not None
    assert me.anemometer.stamp == pytest.approx(0.1)
    assert me.anemometer.direction == pytest.approx(phi_w, abs=1e-12)


def test_gust_one_minus_cosine_shape() -> None:
    g = Gust(t_start=10.0, duration=5.0, rise_time=2.0, speed_gain=0.5, direction_change=0.2)
    w = field(speed=6.0, gusts=(g,))
    expected = {
        0.0: 1.0,
        10.0: 1.0,
        10.5: 1 + 0.5 * 0.5 * (1 - math.cos(math.pi / 4)),
        11.0: 1.25,  # half way up
        12.0: 1.5,
        14.5: 1.5,
        17.0: 1.5,  # end of the hold
        18.0: 1.25,  # half way down
        19.0: 1.0,
        30.0: 1.0,
    }
    for t, gain in expected.items():
        got, ddir = w.gain_and_direction(t)
        assert got == pytest.approx(gain, abs=1e-12), t
        assert ddir == pytest.approx(0.2 * (gain - 1.0) / 0.5, abs=1e-12), t
    # Monotonic up during the rise, down during the fall.
    ups = [w.gain_and_direction(10.0 + 0.1 * k)[0] for k in range(21)]
    downs = [w.gain_and_direction(17.0 + 0.1 * k)[0] for k in range(21)]
    assert all(b >= a for a, b in zip(ups, ups[1:], strict=False))
    assert all(b <= a for a, b in zip(downs, downs[1:], strict=False))
    # The wind vector follows: at t = 13 the speed is 6 * 1.5.
    w.advance(12.0, 1.0)
    assert w.vector[m.W_SPEED] == pytest.approx(9.0)
    assert speed_dir(w.at_height(5.0)) == pytest.approx((9.0, 0.2))


def test_direction_change_ramp_and_step() -> None:
    ramp = DirectionChange(t_start=5.0, ramp_time=10.0, change=0.4)
    step = DirectionChange(t_start=20.0, ramp_time=0.0, change=-0.1)
    w = field(direction=0.3, direction_changes=(ramp, step))
    for t, ddir in [(0.0, 0.0), (5.0, 0.0), (7.5, 0.1), (10.0, 0.2), (15.0, 0.4), (19.9, 0.4)]:
        assert w.gain_and_direction(t) == pytest.approx((1.0, ddir), abs=1e-12), t
    assert w.gain_and_direction(20.001) == pytest.approx((1.0, 0.3), abs=1e-12)
    w.advance(9.0, 1.0)
    assert w.vector[m.W_DIR] == pytest.approx(0.3 + 0.2)


def test_turbulence_statistics() -> None:
    """Gauss-Markov turbulence, intensity 0.1, time constant 4 s, 40000 steps of 0.1 s (4000 s).

    Tolerances: with a correlation time of 4 s the series holds about T / (2 tau) = 500
    independent samples, so the sample std has a relative error of about 1/sqrt(2 * 500) =
    3 % (10 % is over 3 sigma) and the lag-4 s autocorrelation an error of about
    sqrt((1 + rho^2) / 500) ~ 0.05 (0.12 is over 2 sigma). The fixed seed makes the outcome
    reproducible, so this is not a flaky test: it fails only if the process is wrong.
    """
    intensity, tau, dt, n = 0.1, 4.0, 0.1, 40000
    w = WindField(
        WindParams(speed=8.0, turbulence_intensity=intensity, turbulence_time_constant=tau),
        np.random.default_rng(12345),
    )
    u = np.empty(n)
    v = np.empty(n)
    z = np.empty(n)
    for k in range(n):
        vec = w.advance(k * dt, dt)
        u[k], v[k], z[k] = vec[m.W_TU], vec[m.W_TV], vec[m.W_TW]
    assert np.std(u) == pytest.approx(intensity, rel=0.10)
    assert np.std(v) == pytest.approx(intensity, rel=0.10)
    assert np.std(z) == pytest.approx(0.5 * intensity, rel=0.10)  # vertical ratio 0.5
    assert abs(np.mean(u)) < 0.3 * intensity
    lag = round(tau / dt)
    uc = u - u.mean()
    rho = np.dot(uc[:-lag], uc[lag:]) / np.dot(uc, uc)
    assert rho == pytest.approx(math.exp(-1.0), abs=0.12)
    # Lag one step: exp(-0.1 / 4) = 0.9753, estimated much more tightly.
    rho1 = np.dot(uc[:-1], uc[1:]) / np.dot(uc, uc)
    assert rho1 == pytest.approx(math.exp(-dt / tau), abs=0.01)
    # The wind at the kite carries the relative fluctuation: u = W (1 + tu).
    vec = w.vector
    wx, wy, _ = w.at_height(5.0)
    assert wx == pytest.approx(8.0 * (1 + vec[m.W_TU]))
    assert wy == pytest.approx(8.0 * vec[m.W_TV])


def test_turbulence_is_seeded_and_off_by_default() -> None:
    p = WindParams(turbulence_intensity=0.1)
    a = WindField(p, np.random.default_rng(3))
    b = WindField(p, np.random.default_rng(3))
    for k in range(50):
        np.testing.assert_array_equal(a.advance(0.1 * k, 0.1), b.advance(0.1 * k, 0.1))
    calm = WindField(WindParams(), np.random.default_rng(3))
    for k in range(10):
        vec = calm.advance(0.1 * k, 0.1)
        assert vec[m.W_TU] == vec[m.W_TV] == vec[m.W_TW] == 0.0


def _held_sim(p: SystemParams) -> Simulator:
    sim = Simulator(p)
    sim.reset(InitialState(theta=0.6, r=50.0))
    return sim


def _run_counts(sim: Simulator, steps: int, dt: float) -> dict[str, list]:
    hold = SpeedControl(sim.params.main_drum.radius)
    out: dict[str, list] = {"line_angles": [], "drums": [], "load_cell": [], "anemometer": []}
    tr = sim.truth
    for _ in range(steps):
        tr, me = sim.step(Commands(0.0, hold.torque(tr.reel_speed, 0.0, tr.line_force)), dt)
        for key in out:
            sample = getattr(me, key)
            if sample is not None:
                out[key].append(sample)
    return out


def test_sensor_sample_rates_line_angle() -> None:
    sim = _held_sim(make_params(**{"wind.speed": 8.0}))
    out = _run_counts(sim, 100, 0.01)  # 1 s
    assert len(out["line_angles"]) == 100
    assert len(out["drums"]) == 100
    assert len(out["load_cell"]) == 100
    stamps = np.array([s.stamp for s in out["line_angles"]])
    np.testing.assert_allclose(np.diff(stamps), 0.01, atol=1e-9)
    # A 50 Hz line angle sensor gives one sample every second step.
    sim = _held_sim(make_params(**{"wind.speed": 8.0, "sensors.line_angle.rate_hz": 50.0}))
    out = _run_counts(sim, 100, 0.01)
    assert 50 <= len(out["line_angles"]) <= 51


def test_sensor_sample_rate_anemometer() -> None:
    sim = _held_sim(make_params(**{"wind.speed": 8.0}))
    out = _run_counts(sim, 100, 0.01)  # 1 s
    assert len(out["anemometer"]) == 10
    stamps = np.array([s.stamp for s in out["anemometer"]])
    np.testing.assert_allclose(np.diff(stamps), 0.1, atol=1e-9)


def test_anemometer_rate_after_the_first_sample() -> None:
    """What holds today besides the first sample: one sample each 0.1 s (10 Hz)."""
    sim = _held_sim(make_params(**{"wind.speed": 8.0}))
    out = _run_counts(sim, 200, 0.01)  # 2 s
    stamps = np.array([s.stamp for s in out["anemometer"]])
    assert len(stamps) in (20, 21)
    np.testing.assert_allclose(np.diff(stamps[1:]), 0.1, atol=1e-9)


def _suite(**line_angle: Any) -> SensorSuite:
    p = SensorParams()
    for key, value in line_angle.items():
        p = replace_path(p, f"line_angle.{key}", value)
    return SensorSuite(p, np.random.SeedSequence(2024))


def _line_angle_errors(suite: SensorSuite, n: int) -> np.ndarray:
    phi, theta = 0.2, 0.7
    errs = []
    wind = np.array([5.0, 0.0, 0.0])
    for k in range(1, n + 1):
        me = suite.sample(k * 0.01, phi, theta, (50.0,) * 3, (0.0,) * 3, 100.0, wind)
        errs.append((me.line_angles.phi - phi, me.line_angles.theta - theta))
    return np.array(errs)


def test_line_angle_noise_std_matches_the_setting() -> None:
    """5000 samples: the sample std has a relative error of 1/sqrt(2 * 5000) = 1 %; 5 % is
    5 sigma (fixed seed, so deterministic anyway)."""
    std = 0.0035
    errs = _line_angle_errors(_suite(noise_std=std), 5000)
    assert np.std(errs[:, 0]) == pytest.approx(std, rel=0.05)
    assert np.std(errs[:, 1]) == pytest.approx(std, rel=0.05)
    assert abs(np.mean(errs[:, 0])) < 4 * std / math.sqrt(5000)
    # phi and theta noise are independent.
    assert abs(np.corrcoef(errs[:, 0], errs[:, 1])[0, 1]) < 0.06
    # Zero noise gives the true values exactly.
    assert np.all(_line_angle_errors(_suite(noise_std=0.0), 10) == 0.0)


def test_line_angle_bias_is_a_mean_offset() -> None:
    errs = _line_angle_errors(_suite(bias_phi=0.01, bias_theta=-0.02), 5000)
    # Standard error of the mean: 0.0035 / sqrt(5000) = 5e-5; tolerance 4e-4 is 8 sigma.
    assert np.mean(errs[:, 0]) == pytest.approx(0.01, abs=4e-4)
    assert np.mean(errs[:, 1]) == pytest.approx(-0.02, abs=4e-4)
    assert np.std(errs[:, 0]) == pytest.approx(0.0035, rel=0.05)


def test_anemometer_reads_the_sheared_wind_at_its_height() -> None:
    # Wind 8 m/s given at 10 m, shear 0.2: at the 5 m anemometer 8 (0.5)^0.2 = 6.96440 m/s.
    p = make_params(
        **{
            "wind.speed": 8.0,
            "wind.reference_height": 10.0,
            "wind.shear_exponent": 0.2,
            "wind.direction": -0.5,
            "sensors.anemometer.speed_noise_std": 0.0,
            "sensors.anemometer.direction_noise_std": 0.0,
        }
    )
    sim = _held_sim(p)
    out = _run_counts(sim, 30, 0.01)
    assert out["anemometer"]
    for s in out["anemometer"]:
        assert s.speed == pytest.approx(6.96440, abs=1e-5)
        assert s.direction == pytest.approx(-0.5, abs=1e-12)
    # The kite at ~30 m sees more wind than the anemometer.
    kite_speed = math.hypot(*sim.truth.wind_at_kite[:2])
    z = sim.truth.r * math.sin(sim.truth.theta)
    assert kite_speed == pytest.approx(8.0 * (z / 10.0) ** 0.2, rel=1e-12)
    assert kite_speed > 7.5


def test_anemometer_bias() -> None:
    p = make_params(
        **{
            "wind.speed": 6.0,
            "sensors.anemometer.speed_noise_std": 0.0,
            "sensors.anemometer.direction_noise_std": 0.0,
            "sensors.anemometer.speed_bias": 0.5,
            "sensors.anemometer.direction_bias": 0.1,
        }
    )
    out = _run_counts(_held_sim(p), 30, 0.01)
    for s in out["anemometer"]:
        assert s.speed == pytest.approx(6.5)
        assert s.direction == pytest.approx(0.1)
        assert s.velocity() == pytest.approx((6.5 * math.cos(0.1), 6.5 * math.sin(0.1), 0.0))


def test_block_drawn_noise_equals_per_sample_draws_from_each_sensors_own_stream(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The sensors draw their noise in blocks; the samples must be those of one draw per
    sample from each sensor's own stream (the seed's four spawned streams, in the order line
    angle, encoders, load cell, anemometer), whatever the block size, across block refills."""
    from kite_gu.core import sensors

    params = SensorParams()
    la, enc, lc, an = params.line_angle, params.encoders, params.load_cell, params.anemometer
    wind = (3.0, 4.0, 0.0)
    n = 700  # more than one block of the encoders (4096 // 6 = 682 samples)

    def run(block: int) -> list:
        monkeypatch.setattr(sensors, "_BLOCK", block)
        suite = SensorSuite(params, np.random.SeedSequence(99))
        return [
            suite.sample(k * 0.01, 0.2, 0.7, (50.0, 49.0, 51.0), (1.0, 0.5, 1.5), 100.0, wind)
            for k in range(1, n + 1)
        ]

    default = run(4096)
    assert run(1) == default
    assert run(5) == default  # blocks that do not divide into whole samples

    rng = [np.random.default_rng(s) for s in np.random.SeedSequence(99).spawn(4)]
    for k, me in enumerate(default, start=1):
        z = rng[0].standard_normal(2)
        assert me.line_angles.phi == 0.2 + la.bias_phi + la.noise_std * z[0]
        assert me.line_angles.theta == 0.7 + la.bias_theta + la.noise_std * z[1]
        z = rng[1].standard_normal(6)
        assert me.drums.lengths == (
            50.0 + enc.length_noise_std * z[0],
            49.0 + enc.length_noise_std * z[1],
            51.0 + enc.length_noise_std * z[2],
        )
        assert me.drums.speeds == (
            1.0 + enc.speed_noise_std * z[3],
            0.5 + enc.speed_noise_std * z[4],
            1.5 + enc.speed_noise_std * z[5],
        )
        assert me.load_cell.force == 100.0 + lc.noise_std * rng[2].standard_normal()
        if k % 10 == 0:  # 10 Hz
            z = rng[3].standard_normal(2)
            assert me.anemometer.speed == 5.0 + an.speed_noise_std * z[0]
            expected = math.atan2(4.0, 3.0) + an.direction_noise_std * z[1]
            assert me.anemometer.direction == expected
        else:
            assert me.anemometer is None
    # One sensor's settings do not change another's noise.
    other = SensorSuite(
        replace_path(params, "encoders.rate_hz", 37.0), np.random.SeedSequence(99)
    ).sample(0.01, 0.2, 0.7, (50.0,) * 3, (0.0,) * 3, 100.0, wind)
    assert other.line_angles == default[0].line_angles
    assert other.load_cell == default[0].load_cell
