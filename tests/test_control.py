"""Controllers, supervisor, reeling and metrics: hand-computed values, the phase machine, and
closed-loop behaviour of the in-process runner."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from kite_gu.core import control as ctl
from kite_gu.core import runner
from kite_gu.core.equilibrium import steering_for_elevation
from kite_gu.core.errors import ConfigError
from kite_gu.core.estimator import Estimate
from kite_gu.core.metrics import cycle_metrics, format_table
from kite_gu.core.params import InitialState, SystemParams, replace_path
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


def test_velocity_angle_law_hand_computed_and_mirrored():
    p = replace_path(PARAMS, "control.retraction.controller", "velocity_angle")
    rp = p.control.retraction
    _, out = _retracting(p, theta=0.9, gamma_r=1.7)
    ref = rp.k_theta * (1.0 - 0.9) + 0.5 * math.pi  # eqn:GA_Ref_Retract = 1.3208
    assert out.gamma_ref == pytest.approx(ref)
    assert out.delta_ref == pytest.approx(rp.gain * (ref - 1.7))  # eqn:VelocityAngleCtrlLaw
    assert out.mode == ctl.MODE_VELOCITY_ANGLE
    # right side: phi, gamma_r and delta change sign
    sup = ctl.Supervisor(p)
    sup.reset(ctl.RETRACTION)
    sup._started, sup.side = True, -1.0
    right = sup.update(0.0, estimate(theta=0.9, gamma_r=-1.7, phi=-0.5 * math.pi))
    assert right.delta_ref == pytest.approx(-out.delta_ref)
    # saturation of the reference: far too low -> gamma_min
    _, low = _retracting(p, theta=0.2, gamma_r=1.0)
    assert low.gamma_ref == pytest.approx(rp.gamma_min)


def test_elevation_law_hand_computed():
    sup, out = _retracting(PARAMS, theta=0.9, theta_dot=0.05, r=100.0)
    ff = sup.design.feedforward(100.0)
    k1, k2 = 1.4, 4.6  # the table's -1.4, -4.6 in the printed convention
    assert sup.design.k == (k1, k2)
    assert out.delta_ref == pytest.approx(ff - (k1 * 0.1 + k2 * -0.05))
    assert out.feedforward == pytest.approx(ff)
    # the feed-forward is the equilibrium steering at the design point
    eq = steering_for_elevation(PARAMS, 1.0, 100.0, -2.5, 5.0)
    assert ff == pytest.approx(eq.delta, abs=2e-3)
    _, none = _retracting(NO_FF, theta=0.9, theta_dot=0.05, r=100.0)
    assert none.delta_ref == pytest.approx(-(k1 * 0.1 + k2 * -0.05))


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


def test_lq_design_uses_the_models_gain_and_comes_out_near_the_paper():
    d = ctl.design_elevation(replace_path(NO_FF, "control.retraction.gain_source", "lq"))
    assert 0.05 < d.c_theta < 0.3
    assert d.k[0] > 0 and d.k[1] > 0
    assert 1.0 < d.k[0] < 3.0 and 3.0 < d.k[1] < 10.0


def test_wrong_settings_are_refused_with_the_field_named():
    with pytest.raises(ConfigError, match="min_length.*below max_length"):
        replace_path(PARAMS, "control.supervisor.min_length", 150.0)
    with pytest.raises(ConfigError, match="k_sf.*wrong sign"):
        replace_path(PARAMS, "control.retraction.k_sf", [1.4, 4.6])
    with pytest.raises(ConfigError, match="gamma_min/gamma_max"):
        replace_path(PARAMS, "control.retraction.gamma_min", 2.5)
    with pytest.raises(ConfigError, match="k_theta"):
        replace_path(PARAMS, "control.retraction.k_theta", 2.5)
    with pytest.raises(ConfigError, match="torque_min"):
        replace_path(PARAMS, "control.reeling.torque_min", 500.0)
    with pytest.raises(ConfigError, match="reeling.torque_max.*main_drum"):
        replace_path(PARAMS, "control.reeling.torque_max", 470.0).main_drum and replace_path(
            PARAMS, "main_drum.torque_max", 300.0
        )


def test_no_equilibrium_for_the_feedforward_is_refused_at_start():
    p = replace_path(PARAMS, "control.retraction.design_reel_speed", -6.0)
    with pytest.raises(ConfigError, match="feedforward.*no static position"):
        ctl.Supervisor(p)


# --------------------------------------------------------------------------- phase machine
def test_phase_machine_switches_counts_and_goes_safe():
    p = replace_path(NO_FF, "control.supervisor.cycles", 2)
    sup = ctl.Supervisor(p)
    assert sup.update(0.0, estimate(r=60.0, phi=0.0, theta=0.5, gamma=1.0)).phase == "traction"
    assert sup.update(0.01, estimate(r=150.0, phi=0.0, theta=0.5)).phase == "transition"
    # not done: elevation still far from theta_ref
    assert sup.update(0.02, estimate(r=150.0, phi=1.5, theta=0.5)).phase == "transition"
    # near theta_ref and slow, but not yet at the border (done_azimuth 1.45 rad)
    assert sup.update(0.025, estimate(r=150.0, phi=1.4, theta=0.95)).phase == "transition"
    # at the border, near theta_ref, slow: retraction
    assert sup.update(0.03, estimate(r=150.0, phi=1.5, theta=0.95)).phase == "retraction"
    assert sup.update(0.04, estimate(r=51.0)).phase == "retraction"
    out = sup.update(0.05, estimate(r=50.0))
    assert out.phase == "traction" and out.cycle == 1 and out.mode == ctl.MODE_LAUNCH
    sup.update(0.06, estimate(r=150.0, phi=0.0, theta=0.5))
    # the transition times out after control.transition.timeout
    t_out = 0.06 + p.control.transition.timeout + 0.01
    assert sup.update(t_out, estimate(r=150.0, phi=0.5, theta=0.5)).phase == "retraction"
    assert sup.update(t_out + 1.0, estimate(r=50.0)).phase == "done"
    # invalid estimates: after estimate_timeout the supervisor goes safe with neutral steering
    bad = estimate(valid=False)
    t = t_out + 1.1
    assert sup.update(t, bad).phase == "done"
    out = sup.update(t + p.control.supervisor.estimate_timeout, bad)
    assert out.phase == "safe" and out.delta_ref == 0.0 and out.mode == ctl.MODE_NEUTRAL
    assert sup.update(t + 1.0, estimate()).phase == "done"  # resumes where it was


def test_low_elevation_recovery_steers_up_and_releases_with_hysteresis():
    sup = ctl.Supervisor(NO_FF)
    out = sup.update(0.0, estimate(r=80.0, phi=0.0, theta=0.1, gamma=2.0))
    assert out.mode == ctl.MODE_RECOVER_LOW and out.gamma_ref == 0.0
    assert out.delta_ref < 0.0  # turn from gamma = 2 towards 0
    assert sup.update(0.1, estimate(r=80.0, phi=0.0, theta=0.2, gamma=1.0)).mode == (
        ctl.MODE_RECOVER_LOW
    )
    assert sup.update(0.2, estimate(r=80.0, phi=0.0, theta=0.3, gamma=0.0)).mode == (
        ctl.MODE_FIGURE_EIGHT
    )


# --------------------------------------------------------------------------- transition
NO_OP = replace_path(NO_FF, "control.transition.operating_point", "none")


def _transition(params, design=None, **kw):
    sup = ctl.Supervisor(params, design)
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
    base = ctl.design_elevation(NO_OP)
    assert base.op_lengths == () and math.isnan(base.operating_azimuth(100.0))
    # a hand-made design: the static wing at theta_ref sits 1.0 rad from the wind at 50 m and
    # 1.2 rad at 150 m (as with a slow reel-in)
    d = dataclasses.replace(base, op_lengths=(50.0, 150.0), op_azimuths=(1.0, 1.2))
    assert d.operating_azimuth(100.0) == pytest.approx(1.1)
    assert d.operating_azimuth(200.0) == pytest.approx(1.2)  # held beyond the points
    sup = ctl.Supervisor(NO_FF, d)
    tr = NO_FF.control.transition
    target, a0, a1, done = sup._border(100.0)
    assert target == pytest.approx(1.1) and a1 == pytest.approx(1.1)
    assert done == pytest.approx(1.1 - tr.done_margin)
    assert a0 == pytest.approx(min(tr.reel_in_start_azimuth, 0.55))
    # an operating point beyond the border changes nothing
    far = dataclasses.replace(base, op_lengths=(50.0, 150.0), op_azimuths=(2.0, 2.0))
    assert ctl.Supervisor(NO_FF, far)._border(100.0) == (
        tr.target_azimuth,
        tr.reel_in_start_azimuth,
        tr.reel_in_full_azimuth,
        tr.done_azimuth,
    )
    # the paper's design point (W0 = 5 m/s, reel-in 2.5 m/s): static wing upwind of the border
    op = ctl.design_elevation(PARAMS).operating_azimuth(150.0)
    eq = steering_for_elevation(PARAMS, 1.0, 150.0, -2.5, 5.0)
    assert op == pytest.approx(eq.phi) and op > 0.5 * math.pi


def test_transition_ramp_limits_are_checked():
    with pytest.raises(ConfigError, match="reel_in_start_azimuth.*below reel_in_full_azimuth"):
        replace_path(PARAMS, "control.transition.reel_in_start_azimuth", 1.6)


def test_velocity_angle_law_can_command_the_roll_that_holds_a_low_wing():
    """At rest the regularized velocity angle is the wing's orientation; the climb command is
    capped by gamma_min. It must reach the steering that holds the wing static (equilibrium
    solver): with the old cap pi/2 - 0.8 it did not, and the wing sank at slow reel-in."""
    p = replace_path(NO_FF, "control.retraction.controller", "velocity_angle")
    for theta, r_dot in ((0.3, -0.5), (0.5, -0.5), (0.5, -1.0), (0.7, -1.0), (0.5, -2.5)):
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
    docs/model.md): started 0.1 rad above theta_ref, reeling in, theta returns to theta_ref."""
    eq = steering_for_elevation(PARAMS, 1.0, 140.0, -2.5, 5.0)
    init = InitialState(theta=1.1, phi=eq.phi, r=140.0, r_dot=-2.5, delta=eq.delta)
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
