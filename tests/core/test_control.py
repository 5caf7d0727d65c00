"""Controllers, supervisor, reeling and metrics: hand-computed values, the phase machine, and
closed-loop behaviour of the in-process runner."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from kite_gu.core import control as ctl
from kite_gu.core import laws, runner
from kite_gu.core.equilibrium import steering_for_elevation
from kite_gu.core.errors import ConfigError
from kite_gu.core.estimator import Estimate
from kite_gu.core.metrics import cycle_metrics, format_table
from kite_gu.core.params import InitialState, SystemParams, replace_path
from kite_gu.core.reel_limit import ReelInTable
from kite_gu.core.reeling import Reeling, optimal_torque

PARAMS = SystemParams()
NO_FF = replace_path(PARAMS, "control.retraction.feedforward", "none")


def estimate(**kw) -> Estimate:
    """A valid estimate at rest at the left border, overridden by ``kw``."""
    base = dict(
        t=0.0,
        phi=0.5 * math.pi,
        theta=1.0,
        r=100.0,
        phi_dot=0.0,
        theta_dot=0.0,
        r_dot=0.0,
        phi_ddot=0.0,
        theta_ddot=0.0,
        r_ddot=0.0,
        gamma=0.5 * math.pi,
        gamma_r=0.5 * math.pi,
        c=0.05,
        phi_w=0.0,
        phi_w_anemometer=0.0,
        phi_w_traction=math.nan,
        wind_speed_anemometer=5.0,
        wind_speed_traction=math.nan,
        wind_speed=5.0,
        line_force=100.0,
        traction_valid=False,
        angles_ok=True,
        drums_ok=True,
        load_cell_ok=True,
        anemometer_ok=True,
        rejected=(),
        valid=True,
    )
    base.update(kw)
    return Estimate(**base)


# --------------------------------------------------------------------------- geometry helpers
def test_wrap_and_bearing_hand_computed():
    assert ctl.wrap(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert ctl.wrap(-3 * math.pi / 2) == pytest.approx(math.pi / 2)
    assert ctl.wrap(math.pi) == pytest.approx(math.pi)
    assert ctl.wrap(0.3) == 0.3
    # target straight up: gamma 0; straight towards +phi at the same elevation: pi/2
    assert ctl.bearing(0.5, 0.0, 0.8, 0.0) == pytest.approx(0.0)
    assert ctl.bearing(0.5, 0.0, 0.5, 0.2) == pytest.approx(0.5 * math.pi)
    # (theta, phi) = (0.6, 0.1) to (0.3, -0.3): atan2(-0.4 cos 0.6, -0.3)
    assert ctl.bearing(0.6, 0.1, 0.3, -0.3) == pytest.approx(math.atan2(-0.4 * math.cos(0.6), -0.3))


# --------------------------------------------------------------------------- traction guidance
def test_targets_switch_with_memory_and_turns_go_upwards():
    g = ctl.TargetGuidance()
    g.reset(phi_rel=-0.1, gamma=1.0)
    assert g.target == 1.0  # aim at P2 = phi_W + dphi
    assert not g.update(0.25, 0.3)  # inside the band: keep
    assert g.update(0.31, 0.3) and g.target == -1.0 and g.turn == -1.0
    # Heading down-right (gamma = 2.5), new target down-left (gamma_ref = -2.5): the wrapped error
    # would be +1.28 (turning down through pi); the up-loop turn keeps the negative sign.
    assert g.error(-2.5, 2.5) == pytest.approx(-5.0 + 0.0, abs=1e-12)
    # ... through gamma = 0 (heading up) the error keeps its sign
    assert g.error(-2.5, 0.0) == pytest.approx(-2.5)
    # once within 90 deg of the reference the turn is over and the error is wrapped again
    assert g.error(-2.5, -1.2) == pytest.approx(-1.3)
    assert g.turn == 0.0
    assert g.error(-2.5, 2.9) == pytest.approx(ctl.wrap(-5.4))
    # memory: passing back inside the band keeps the target
    assert not g.update(0.0, 0.3) and g.target == -1.0
    assert g.update(-0.31, 0.3) and g.target == 1.0 and g.turn == 1.0


# --------------------------------------------------------------------------- retraction laws
def _retracting(params, **kw):
    sup = ctl.Supervisor(params)
    sup.reset(ctl.RETRACTION)
    sup._started = True
    return sup, sup.update(0.0, estimate(**kw))


def _masses(r: float) -> tuple[float, float]:
    """(m_i, m_g) of the default wing and lines at line length r, by hand: three 3 mm lines of
    970 kg/m^3, a third of their mass in the inertia, half in the weight."""
    per_m = 3 * 970.0 * math.pi * 0.003**2 / 4.0
    return 2.45 + per_m * r / 3.0, 2.45 + per_m * r / 2.0


def test_measured_load_laws_hand_computed():
    m_i, m_g = _masses(100.0)
    assert m_i == pytest.approx(3.1357, abs=1e-4) and m_g == pytest.approx(3.4785, abs=1e-4)
    w = m_g * 9.81
    c_hat = laws.measured_elevation_gain(150.0, 1.0, 100.0, m_i, m_g, 2.7)
    assert c_hat == pytest.approx((150.0 + w * math.sin(1.0)) / (100.0 * m_i * 2.7))
    ff = laws.load_feedforward(150.0, 1.0, m_g, 2.7)
    assert ff == pytest.approx(-2.7 * w * math.cos(1.0) / (150.0 + w * math.sin(1.0)))
    # Proposition 1 at rest: -C_hat delta_eq = g' cos(theta) / r with g' = m_g g / m_i
    assert -c_hat * ff == pytest.approx(w / m_i * math.cos(1.0) / 100.0)
    # a slack line (negative force) counts as none; then only the weight is carried
    assert laws.load_feedforward(-5.0, 1.0, m_g, 2.7) == pytest.approx(-2.7 / math.tan(1.0))


def test_velocity_angle_law_hand_computed_and_mirrored():
    p = replace_path(PARAMS, "control.retraction.controller", "velocity_angle")
    rp = p.control.retraction
    # at the border (phi - phi_W = pi/2) the static reference is the paper's pi/2
    sup, out = _retracting(p, theta=0.9, gamma_r=1.7, line_force=150.0)
    ref = rp.k_theta * (1.0 - 0.9) + 0.5 * math.pi  # eqn:GA_Ref_Retract = 1.3208
    ff = laws.load_feedforward(150.0, 1.0, _masses(100.0)[1], 2.7)
    assert out.gamma_ref == pytest.approx(ref)
    assert out.feedforward == pytest.approx(ff)
    assert out.delta_ref == pytest.approx(ff + rp.gain * (ref - 1.7))  # eqn:VelocityAngleCtrlLaw
    assert out.mode == ctl.MODE_VELOCITY_ANGLE
    # right side: phi, gamma_r and delta change sign
    sup = ctl.Supervisor(p)
    sup.reset(ctl.RETRACTION)
    sup._started, sup.side = True, -1.0
    right = sup.update(0.0, estimate(theta=0.9, gamma_r=-1.7, phi=-0.5 * math.pi, line_force=150.0))
    assert right.delta_ref == pytest.approx(-out.delta_ref)
    # saturation of the reference: far too low -> gamma_min
    _, low = _retracting(p, theta=0.2, gamma_r=1.0)
    assert low.gamma_ref == pytest.approx(rp.gamma_min)
    # upwind of the border the static wing's orientation is the reference (eqn:beta)
    _, up = _retracting(p, theta=1.0, phi=2.2, gamma_r=2.0)
    beta = math.atan2(math.sin(2.2), math.sin(1.0) * math.cos(2.2))
    assert up.gamma_ref == pytest.approx(beta)
    border = replace_path(p, "control.retraction.velocity_angle_reference", "border")
    _, paper = _retracting(border, theta=1.0, phi=2.2, gamma_r=2.0)
    assert paper.gamma_ref == pytest.approx(0.5 * math.pi)
    # the paper's law: no feed-forward
    plain = replace_path(border, "control.retraction.velocity_angle_feedforward", "none")
    _, pl = _retracting(plain, theta=0.9, gamma_r=1.7, line_force=150.0)
    assert pl.delta_ref == pytest.approx(rp.gain * (ref - 1.7)) and pl.feedforward == 0.0


def test_elevation_law_scheduled_on_the_measured_load_hand_computed():
    kw = dict(theta=0.9, theta_dot=0.05, r=100.0, line_force=150.0)
    sup, out = _retracting(PARAMS, **kw)
    m_i, m_g = _masses(100.0)
    c_hat = (150.0 + m_g * 9.81 * math.sin(0.9)) / (100.0 * m_i * 2.7)
    k1, k2 = 0.3 / c_hat, 1.5 / c_hat  # scheduled_gains / C_hat
    ff = -2.7 * m_g * 9.81 * math.cos(1.0) / (150.0 + m_g * 9.81 * math.sin(1.0))
    assert (out.k1, out.k2) == (pytest.approx(k1), pytest.approx(k2))
    assert out.feedforward == pytest.approx(ff)
    assert out.delta_ref == pytest.approx(ff - (k1 * 0.1 + k2 * -0.05))
    # the loop gain C_hat K is the same whatever the load (the point of the schedule)
    _, strong = _retracting(PARAMS, **{**kw, "line_force": 900.0})
    c_strong = (900.0 + m_g * 9.81 * math.sin(0.9)) / (100.0 * m_i * 2.7)
    assert c_strong * strong.k1 == pytest.approx(0.3)
    # no feed-forward: the state feedback alone
    _, none = _retracting(NO_FF, **kw)
    assert none.delta_ref == pytest.approx(-(k1 * 0.1 + k2 * -0.05))
    # fixed gains: the table's -1.4, -4.6 in the printed convention
    fixed = replace_path(NO_FF, "control.retraction.elevation_gains", "fixed")
    _, fx = _retracting(fixed, **kw)
    assert (fx.k1, fx.k2) == (1.4, 4.6)
    assert fx.delta_ref == pytest.approx(-(1.4 * 0.1 + 4.6 * -0.05))
    # without a force the feed-forward is 0 and the fixed gains are used
    _, blind = _retracting(PARAMS, **{**kw, "line_force": math.nan})
    assert blind.feedforward == 0.0 and (blind.k1, blind.k2) == (1.4, 4.6)


def test_elevation_integral_takes_out_an_offset_and_does_not_wind_up():
    p = replace_path(NO_FF, "control.retraction.integral_gain", 0.05)
    lim = p.control.retraction.integral_limit
    sup = ctl.Supervisor(p)
    sup.reset(ctl.RETRACTION)
    sup._started = True
    e = estimate(theta=0.95, line_force=150.0)  # 0.05 rad low
    m_i, m_g = _masses(100.0)
    c_hat = (150.0 + m_g * 9.81 * math.sin(0.95)) / (100.0 * m_i * 2.7)
    sup.update(0.0, e)
    out = sup.update(0.01, e)
    assert out.integral == pytest.approx(-0.05 / c_hat * 0.05 * 0.01)  # -(kappa_i/C) x1 dt
    for k in range(2, 20000):
        out = sup.update(0.01 * k, e)
    assert out.integral == pytest.approx(-lim)  # bounded (anti-windup)
    # a saturated output stops the integration further into the stop
    sat = ctl.Supervisor(replace_path(p, "control.retraction.integral_limit", 5.0))
    sat.reset(ctl.RETRACTION)
    sat._started = True
    low = estimate(theta=0.3, line_force=150.0)  # far too low: delta_ref at -max_steering
    sat.update(0.0, low)
    for k in range(1, 500):
        o = sat.update(0.01 * k, low)
    assert o.delta_ref == -p.control.retraction.max_steering and o.integral == 0.0


def test_gain_conventions_give_the_same_law():
    printed = ctl.design_elevation(NO_FF)
    prop1 = ctl.design_elevation(
        replace_path(
            NO_FF,
            "control.retraction",
            dataclasses.replace(
                NO_FF.control.retraction, k_sf=(1.4, 4.6), k_sf_convention="proposition1"
            ),
        )
    )
    assert printed.k == prop1.k == (1.4, 4.6)


def test_wrong_settings_are_refused_with_the_field_named():
    with pytest.raises(ConfigError, match="min_length.*below max_length"):
        replace_path(PARAMS, "control.supervisor.min_length", 150.0)
    with pytest.raises(ConfigError, match="k_sf.*wrong sign"):
        replace_path(PARAMS, "control.retraction.k_sf", [1.4, 4.6])
    with pytest.raises(ConfigError, match="scheduled_gains"):
        replace_path(PARAMS, "control.retraction.scheduled_gains", [0.3])
    with pytest.raises(ConfigError, match="gamma_min/gamma_max"):
        replace_path(PARAMS, "control.retraction.gamma_min", 2.5)
    with pytest.raises(ConfigError, match="k_theta"):
        replace_path(PARAMS, "control.retraction.k_theta", 2.5)
    with pytest.raises(ConfigError, match="torque_min"):
        replace_path(PARAMS, "control.reeling.torque_min", 500.0)
    with pytest.raises(ConfigError, match="reel_in_margin"):
        replace_path(PARAMS, "control.reeling.reel_in_margin", 1.5)
    with pytest.raises(ConfigError, match="reeling.torque_max.*main_drum"):
        replace_path(PARAMS, "control.reeling.torque_max", 470.0).main_drum and replace_path(
            PARAMS, "main_drum.torque_max", 300.0
        )


# --------------------------------------------------------------------------- reel-in schedule
def _table(vmax=2.0, azimuths=(0.5, 1.0, 1.4, 1.8, 2.0, 2.2)):
    """A hand-made reel-in table: the same curve at every node (2 winds x 2 lengths)."""
    row = (vmax, vmax)
    az = (tuple(azimuths), tuple(azimuths))
    return ReelInTable(1.0, (4.0, 6.0), (50.0, 150.0), (row, row), (az, az))


def test_reel_in_table_interpolates_and_inverts_the_azimuth_curve():
    tb = ReelInTable(
        1.0,
        (4.0, 6.0),
        (50.0, 150.0),
        ((1.0, 1.4), (2.0, 3.0)),
        ((FRACS_AZ, FRACS_AZ), (FRACS_AZ, FRACS_AZ)),
    )
    assert tb.max_reel_in(5.0, 100.0) == pytest.approx(0.5 * (1.2 + 2.5))  # bilinear
    assert tb.max_reel_in(3.0, 100.0) == 0.0  # below the table: no static position known
    assert tb.max_reel_in(9.0, 200.0) == pytest.approx(3.0)  # held beyond the grid
    assert math.isnan(tb.max_reel_in(math.nan, 100.0))
    # static azimuth at half the maximum speed, every node the same curve: FRACS_AZ at 0.5
    assert tb.static_azimuth(4.0, 50.0, 0.5) == pytest.approx(1.4)
    # the speed whose static azimuth is 1.6 rad: between f = 0.5 (1.4) and 0.75 (1.8)
    t1 = _table()
    assert t1.speed_for_azimuth(5.0, 100.0, 1.6) == pytest.approx(2.0 * (0.5 + 0.25 * 0.5))
    assert t1.speed_for_azimuth(5.0, 100.0, 3.0) == pytest.approx(2.0)  # never reached
    assert t1.speed_for_azimuth(5.0, 100.0, 0.4) == 0.0  # past it even with the line held


FRACS_AZ = (0.5, 1.0, 1.4, 1.8, 2.0, 2.2)


def test_reel_in_speed_is_the_requested_one_capped_by_the_wind_estimate():
    sup = ctl.Supervisor(PARAMS, table=_table())
    rp = PARAMS.control.reeling  # requested 2.5 m/s, margin 0.8, azimuth limit 1.9 rad
    sup.reset(ctl.RETRACTION)
    sup._started = True
    out = sup.update(0.0, estimate(wind_speed=5.0))
    v_az = 2.0 * (0.75 + 0.15 * (1.9 - 1.8) / (2.0 - 1.8))  # f between 0.75 and 0.9
    assert out.reel_in_speed == pytest.approx(min(2.5, rp.reel_in_margin * 2.0, v_az))
    # no wind estimate: the last value holds
    assert sup.update(0.01, estimate(wind_speed=math.nan)).reel_in_speed == out.reel_in_speed
    # a slower request is flown as it is, a floor keeps the reel-in going
    slow = replace_path(PARAMS, "control.reeling.retraction_speed", -1.0)
    s2 = ctl.Supervisor(slow, table=_table())
    assert s2.update(0.0, estimate(wind_speed=5.0)).reel_in_speed == pytest.approx(1.0)
    s3 = ctl.Supervisor(PARAMS, table=_table(vmax=0.2))
    assert s3.update(0.0, estimate(wind_speed=5.0)).reel_in_speed == rp.min_reel_in_speed
    # fixed: the requested speed whatever the wind
    fixed = replace_path(PARAMS, "control.reeling.reel_in_schedule", "fixed")
    assert ctl.Supervisor(fixed).update(0.0, estimate()).reel_in_speed == 2.5


def test_reeling_flies_the_scheduled_reel_in_speed():
    reel = Reeling(PARAMS)
    for k in range(600):
        out = reel.update(0.01 * k, "retraction", -1.4, 100.0, 1.0, 1.4)
    assert out.speed_ref == pytest.approx(-1.4)
    reel.reset()
    for k in range(600):
        out = reel.update(0.01 * k, "retraction", -1.4, 100.0, 0.5, 1.4)  # overfly: half
    assert out.speed_ref == pytest.approx(-0.7)
    reel.reset()
    for k in range(600):  # none scheduled: the requested speed
        out = reel.update(0.01 * k, "retraction", -2.5, 100.0, 1.0, math.nan)
    assert out.speed_ref == pytest.approx(PARAMS.control.reeling.retraction_speed)


# --------------------------------------------------------------------------- phase machine
def test_phase_machine_switches_counts_and_goes_safe():
    p = replace_path(NO_FF, "control.supervisor.cycles", 2)
    tr = p.control.transition
    sup = ctl.Supervisor(p)
    assert sup.update(0.0, estimate(r=60.0, phi=0.0, theta=0.5, gamma=1.0)).phase == "traction"
    assert sup.update(0.01, estimate(r=150.0, phi=0.0, theta=0.5)).phase == "transition"
    # not done: elevation still far from theta_ref
    assert sup.update(0.02, estimate(r=150.0, phi=1.5, theta=0.5)).phase == "transition"
    # near theta_ref and static, but still in the power zone (below done_azimuth)
    for k in range(300):
        out = sup.update(0.03 + 0.01 * k, estimate(r=150.0, phi=0.8, theta=0.95))
    assert out.phase == "transition"
    # out of the power zone, near theta_ref, static: retraction once done_dwell has passed
    t = 3.1
    assert sup.update(t, estimate(r=150.0, phi=1.2, theta=0.95)).phase == "transition"
    t_done = t + tr.done_dwell + 0.02
    while t < t_done:
        t += 0.01
        out = sup.update(t, estimate(r=150.0, phi=1.2, theta=0.95))
    assert out.phase == "retraction"
    assert sup.update(t + 0.01, estimate(r=51.0)).phase == "retraction"
    out = sup.update(t + 0.02, estimate(r=50.0))
    assert out.phase == "traction" and out.cycle == 1 and out.mode == ctl.MODE_LAUNCH
    t += 0.03
    sup.update(t, estimate(r=150.0, phi=0.0, theta=0.5))
    # the transition times out after control.transition.timeout
    t_out = t + tr.timeout + 0.01
    assert sup.update(t_out, estimate(r=150.0, phi=0.5, theta=0.5)).phase == "retraction"
    assert sup.update(t_out + 1.0, estimate(r=50.0)).phase == "done"
    # invalid estimates: after estimate_timeout the supervisor goes safe; without the line
    # angles with neutral steering, with them (a drum dropout) steering towards the park point
    bad = estimate(valid=False, angles_ok=False)
    t = t_out + 1.1
    assert sup.update(t, bad).phase == "done"
    out = sup.update(t + p.control.supervisor.estimate_timeout, bad)
    assert out.phase == "safe" and out.delta_ref == 0.0 and out.mode == ctl.MODE_NEUTRAL
    park = sup.update(t + 0.9, estimate(valid=False, angles_ok=True, theta=0.5, gamma=1.0))
    assert park.phase == "safe" and park.mode == ctl.MODE_PARK
    assert park.target_theta == p.control.supervisor.safe_elevation
    g_ref = ctl.bearing(0.5, 0.5 * math.pi, p.control.supervisor.safe_elevation, 0.0)
    assert park.gamma_ref == pytest.approx(g_ref)
    assert park.delta_ref == pytest.approx(
        max(-1.0, min(1.0, p.control.traction.launch_gain * ctl.wrap(g_ref - 1.0)))
    )
    assert sup.update(t + 1.0, estimate()).phase == "done"  # resumes where it was


def test_hand_over_waits_for_a_static_wing_not_a_noisy_rate():
    """The tangential speed is low-passed over done_dwell: rate noise of a long line does not
    keep a static wing from being handed over, a wing in motion is not handed over."""
    p = NO_OP
    tr = p.control.transition
    rng = np.random.default_rng(1)
    sup = ctl.Supervisor(p)
    sup.reset(ctl.TRANSITION)
    sup._started = True
    phases = []
    for k in range(int(3 * tr.done_dwell / 0.01)):
        # 0.03 rad/s of white noise on each rate: 4.5 m/s at 150 m, zero mean
        e = estimate(
            r=150.0, phi=1.3, theta=1.0, theta_dot=rng.normal(0, 0.03), phi_dot=rng.normal(0, 0.03)
        )
        phases.append(sup.update(0.01 * k, e).phase)
    assert phases[-1] == "retraction"
    moving = ctl.Supervisor(p)
    moving.reset(ctl.TRANSITION)
    moving._started = True
    for k in range(int(3 * tr.done_dwell / 0.01)):
        out = moving.update(0.01 * k, estimate(r=150.0, phi=1.3, theta=1.0, phi_dot=0.04))
    assert out.phase == "transition"  # 0.04 rad/s at 150 m, cos(1): 3.2 m/s


def test_low_elevation_recovery_steers_up_and_releases_with_hysteresis():
    sup = ctl.Supervisor(NO_FF)
    out = sup.update(0.0, estimate(r=80.0, phi=0.0, theta=0.1, gamma=2.0))
    assert out.mode == ctl.MODE_RECOVER_LOW and out.gamma_ref == 0.0
    assert out.delta_ref < 0.0  # turn from gamma = 2 towards 0
    assert sup.update(0.1, estimate(r=80.0, phi=0.0, theta=0.2, gamma=1.0)).mode == (
        ctl.MODE_RECOVER_LOW
    )
    # released; downwind (phi = phi_W), so the launch gain has given way to the eights'
    assert sup.update(0.2, estimate(r=80.0, phi=0.0, theta=0.3, gamma=0.0)).mode == (
        ctl.MODE_FIGURE_EIGHT
    )


# --------------------------------------------------------------------------- traction
def _traction_sup(params):
    sup = ctl.Supervisor(params)
    sup.launch = False
    return sup


def test_traction_gain_rises_in_light_wind_as_sqrt_of_the_load():
    tp = PARAMS.control.traction  # gain 0.224, reference 600 N
    m_i, m_g = _masses(100.0)
    e = dict(r=100.0, phi=0.0, theta=0.5, gamma=1.0)
    load = 100.0 + m_g * 9.81 * math.sin(0.5)
    sup = _traction_sup(PARAMS)
    out = sup.update(0.0, estimate(**e, line_force=100.0))
    scale = math.sqrt(tp.gain_reference_force / load)
    assert out.delta_ref == pytest.approx(tp.gain * scale * out.error)
    strong = _traction_sup(PARAMS).update(0.0, estimate(**e, line_force=900.0))
    assert strong.delta_ref == pytest.approx(tp.gain * strong.error)
    tiny = _traction_sup(PARAMS).update(0.0, estimate(**e, line_force=0.0))
    assert tiny.delta_ref == pytest.approx(max(-1.0, tp.gain * tp.max_gain_scale * tiny.error))


def test_traction_targets_rise_when_the_eights_sag_or_the_drum_is_at_its_power_limit():
    tp = PARAMS.control.traction
    base = tp.target_elevation + tp.target_elevation_slope * (100.0 - 50.0)
    sup = _traction_sup(PARAMS)
    out = sup.update(0.0, estimate(r=100.0, phi=0.0, theta=0.5, line_force=500.0, r_dot=1.0))
    assert out.target_theta == pytest.approx(base)
    # 0.1 rad below the floor for 1 s: the target rises by floor_raise_gain * 0.1 * 1 s
    t = 0.0
    for _ in range(100):
        t += 0.01
        out = sup.update(
            t,
            estimate(r=100.0, phi=0.0, theta=tp.elevation_floor - 0.1, line_force=500.0, r_dot=1.0),
        )
    assert out.target_theta == pytest.approx(base + tp.floor_raise_gain * 0.1 * 1.0, rel=1e-6)
    # the drum at twice its power limit for 1 s: + power_raise_rate * (2/0.9 - 1) * 1 s
    sup = _traction_sup(PARAMS)
    f = 2.0 * PARAMS.main_drum.power_max / 4.0  # 4 m/s reel-out
    for k in range(101):
        out = sup.update(0.01 * k, estimate(r=100.0, phi=0.0, theta=0.5, line_force=f, r_dot=4.0))
    excess = (2.0 - tp.power_limit_fraction) / tp.power_limit_fraction
    assert out.target_theta - base == pytest.approx(tp.power_raise_rate * excess * 1.0, rel=1e-6)


def test_gravity_compensation_is_the_load_feedforward_times_sin_gamma():
    p = replace_path(PARAMS, "control.traction.gravity_compensation", "load")
    m_i, m_g = _masses(100.0)
    out = _traction_sup(p).update(
        0.0, estimate(r=100.0, phi=0.0, theta=0.5, gamma=0.5 * math.pi, line_force=700.0)
    )
    ff = laws.load_feedforward(700.0, 0.5, m_g, 2.7)
    assert out.feedforward == pytest.approx(ff)
    plain = _traction_sup(PARAMS).update(
        0.0, estimate(r=100.0, phi=0.0, theta=0.5, gamma=0.5 * math.pi, line_force=700.0)
    )
    assert out.delta_ref == pytest.approx(plain.delta_ref + ff)


# --------------------------------------------------------------------------- transition
NO_OP = replace_path(NO_FF, "control.transition.operating_point", "none")


def _transition(params, table=None, **kw):
    sup = ctl.Supervisor(params, table=table)
    sup.reset(ctl.TRANSITION)
    sup._started = True
    return sup, sup.update(0.0, estimate(**kw))


def test_transition_reel_in_follows_the_azimuth_on_the_wings_side():
    tr = NO_OP.control.transition
    a0, a1 = tr.reel_in_start_azimuth, tr.reel_in_full_azimuth  # 0.3, 1.4 rad
    sup, out = _transition(NO_OP, r=150.0, phi=0.2, theta=0.5)
    assert out.phase == "transition" and out.reel_in_scale == 0.0  # line held up to a0
    assert sup.update(0.01, estimate(r=150.0, phi=0.9, theta=0.5)).reel_in_scale == (
        pytest.approx((0.9 - a0) / (a1 - a0))  # 0.6 / 1.1 of the way up the ramp
    )
    assert sup.update(0.02, estimate(r=150.0, phi=1.52, theta=0.5)).reel_in_scale == 1.0
    # right side: the same angle from the wind on that side
    sup.side = -1.0
    assert sup.update(0.03, estimate(r=150.0, phi=-0.9, theta=0.5)).reel_in_scale == (
        pytest.approx((0.9 - a0) / (a1 - a0))
    )
    # ... and the left side's angle counts as inside the window
    assert sup.update(0.04, estimate(r=150.0, phi=0.9, theta=0.5)).reel_in_scale == 0.0


def test_transition_steers_on_the_regularized_velocity_angle():
    tr = NO_OP.control.transition
    kw = dict(r=150.0, phi=1.0, theta=0.8, gamma=-2.0, gamma_r=1.2)
    _, out = _transition(NO_OP, **kw)
    # target at theta_ref, target_lead (0.3 rad) ahead of the wing: phi_W + 1.3
    assert out.target_phi == pytest.approx(1.0 + tr.target_lead)
    g_ref = ctl.bearing(0.8, 1.0, 1.0, 1.0 + tr.target_lead)
    assert out.gamma_ref == pytest.approx(g_ref)
    assert out.delta_ref == pytest.approx(tr.gain * (g_ref - 1.2))
    # with feedback gamma the same state gives the (saturated) turn from gamma = -2
    p = replace_path(NO_OP, "control.transition.feedback", "gamma")
    _, out_g = _transition(p, **kw)
    assert out_g.delta_ref == pytest.approx(min(1.0, tr.gain * ctl.wrap(g_ref + 2.0)))
    # the lead never takes the target past the border; without a lead the target is there
    _, near = _transition(NO_OP, **{**kw, "phi": 1.4})
    assert near.target_phi == pytest.approx(0.5 * math.pi)
    p0 = replace_path(NO_OP, "control.transition.target_lead", 0.0)
    _, fixed = _transition(p0, **kw)
    assert fixed.target_phi == pytest.approx(0.5 * math.pi)
    # right side: mirrored
    sup = ctl.Supervisor(NO_OP)
    sup.reset(ctl.TRANSITION)
    sup._started, sup.side = True, -1.0
    right = sup.update(0.0, estimate(**{**kw, "phi": -1.0, "gamma_r": -1.2}))
    assert right.target_phi == pytest.approx(-1.0 - tr.target_lead)
    assert right.delta_ref == pytest.approx(-out.delta_ref)


def test_operating_point_moves_the_transition_in_when_it_lies_nearer_the_wind():
    tr = NO_FF.control.transition
    # every node: static at 1.1 rad from the wind at the scheduled speed (a slow reel-in)
    near = ReelInTable(1.0, (4.0, 6.0), (50.0, 150.0), ((2.0, 2.0),) * 2, (((1.1,) * 6,) * 2,) * 2)
    sup = ctl.Supervisor(NO_FF, table=near)
    sup._reel_in_speed = 1.0
    target, a0, a1, done = sup._border(100.0, 5.0)
    assert target == pytest.approx(1.1) and a1 == pytest.approx(1.1)
    assert done == pytest.approx(min(tr.done_azimuth, 1.1 - tr.done_margin))
    assert a0 == pytest.approx(min(tr.reel_in_start_azimuth, 0.55))
    # an operating point beyond the border moves the target out to it, at most to the
    # schedule's azimuth limit (1.9 rad); ramp and hand-over stay
    far = ReelInTable(1.0, (4.0, 6.0), (50.0, 150.0), ((2.0, 2.0),) * 2, (((2.0,) * 6,) * 2,) * 2)
    sup = ctl.Supervisor(NO_FF, table=far)
    sup._reel_in_speed = 1.0
    assert sup._border(100.0, 5.0) == (
        NO_FF.control.reeling.max_static_azimuth,
        tr.reel_in_start_azimuth,
        tr.reel_in_full_azimuth,
        tr.done_azimuth,
    )
    mid = ReelInTable(1.0, (4.0, 6.0), (50.0, 150.0), ((2.0, 2.0),) * 2, (((1.7,) * 6,) * 2,) * 2)
    sup = ctl.Supervisor(NO_FF, table=mid)
    sup._reel_in_speed = 1.0
    assert sup._border(100.0, 5.0)[0] == pytest.approx(1.7)
    # without a wind estimate: the angles as given
    assert sup._border(100.0, math.nan)[0] == tr.target_azimuth


def test_transition_ramp_limits_are_checked():
    with pytest.raises(ConfigError, match="reel_in_start_azimuth.*below reel_in_full_azimuth"):
        replace_path(PARAMS, "control.transition.reel_in_start_azimuth", 1.6)


def test_velocity_angle_law_can_command_the_roll_that_holds_a_low_wing():
    """At rest the regularized velocity angle is the wing's orientation; the climb command is
    capped by gamma_min. It must reach the steering that holds the wing static (equilibrium
    solver): with the old cap pi/2 - 0.8 it did not, and the wing sank at slow reel-in."""
    p = replace_path(NO_FF, "control.retraction.controller", "velocity_angle")
    p = replace_path(p, "control.retraction.velocity_angle_feedforward", "none")
    p = replace_path(p, "control.retraction.velocity_angle_reference", "border")
    for theta, r_dot in ((0.3, -0.5), (0.5, -0.5), (0.5, -1.0), (0.7, -1.0), (0.5, -1.5)):
        eq = steering_for_elevation(p, theta, 150.0, r_dot, 5.0)
        rel = eq.phi  # phi_W = 0
        g_rest = math.atan2(math.sin(rel), math.sin(theta) * math.cos(rel))  # eqn:Gamma_reg
        _, low = _retracting(p, theta=0.2, phi=rel, gamma_r=g_rest, r=150.0)
        assert low.gamma_ref == pytest.approx(p.control.retraction.gamma_min)
        assert low.delta_ref < eq.delta, (theta, r_dot, low.delta_ref, eq.delta)
    old = replace_path(p, "control.retraction.gamma_min", 0.5 * math.pi - 0.8)
    eq = steering_for_elevation(p, 0.5, 150.0, -0.5, 5.0)
    g_rest = math.atan2(math.sin(eq.phi), math.sin(0.5) * math.cos(eq.phi))
    _, low = _retracting(old, theta=0.2, phi=eq.phi, gamma_r=g_rest, r=150.0)
    assert low.delta_ref > eq.delta  # the old cap cannot hold it


# --------------------------------------------------------------------------- reeling
def test_transition_speed_moves_with_the_supervisors_ramp():
    reel = Reeling(PARAMS)
    rp = PARAMS.control.reeling
    reel.update(0.0, "transition", 0.0, 300.0, 0.0)
    assert reel.speed_ref == pytest.approx(rp.transition_speed)  # 0: the line held
    # half-way up the ramp: towards transition_speed + 0.5 (retraction - transition) = -1.25
    # (no speed scheduled: the requested retraction speed)
    target = rp.transition_speed + 0.5 * (rp.retraction_speed - rp.transition_speed)
    for k in range(1, 400):
        out = reel.update(0.01 * k, "transition", 0.0, 300.0, 0.5)
    assert out.speed_ref == pytest.approx(target)
    assert out.mode == "transition_speed"
    # the speed reference moves at the set acceleration, not in a jump
    out = reel.update(4.0, "transition", 0.0, 300.0, 1.0)
    assert out.speed_ref == pytest.approx(target - rp.acceleration * 0.01)


# --------------------------------------------------------------------------- reeling
def test_traction_torque_is_eqn_t_mot_opt_within_bounds():
    reel = Reeling(PARAMS)
    rp = PARAMS.control.reeling
    ccal = PARAMS.estimator.traction_coefficient()
    assert reel.ccal == pytest.approx(ccal)
    out = reel.update(0.0, "traction", 1.5, 500.0)
    assert out.torque == pytest.approx(4 * ccal * 0.16 * 1.5**2)  # eqn:T_mot_opt
    assert optimal_torque(ccal, 0.16, -1.0) == 0.0
    reel.reset()
    assert reel.update(0.0, "traction", 0.0, 10.0).torque == rp.torque_min
    reel.reset()
    assert reel.update(0.0, "traction", 10.0, 3000.0).torque == rp.torque_max


def test_hand_over_is_rate_limited_and_speed_ramps():
    reel = Reeling(PARAMS)
    rp = PARAMS.control.reeling
    reel.update(0.0, "traction", 1.5, 500.0)
    t0 = reel.torque
    out = reel.update(0.01, "retraction", 1.5, 500.0)
    # the speed reference moves by acceleration * dt; the torque by at most torque_rate * dt
    assert out.speed_ref == pytest.approx(1.5 - rp.acceleration * 0.01)
    assert abs(out.torque - t0) <= rp.torque_rate * 0.01 + 1e-9
    for k in range(2, 2000):
        out = reel.update(0.01 * k, "retraction", -2.5, 100.0)
    assert out.speed_ref == pytest.approx(rp.retraction_speed)
    # at the reference speed the speed loop gives the force feed-forward
    assert out.torque == pytest.approx(0.16 * 100.0)
    held = reel.update(20.0, "retraction", math.nan, 100.0)
    assert held.torque == out.torque and held.mode == "hold_last"


def test_overfly_slow_down_gives_way_as_the_line_slackens():
    reel = Reeling(PARAMS)
    rp = PARAMS.control.reeling
    f_rel = rp.overfly_release_force  # 60 N

    def settle(scale, force):
        reel.reset()
        for k in range(600):
            out = reel.update(0.01 * k, "retraction", -1.0, force, scale)
        return out.speed_ref

    # loaded line: the supervisor's scale as given
    assert settle(0.5, 2 * f_rel) == pytest.approx(0.5 * rp.retraction_speed)
    # half the release force: half of the slow-down is released, 0.5 + 0.5 * 0.5 = 0.75
    assert settle(0.5, 0.5 * f_rel) == pytest.approx(0.75 * rp.retraction_speed)
    # slack line: the set reel-in speed
    assert settle(0.5, 0.0) == pytest.approx(rp.retraction_speed)
    # no slow-down asked: nothing to release
    assert settle(1.0, 0.0) == pytest.approx(rp.retraction_speed)


# --------------------------------------------------------------------------- metrics
def test_cycle_metrics_hand_computed():
    t = np.arange(0.0, 20.0, 0.5)
    phase = np.where(t < 10, "traction", np.where(t < 12, "transition", "retraction"))
    power = np.where(phase == "traction", 1000.0, np.where(phase == "transition", 0.0, -500.0))
    force = np.where(phase == "traction", 600.0, 200.0)
    theta = np.where(phase == "retraction", 0.9, 0.4)
    c = cycle_metrics(t, phase, theta, np.zeros_like(t), 100 + t, force, power, 1.0, 0.0)
    assert len(c) == 1
    m = c[0]
    assert not m.complete  # the data ends within the retraction
    assert m.traction_duration == pytest.approx(10.0)
    assert m.traction_energy == pytest.approx(10_000.0 - 0.25 * 1000.0)  # trapezoid at the end
    assert m.retraction_tracking_error == pytest.approx(0.1)
    assert m.traction_mean_force == 600.0 and m.retraction_mean_force == 200.0
    assert m.net_energy == pytest.approx(float(np.sum(0.5 * (power[1:] + power[:-1]) * 0.5)))
    assert "*" in format_table(c)


def test_the_last_cycle_ends_where_done_begins_whatever_the_tail():
    """A graph run goes on for a moment after 'done' until it is stopped: the metrics of its
    cycles do not depend on how long."""
    t = np.arange(0.0, 30.0, 0.5)
    phase = np.where(t < 10, "traction", np.where(t < 20, "retraction", "done"))
    power = np.where(phase == "traction", 1000.0, np.where(phase == "retraction", -500.0, 77.0))
    args = (np.full_like(t, 0.5), np.zeros_like(t), 100 + t, np.full_like(t, 300.0), power)
    short = cycle_metrics(t[:41], phase[:41], *(a[:41] for a in args), 1.0, 0.0)
    long = cycle_metrics(t, phase, *args, 1.0, 0.0)
    assert short == long and len(long) == 1 and long[0].complete
    assert long[0].end == 20.0  # the first 'done' sample joins the integral, as a next cycle's
    assert long[0].mean_power == pytest.approx(long[0].net_energy / 20.0)


# --------------------------------------------------------------------------- closed loop
@pytest.fixture(scope="module", params=["elevation", "velocity_angle"])
def three_cycles(request):
    p = replace_path(PARAMS, "control.retraction.controller", request.param)
    return request.param, runner.run(p, duration=900.0)


@pytest.mark.slow
def test_three_full_cycles_fly(three_cycles):
    name, res = three_cycles
    assert res.ended == "cycles", res.ended
    assert [c.complete for c in res.cycles] == [True, True, True]
    for c in res.cycles:
        assert c.net_energy > 0.0, (name, c)
        assert c.retraction_tracking_error < 0.2, (name, c)
        assert c.min_elevation > 0.1, (name, c)
        assert c.max_azimuth_from_wind > 0.5 * math.pi  # the wing passes the GU upwind
    s = res.series
    assert np.all(s["force"] >= 0.0)


@pytest.mark.slow
def test_retraction_starts_at_the_border_and_the_force_drops(three_cycles):
    """The transition ends by its done condition (not the timeout) with the wing at the border,
    so the retraction controller starts near its operating point, and the line force in
    retraction is at most half of that in traction (the paper's experiments: a factor 2-3)."""
    name, res = three_cycles
    tr = res.params.control.transition
    s = res.series
    rel = np.abs(np.remainder(s["phi"] - s["phi_w"] + math.pi, 2 * math.pi) - math.pi)
    starts = np.flatnonzero(np.diff((res.phase_names() == "retraction").astype(int)) == 1) + 1
    assert len(starts) == 3
    for c, i in zip(res.cycles, starts, strict=True):
        assert c.transition_duration < tr.timeout, (name, c)
        assert rel[i] > tr.done_azimuth - 0.1, (name, rel[i])
        assert c.retraction_mean_force <= 0.5 * c.traction_mean_force, (name, c)


@pytest.mark.slow
def test_figure_eights_are_up_loops(three_cycles):
    """At the turning points of the figure-eights (phi_dot changes sign) the wing heads up."""
    _, res = three_cycles
    s = res.series
    trac = res.phase_names() == "traction"
    trac &= s["t"] > 10.0  # after the first dive from the launch
    pd = np.gradient(s["phi"], s["t"])
    turns = np.flatnonzero(trac[1:] & trac[:-1] & (np.sign(pd[1:]) != np.sign(pd[:-1])))
    assert len(turns) > 20
    up = np.gradient(s["theta"], s["t"])[turns] > 0.0
    assert up.mean() > 0.9, up.mean()


@pytest.mark.slow
def test_elevation_controller_returns_a_perturbed_wing_to_the_border():
    """Closed loop at the border (issue 2's open-loop equilibrium is unstable, see
    docs/model.md): started 0.1 rad above theta_ref, reeling in at 1.5 m/s (the calibrated
    wing's maximum at W0 = 5 m/s is 1.8-2.0 m/s), theta returns to theta_ref."""
    eq = steering_for_elevation(PARAMS, 1.0, 140.0, -1.5, 5.0)
    init = InitialState(theta=1.1, phi=eq.phi, r=140.0, r_dot=-1.5, delta=eq.delta)
    res = runner.run(PARAMS, duration=25.0, initial=init, phase="retraction")
    assert res.ended == "duration"
    th = res.series["theta"]
    late = res.series["t"] > 15.0
    assert abs(th[0] - 1.1) < 0.02
    assert np.max(np.abs(th[late] - 1.0)) < 0.05


def test_nan_estimates_give_the_neutral_command_not_an_exception():
    for field in ("phi", "theta", "r", "gamma", "gamma_r", "theta_dot", "phi_w"):
        sup = ctl.Supervisor(NO_FF)
        out = sup.update(0.0, estimate(**{field: math.nan}))
        assert out.delta_ref == 0.0 and out.mode == ctl.MODE_NEUTRAL, field
