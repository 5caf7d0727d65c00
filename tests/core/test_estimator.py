"""State estimator (kite_gu.core.estimator): filters, velocity angles, wind, input health."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest

from kite_gu.core import laws
from kite_gu.core.errors import ConfigError
from kite_gu.core.estimator import CAFilter, Estimator, EstimatorParams
from kite_gu.core.params import SystemParams, from_mapping
from kite_gu.core.reeling import SpeedControl
from kite_gu.core.sensors import (
    AnemometerSample,
    DrumSample,
    LineAngleSample,
    LoadCellSample,
    Measurements,
)
from kite_gu.core.simulator import Commands, Simulator

DT = 0.01


def wrap(a):
    return np.remainder(np.asarray(a) + np.pi, 2.0 * np.pi) - np.pi


def rms(a) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def drums(t: float, length: float, speed: float) -> DrumSample:
    return DrumSample(t, (length, length, length), (speed, speed, speed))


# ------------------------------------------------------------------------------------------
# Simulated flight: held line (speed control, 0 m/s) and FaZg13-style figure-eights
# ------------------------------------------------------------------------------------------


def flight_params(turbulence: float = 0.0, veer: float = 0.0) -> SystemParams:
    p = SystemParams()
    wind = dataclasses.replace(p.wind, speed=8.0, turbulence_intensity=turbulence, veer=veer)
    init = dataclasses.replace(p.sim.initial, theta=0.6, phi=0.3, r=100.0)
    return dataclasses.replace(p, wind=wind, sim=dataclasses.replace(p.sim, initial=init))


def fly(params: SystemParams, duration: float) -> tuple[list, list]:
    """Figure-eights between two target points at +-0.35 rad, elevation 0.45 rad, steered on the
    true gamma with the effective gain of the reference group's simulator (0.224 m/rad,
    physics notes); the line is held by :class:`SpeedControl` with ``speed_ref = 0``."""
    sim = Simulator(params)
    reel = SpeedControl(params.main_drum.radius)
    tr = sim.truth
    target, dphi, theta_t = 1.0, 0.35, 0.45
    truths, meas = [], []
    for _ in range(round(duration / DT)):
        if tr.phi > dphi:
            target = -1.0
        elif tr.phi < -dphi:
            target = 1.0
        gamma = laws.velocity_angle(tr.theta, tr.theta_dot, tr.phi_dot)
        gamma_ref = math.atan2((target * dphi - tr.phi) * math.cos(tr.theta), theta_t - tr.theta)
        delta = max(-1.0, min(1.0, 0.224 * (gamma_ref - gamma)))
        torque = reel.torque(tr.reel_speed, 0.0, tr.line_force)
        tr, m = sim.step(Commands(delta, torque), DT)
        truths.append(tr)
        meas.append(m)
    return truths, meas


def run_estimator(est: Estimator, truths: list, meas: list, traction: bool = True) -> list:
    return [
        est.update(tr.t, m, phase_is_traction=traction) for tr, m in zip(truths, meas, strict=True)
    ]


def true_wind(tr) -> tuple[float, float]:
    wx, wy, _ = tr.wind_at_kite
    return math.atan2(wy, wx), math.hypot(wx, wy)


def errors(truths: list, ests: list, t_from: float = 3.0) -> dict[str, np.ndarray]:
    rows = []
    for tr, e in zip(truths, ests, strict=True):
        if tr.t < t_from:
            continue
        phi_w, w = true_wind(tr)
        g = laws.velocity_angle(tr.theta, tr.theta_dot, tr.phi_dot)
        gr = laws.regularized_velocity_angle(
            tr.theta, tr.phi, tr.theta_dot, tr.phi_dot, phi_w, w / tr.r
        )
        tv = e.traction_valid
        rows.append(
            (
                e.phi - tr.phi,
                e.theta - tr.theta,
                e.r - tr.r,
                e.phi_dot - tr.phi_dot,
                e.theta_dot - tr.theta_dot,
                e.r_dot - tr.r_dot,
                e.gamma - g,
                e.gamma_r - gr,
                e.phi_w_anemometer - phi_w,
                e.phi_w_traction - phi_w if tv else np.nan,
                e.wind_speed_anemometer - w,
                e.wind_speed_traction - w if tv else np.nan,
            )
        )
    a = np.array(rows)
    names = "phi theta r phi_dot theta_dot r_dot gamma gamma_r pw_an pw_tr w_an w_tr".split()
    out = {n: a[:, i] for i, n in enumerate(names)}
    for n in ("phi", "gamma", "gamma_r", "pw_an", "pw_tr"):
        out[n] = wrap(out[n])
    return out


@pytest.fixture(scope="module")
def steady_flight():
    return fly(flight_params(), 20.0)


# ------------------------------------------------------------------------------------------
# Settings
# ------------------------------------------------------------------------------------------


def test_params_validate_and_load() -> None:
    p = from_mapping(EstimatorParams, {"direction_source": "traction", "c_fixed": 0.04})
    assert p.direction_source == "traction" and p.c_fixed == 0.04
    with pytest.raises(ConfigError, match="direction_source"):
        EstimatorParams(direction_source="gps")
    with pytest.raises(ConfigError, match="angle_noise_std"):
        EstimatorParams(angle_noise_std=0.0)
    with pytest.raises(ConfigError, match="traction_min_samples"):
        from_mapping(EstimatorParams, {"traction_min_samples": 2.5})
    assert p.traction_coefficient() == pytest.approx(laws.traction_coefficient(1.2, 9.0, 0.8, 3.5))


# ------------------------------------------------------------------------------------------
# Kinematic filter
# ------------------------------------------------------------------------------------------


def steady_rate_std(params: EstimatorParams, dt: float) -> float:
    """Steady-state rate std the filter itself predicts (the covariance does not depend on the
    data): the noise floor of the rate estimate for this q, R and dt."""
    f = CAFilter(params.angle_jerk_psd, 1.0, 1.0)
    f.start(0.0, 0.0, params.angle_noise_std**2)
    for k in range(1, 2000):
        f.predict(k * dt)
        f.update_value(0.0, params.angle_noise_std**2)
    return math.sqrt(f.p11)


def test_angle_filter_rate_on_noisy_sinusoid_across_the_wrap() -> None:
    """phi = pi - 0.1 + 0.4 sin(1.2 t) crosses +-pi; samples every 5-15 ms with 0.2 deg noise.

    Bound: the rate error is the filter's noise floor (its steady-state rate std, ~0.02 rad/s)
    plus a lag from the jerk the model treats as noise (0.4 * 1.2^3 = 0.7 rad/s^3, within the
    white-jerk density), so the error should not exceed the predicted std; 1.5 times it leaves
    room for the lag. Finite differences give
    sqrt(2) * 0.0035 / 0.01 = 0.5 rad/s."""
    rng = np.random.default_rng(1)
    params = EstimatorParams()
    sigma = params.angle_noise_std
    est = Estimator(params)
    t, ts = 0.0, []
    while t < 20.0:
        t += rng.uniform(0.005, 0.015)
        ts.append(t)
    ts = np.array(ts)
    phi = np.pi - 0.1 + 0.4 * np.sin(1.2 * ts)
    phi_dot = 0.48 * np.cos(1.2 * ts)
    theta = 0.5 + 0.2 * np.sin(0.7 * ts)
    theta_dot = 0.14 * np.cos(0.7 * ts)
    z_phi = wrap(phi + sigma * rng.standard_normal(ts.size))
    z_theta = theta + sigma * rng.standard_normal(ts.size)
    out = []
    for k, tk in enumerate(ts):
        m = Measurements(line_angles=LineAngleSample(tk, z_phi[k], z_theta[k]))
        e = est.update(tk, m)
        out.append((e.phi, e.phi_dot, e.theta_dot))
    out = np.array(out)
    keep = ts > 2.0
    err_rate = rms(out[keep, 1] - phi_dot[keep])
    err_theta_rate = rms(out[keep, 2] - theta_dot[keep])
    fd = np.diff(np.unwrap(z_phi)) / np.diff(ts)
    err_fd = rms(fd[keep[1:]] - phi_dot[1:][keep[1:]])
    bound = 1.5 * steady_rate_std(params, 0.01)
    print(
        f"\n[estimator] rate error RMS: filter phi {err_rate:.4f}, theta {err_theta_rate:.4f} "
        f"rad/s; finite differences {err_fd:.3f} rad/s; bound {bound:.4f} rad/s"
    )
    assert err_rate < bound and err_theta_rate < bound
    assert err_rate < err_fd / 10.0
    assert np.all(np.abs(out[:, 0]) <= np.pi)
    assert rms(wrap(out[keep, 0] - phi[keep])) < sigma  # no jump at the wrap


def test_length_filter_fuses_length_and_speed() -> None:
    rng = np.random.default_rng(2)
    est = Estimator()
    errs = []
    for k in range(1, 1001):
        t = k * DT
        r, r_dot = 100.0 + 2.0 * t + 0.5 * math.sin(t), 2.0 + 0.5 * math.cos(t)
        m = Measurements(
            drums=drums(t, r + 0.002 * rng.standard_normal(), r_dot + 0.02 * rng.standard_normal())
        )
        e = est.update(t, m)
        if t > 1.0:
            errs.append((e.r - r, e.r_dot - r_dot))
    errs = np.array(errs)
    assert rms(errs[:, 0]) < 0.002  # better than one length sample
    assert rms(errs[:, 1]) < 0.02 / 2.0  # better than one speed sample


# ------------------------------------------------------------------------------------------
# Velocity angles on a simulated flight
# ------------------------------------------------------------------------------------------


def test_gamma_and_gamma_r_match_laws_on_simulated_flight(steady_flight) -> None:
    truths, meas = steady_flight
    assert min(tr.theta for tr in truths) > 0.2  # the wing flew figure-eights, no crash
    est = Estimator(EstimatorParams(c_fixed=0.08))
    ests = run_estimator(est, truths, meas)
    assert all(e.valid for e in ests[10:])
    err = errors(truths, ests)
    # Same c and the true wind direction in laws.*: differences are the state estimate's and
    # phi_w's; gamma_r with the estimate's own c:
    gr_true_c = [
        laws.regularized_velocity_angle(
            tr.theta, tr.phi, tr.theta_dot, tr.phi_dot, true_wind(tr)[0], e.c
        )
        for tr, e in zip(truths, ests, strict=True)
        if tr.t >= 3.0
    ]
    err_gr = wrap(
        np.array([e.gamma_r for tr, e in zip(truths, ests, strict=True) if tr.t >= 3.0]) - gr_true_c
    )
    speed = np.array([math.hypot(tr.theta_dot, math.cos(tr.theta) * tr.phi_dot) for tr in truths])
    print(
        f"\n[estimator] held-line flight 20 s: rate RMS phi_dot {rms(err['phi_dot']):.4f} "
        f"theta_dot {rms(err['theta_dot']):.4f} rad/s r_dot {rms(err['r_dot']):.4f} m/s; "
        f"gamma RMS {rms(err['gamma']):.3f} median|.| {np.median(np.abs(err['gamma'])):.3f}; "
        f"gamma_r RMS {rms(err_gr):.3f} rad; angular speed median {np.median(speed):.2f} rad/s"
    )
    assert rms(err["phi"]) < 0.0035 and rms(err["theta"]) < 0.0035
    assert rms(err["r"]) < 0.002
    assert rms(err["phi_dot"]) < 0.05 and rms(err["theta_dot"]) < 0.05
    assert rms(err["r_dot"]) < 0.02
    # gamma errors are about rate error / angular speed (0.03 / 0.25 = 0.12 rad), larger at the
    # slow apex of the turns: bound the median and the RMS at about that size.
    assert np.median(np.abs(err["gamma"])) < 0.1 and rms(err["gamma"]) < 0.2
    assert np.median(np.abs(err_gr)) < 0.1 and rms(err_gr) < 0.2
    # gamma_r with c = W/r and the estimated direction against the true wind's:
    assert np.median(np.abs(err["gamma_r"])) < 0.1


# ------------------------------------------------------------------------------------------
# Wind direction
# ------------------------------------------------------------------------------------------


def feed_anemometer(est: Estimator, direction: float, speed: float, duration: float, seed: int):
    rng = np.random.default_rng(seed)
    e = None
    for k in range(1, round(duration / 0.1) + 1):
        t = 0.1 * k
        d = math.remainder(direction + 0.05 * rng.standard_normal(), 2.0 * math.pi)
        s = max(0.0, speed + 0.3 * rng.standard_normal())
        e = est.update(t, Measurements(anemometer=AnemometerSample(t, s, d)))
    return e


@pytest.mark.parametrize("direction", [0.4, 3.1, -3.1])
def test_anemometer_direction_in_steady_wind(direction: float) -> None:
    """10 Hz samples with 0.05 rad direction noise (also across +-pi), 10 s low-pass: after 60 s
    the error std is about 0.05 * sqrt(0.1 / 20) = 0.004 rad; tolerance 0.015 rad."""
    e = feed_anemometer(Estimator(), direction, 6.0, 60.0, seed=3)
    assert e.anemometer_ok
    assert abs(math.remainder(e.phi_w_anemometer - direction, 2.0 * math.pi)) < 0.015
    assert abs(math.remainder(e.phi_w - direction, 2.0 * math.pi)) < 0.015
    assert e.wind_speed_anemometer == pytest.approx(6.0, abs=0.1)


def synthetic_traction(
    est: Estimator,
    phi_w: float,
    w: float,
    duration: float,
    seed: int,
    phi_amplitude: float = 0.4,
    traction: bool = True,
) -> list:
    """Figure-eight-like path (Lissajous 1:2), force from the CWTF model (eqn:CWTFmodel) minus
    the weight the line carries, with 20 N noise; line reeled out at about 1 m/s."""
    p = est.params
    ccal = p.traction_coefficient()
    rng = np.random.default_rng(seed)
    out = []
    om = 2.0 * math.pi / 6.0
    for k in range(1, round(duration / DT) + 1):
        t = k * DT
        phi = math.remainder(phi_w + phi_amplitude * math.sin(om * t), 2.0 * math.pi)
        theta = 0.45 + 0.1 * math.sin(2.0 * om * t)
        r_dot = 1.0 + 0.3 * math.sin(0.3 * t)
        r = 100.0 + t - 1.0 * (math.cos(0.3 * t) - 1.0)
        w_r = w * math.cos(theta) * math.cos(phi - phi_w)
        force = ccal * (w_r - r_dot) ** 2 - p.gravity_mass * 9.81 * math.sin(theta)
        m = Measurements(
            line_angles=LineAngleSample(t, phi, theta),
            drums=drums(t, r, r_dot),
            load_cell=LoadCellSample(t, force + 20.0 * rng.standard_normal()),
        )
        out.append(est.update(t, m, phase_is_traction=traction))
    return out


def test_traction_direction_and_speed_from_synthetic_data() -> None:
    """phi_W = -2.9 rad, so the path crosses +-pi; W = 9 m/s. Tolerances: 0.02 rad, 2 %."""
    params = EstimatorParams(direction_source="traction")
    est = Estimator(params)
    ests = synthetic_traction(est, -2.9, 9.0, 30.0, seed=4)
    n_min = params.traction_min_samples
    assert not any(e.traction_valid for e in ests[: n_min - 1])  # not before enough data
    assert not ests[n_min - 2].valid
    last = ests[-1]
    assert last.traction_valid and last.valid
    assert abs(math.remainder(last.phi_w_traction + 2.9, 2.0 * math.pi)) < 0.02
    assert last.phi_w == last.phi_w_traction
    assert last.wind_speed_traction == pytest.approx(9.0, rel=0.02)
    print(
        f"\n[estimator] synthetic traction fit: phi_w error "
        f"{math.remainder(last.phi_w_traction + 2.9, 2 * math.pi):+.4f} rad, "
        f"W {last.wind_speed_traction:.3f} m/s (true 9)"
    )
    # gamma_r uses the traction direction and c = W / r
    assert last.c == pytest.approx(last.wind_speed_traction / last.r)
    # held through a retraction: no new data, still valid until traction_hold
    t = last.t
    e = est.update(t + 0.01, Measurements(), phase_is_traction=False)
    assert e.traction_valid and e.phi_w_traction == last.phi_w_traction


def test_traction_flag_needs_crosswind_motion() -> None:
    """Parked at the wind direction (no phi spread), W and phi_W are not separable."""
    est = Estimator(EstimatorParams(direction_source="traction"))
    ests = synthetic_traction(est, 0.5, 9.0, 10.0, seed=5, phi_amplitude=0.01)
    assert not ests[-1].traction_valid and not ests[-1].valid
    assert math.isnan(ests[-1].phi_w_traction)


def test_traction_ignores_data_outside_traction_phase() -> None:
    est = Estimator()
    ests = synthetic_traction(est, 0.5, 9.0, 10.0, seed=6)
    assert ests[-1].traction_valid
    ests = synthetic_traction(Estimator(), 0.5, 9.0, 10.0, seed=6, traction=False)
    assert not ests[-1].traction_valid and math.isnan(ests[-1].wind_speed_traction)
    assert ests[-1].load_cell_ok and ests[-1].angles_ok  # the data came, it was not fitted


# ------------------------------------------------------------------------------------------
# Wind speed
# ------------------------------------------------------------------------------------------


def _feed_anemometer(est: Estimator, theta: float, r: float, speed: float):
    """One second of 10 Hz samples of a static wing at ``theta``, ``r`` and a steady wind."""
    e = None
    for k in range(1, 11):
        t = 0.1 * k
        m = Measurements(
            line_angles=LineAngleSample(t, 0.0, theta),
            drums=drums(t, r, 0.0),
            anemometer=AnemometerSample(t, speed, 0.0),
        )
        e = est.update(t, m)
    return e


def test_shear_extrapolation_hand_computed() -> None:
    """W = 6 (120 sin(0.5) / 5)^0.14 = 6 * 11.5063^0.14 = 6 * 1.40777 = 8.4466 m/s."""
    est = Estimator(EstimatorParams(shear_exponent=0.14, anemometer_height=5.0))
    e = _feed_anemometer(est, 0.5, 120.0, 6.0)
    assert e.wind_speed_anemometer == pytest.approx(8.4466, abs=2e-3)
    # below min_height the wind at min_height is used: 6 (0.5 / 5)^0.14 = 4.3484 m/s
    est2 = Estimator(EstimatorParams(shear_exponent=0.14, min_height=0.5))
    e = _feed_anemometer(est2, 0.0, 50.0, 6.0)
    assert e.wind_speed_anemometer == pytest.approx(4.3484, abs=2e-3)


@pytest.mark.parametrize("w", [5.0, 11.0])
def test_cwtf_inversion_recovers_wind_speed(w: float) -> None:
    est = Estimator()
    e = synthetic_traction(est, 0.2, w, 25.0, seed=7)[-1]
    assert e.traction_valid
    assert e.wind_speed_traction == pytest.approx(w, rel=0.02)


# ------------------------------------------------------------------------------------------
# Turbulent and veering wind (figures for the issue note)
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("label", "turbulence", "veer"), [("turbulent 0.1", 0.1, 0.0), ("veer 0.002", 0.0, 0.002)]
)
def test_errors_in_turbulent_and_veering_wind(label: str, turbulence: float, veer: float) -> None:
    truths, meas = fly(flight_params(turbulence, veer), 40.0)
    assert min(tr.theta for tr in truths) > 0.2
    ests = run_estimator(Estimator(), truths, meas)
    err = errors(truths, ests, t_from=25.0)  # traction window (20 s) full
    bias = {k: float(np.nanmean(v)) for k, v in err.items()}
    spread = {k: float(np.sqrt(np.nanmean(np.square(v)))) for k, v in err.items()}
    print(
        f"\n[estimator] {label}: error vs truth.wind_at_kite (t 25-40 s, mean/RMS): "
        f"phi_w anemometer {bias['pw_an']:+.3f}/{spread['pw_an']:.3f} rad, "
        f"phi_w traction {bias['pw_tr']:+.3f}/{spread['pw_tr']:.3f} rad, "
        f"W anemometer {bias['w_an']:+.2f}/{spread['w_an']:.2f} m/s, "
        f"W traction {bias['w_tr']:+.2f}/{spread['w_tr']:.2f} m/s, "
        f"phi_dot RMS {spread['phi_dot']:.3f}, theta_dot RMS {spread['theta_dot']:.3f} rad/s, "
        f"gamma median|.| {np.median(np.abs(err['gamma'])):.3f}, "
        f"gamma_r median|.| {np.median(np.abs(err['gamma_r'])):.3f} rad"
    )
    assert ests[-1].valid and ests[-1].traction_valid
    assert spread["phi_dot"] < 0.1 and spread["theta_dot"] < 0.1
    assert spread["pw_an"] < 0.2 and spread["pw_tr"] < 0.2
    assert spread["w_an"] < 2.0 and spread["w_tr"] < 2.0
    assert np.median(np.abs(err["gamma"])) < 0.1 and np.median(np.abs(err["gamma_r"])) < 0.1
    if veer > 0.0:
        # the anemometer cannot see the veer above it; the wing-based fit does
        assert abs(bias["pw_tr"]) < abs(bias["pw_an"])


# ------------------------------------------------------------------------------------------
# Bad input
# ------------------------------------------------------------------------------------------


def good(t: float, phi: float = 0.1) -> Measurements:
    return Measurements(
        line_angles=LineAngleSample(t, phi + 0.2 * t, 0.5),
        drums=drums(t, 100.0, 0.0),
        load_cell=LoadCellSample(t, 1000.0),
        anemometer=AnemometerSample(t, 6.0, 0.0),
    )


def warm(est: Estimator, seconds: float = 2.0) -> float:
    t = 0.0
    for k in range(1, round(seconds / DT) + 1):
        t = k * DT
        est.update(t, good(t))
    assert est.last.valid
    return t


def all_finite(e) -> bool:
    return all(
        math.isfinite(v)
        for v in (e.phi, e.theta, e.r, e.phi_dot, e.theta_dot, e.r_dot, e.gamma, e.gamma_r, e.c)
    )


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_samples_rejected(bad: float) -> None:
    est = Estimator()
    t = warm(est) + DT
    cases = {
        "angles": Measurements(line_angles=LineAngleSample(t, bad, 0.5)),
        "drums": Measurements(drums=DrumSample(t, (bad, 100.0, 100.0), (0.0, 0.0, 0.0))),
        "load_cell": Measurements(load_cell=LoadCellSample(t, bad)),
        "anemometer": Measurements(anemometer=AnemometerSample(t, 6.0, bad)),
    }
    for name, m in cases.items():
        e = est.update(t, m)
        assert name in e.rejected, name
        assert all_finite(e) and e.valid  # last good sample still within its timeout
        assert est.rejections[name] == 1
    # a NaN stamp is rejected too
    e = est.update(t, Measurements(line_angles=LineAngleSample(math.nan, 0.1, 0.5)))
    assert "angles" in e.rejected and all_finite(e)
    # clean afterwards
    e = est.update(t + DT, good(t + DT))
    assert e.rejected == () and e.valid


def test_stale_input_invalidates_and_recovers() -> None:
    est = Estimator()
    t = warm(est)
    held = est.last
    for k in range(1, 31):  # 0.3 s without line angles (timeout 0.1 s)
        tk = t + k * DT
        m = good(tk)
        e = est.update(tk, dataclasses.replace(m, line_angles=None))
    assert not e.valid and not e.angles_ok and e.drums_ok
    assert e.phi == pytest.approx(held.phi) and e.phi_dot == pytest.approx(held.phi_dot)
    tk += DT
    e = est.update(tk, good(tk))
    assert e.angles_ok and e.valid
    # the anemometer feeds the direction: a stale anemometer is flagged, its wind held for
    # wind_hold, then the estimate is invalid
    hold = est.params.wind_hold
    t_last_anem = tk
    phi_w = est.last.phi_w
    while tk < t_last_anem + hold - 0.05:
        tk += DT
        e = est.update(tk, dataclasses.replace(good(tk), anemometer=None))
        assert not e.anemometer_ok or tk - t_last_anem <= 1.0
    assert not e.anemometer_ok and e.valid and e.phi_w == pytest.approx(phi_w)
    for _ in range(10):
        tk += DT
        e = est.update(tk, dataclasses.replace(good(tk), anemometer=None))
    assert not e.anemometer_ok and not e.valid and all_finite(e)
    tk += DT
    assert est.update(tk, good(tk)).valid


def test_stamps_backwards_rejected() -> None:
    est = Estimator()
    t = warm(est)
    before = est.last
    old = t - 0.5
    e = est.update(t + DT, Measurements(line_angles=LineAngleSample(old, 2.0, 1.0)))
    assert "angles" in e.rejected and abs(e.phi - before.phi) < 0.01
    e = est.update(t + DT, Measurements(load_cell=LoadCellSample(t + 1.0, 10.0)))  # future
    assert "load_cell" in e.rejected
    e = est.update(t - 1.0, good(t - 1.0))  # the update time itself goes backwards
    assert e.rejected == ("t",) and not e.valid and est.rejections["t"] == 1
    e = est.update(t + 2 * DT, good(t + 2 * DT))
    assert e.valid and e.rejected == ()


def test_reset_forgets_everything() -> None:
    est = Estimator()
    warm(est)
    est.reset()
    e = est.update(0.01, Measurements())
    assert not e.valid and math.isnan(e.phi)


# ------------------------------------------------------------------------------------------
# Cost
# ------------------------------------------------------------------------------------------


def test_update_cost(steady_flight) -> None:
    truths, meas = steady_flight
    est = Estimator()
    run_estimator(est, truths[:200], meas[:200])  # warm up
    est.reset()
    t0 = time.perf_counter()
    run_estimator(est, truths, meas)
    cost = (time.perf_counter() - t0) / len(truths)
    print(f"\n[estimator] mean update cost {cost * 1e6:.1f} us ({len(truths)} updates, 100 Hz)")
