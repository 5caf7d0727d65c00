"""estimator_node, controller_node and reeling_node alone, as real processes over DDS, with
scripted inputs (good and bad)."""

from __future__ import annotations

import math
import signal

import pytest
import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosutil import NodeProcess, spin_until
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from kite_gu.core.params import SystemParams
from kite_gu.core.reeling import optimal_torque
from kite_gu.ros import interface as itf

pytestmark = pytest.mark.integration


@pytest.fixture()
def ros(ros_env):
    rclpy.init()
    node = Node("test_driver", parameter_overrides=[Parameter("use_sim_time", value=False)])
    yield node, ros_env
    node.destroy_node()
    rclpy.shutdown()


def _sensors(node: Node):
    pubs = {
        "angles": node.create_publisher(JointState, itf.LINE_ANGLES, itf.STREAM_QOS),
        "drums": node.create_publisher(JointState, itf.DRUMS, itf.STREAM_QOS),
        "wind": node.create_publisher(Vector3Stamped, itf.WIND, itf.STREAM_QOS),
    }
    return pubs


def _send_step(pubs, t: float, phi: float, theta: float, length: float, speed: float, force):
    pubs["angles"].publish(itf.joint_state(t, itf.LINE_ANGLE_NAMES, [phi, theta]))
    pubs["drums"].publish(
        itf.joint_state(
            t,
            itf.DRUM_NAMES,
            [length, length, length],
            [speed, speed, speed],
            [force, math.nan, math.nan],
        )
    )
    w = Vector3Stamped()
    w.header.stamp = itf.to_time(t)
    w.vector.x = 5.0
    pubs["wind"].publish(w)


@pytest.mark.slow  # two node processes one after the other, about 15 s
def test_a_best_effort_driver_drives_the_estimator_through_the_qos_overrides(ros):
    """A hardware driver publishing with the sensor-data QoS (best effort) never matches the
    estimator's reliable subscriptions; with the standard override parameters it does."""
    from rclpy.qos import qos_profile_sensor_data

    node, env = ros
    got = []
    node.create_subscription(JointState, itf.ESTIMATE, got.append, itf.STREAM_QOS)
    pubs = {
        "angles": node.create_publisher(JointState, itf.LINE_ANGLES, qos_profile_sensor_data),
        "drums": node.create_publisher(JointState, itf.DRUMS, qos_profile_sensor_data),
        "wind": node.create_publisher(Vector3Stamped, itf.WIND, qos_profile_sensor_data),
    }
    plain = NodeProcess("estimator_node", [], env)
    try:
        # the reliable subscriptions exist but never match the best-effort publishers
        assert spin_until(node, lambda: node.count_subscribers(itf.DRUMS) > 0, 15.0)
        spin_until(node, lambda: False, 1.0)
        assert pubs["drums"].get_subscription_count() == 0
    finally:
        plain.stop()
    assert spin_until(node, lambda: node.count_subscribers(itf.DRUMS) == 0, 15.0)
    args = []
    for topic in (itf.LINE_ANGLES, itf.DRUMS, itf.WIND):
        args += ["-p", f"qos_overrides.{topic}.subscription.reliability:=best_effort"]
    proc = NodeProcess("estimator_node", args, env)
    try:
        assert spin_until(node, lambda: pubs["drums"].get_subscription_count() > 0, 15.0)
        assert _probe(node, lambda: _send_step(pubs, 0.0, 0.0, 0.5, 50.0, 1.0, 300.0), got)
        got.clear()
        for k in range(1, 21):
            _send_step(pubs, 0.01 * k, 0.0, 0.5, 50.0, 1.0, 300.0)
            spin_until(node, lambda k=k: len(got) >= k, 2.0)  # best effort: paced, not burst
        assert len(got) >= 15, len(got)  # best effort may drop a few; most arrive
        assert proc.poll() is None
    finally:
        proc.stop()
        out = proc.output()
    assert proc.returncode == 0, out


def test_estimator_node_answers_each_stamp_and_refuses_malformed_input(ros):
    node, env = ros
    got = []
    node.create_subscription(JointState, itf.ESTIMATE, got.append, itf.STREAM_QOS)
    pubs = _sensors(node)
    proc = NodeProcess("estimator_node", [], env)
    try:
        assert spin_until(node, lambda: pubs["drums"].get_subscription_count() > 0, 15.0)
        # Both ends must have matched before the real data: probe with stamp 0 until answered.
        assert _probe(node, lambda: _send_step(pubs, 0.0, 0.0, 0.5, 50.0, 1.0, 300.0), got)
        got.clear()
        for k in range(1, 101):
            t = 0.01 * k
            _send_step(pubs, t, 0.1 * math.sin(t), 0.5 + 0.05 * t, 50.0 + t, 1.0, 300.0)
        assert spin_until(node, lambda: len(got) >= 100, 10.0), len(got)
        stamps = [itf.from_time(m.header.stamp) for m in got[:100]]
        assert stamps == pytest.approx([0.01 * k for k in range(1, 101)], abs=1e-9)
        last = got[99]
        names = itf.ESTIMATE_NAMES
        pos = dict(zip(names, last.position, strict=True))
        vel = dict(zip(names, last.velocity, strict=True))
        assert pos["valid"] == 1.0
        assert pos["elevation"] == pytest.approx(0.5 + 0.05 * 1.0, abs=0.01)
        assert vel["elevation"] == pytest.approx(0.05, abs=0.02)
        assert pos["length"] == pytest.approx(51.0, abs=0.05)
        assert pos["wind_direction"] == pytest.approx(0.0, abs=1e-6)
        # malformed: wrong joint names, wrong array length: refused, the node stays up
        bad = itf.joint_state(1.02, ("elevation", "azimuth"), [0.5, 0.1])
        pubs["angles"].publish(bad)
        pubs["drums"].publish(itf.joint_state(1.02, itf.DRUM_NAMES, [50.0], [1.0, 1.0, 1.0]))
        # NaN values reach the core, which flags them
        _send_step(pubs, 1.03, math.nan, 0.55, 51.0, 1.0, 300.0)
        assert spin_until(node, lambda: len(got) >= 101, 10.0)
        flagged = dict(zip(names, got[-1].position, strict=True))
        i_rej = itf.ESTIMATE_NAMES.index("rejected")
        assert "angles" in itf.rejected_names(got[-1].position[i_rej])  # listed, as bits
        assert got[-1].header.frame_id == "gu"
        assert math.isfinite(flagged["elevation"])  # the last good value is held
        assert proc.poll() is None
    finally:
        proc.stop()
        out = proc.output()
    assert proc.returncode == 0, out


def _probe(node, send, got, timeout: float = 15.0) -> bool:
    """Repeat ``send()`` until something arrives in ``got`` (discovery done both ways)."""
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        send()
        if spin_until(node, lambda: len(got) > 0, 0.2):
            spin_until(node, lambda: False, 0.2)  # let the answers to repeated probes land
            return True
    return False


def _estimate_msg(t: float, valid: bool = True, **over) -> JointState:
    values = {n: math.nan for n in itf.ESTIMATE_NAMES}
    values.update(
        azimuth=0.0,
        elevation=0.5,
        length=60.0,
        gamma=1.0,
        gamma_r=1.0,
        regularization_c=0.08,
        wind_direction=0.0,
        wind_direction_anemometer=0.0,
        wind_speed_anemometer=5.0,
        valid=1.0 if valid else 0.0,
        traction_valid=0.0,
        angles_ok=1.0,
        drums_ok=1.0,
        load_cell_ok=1.0,
        anemometer_ok=1.0,
    )
    values.update(over)
    n = len(itf.ESTIMATE_NAMES)
    vel = [0.0, 0.1, 1.0] + [math.nan] * (n - 3)
    acc = [0.0, 0.0, 0.0] + [math.nan] * (n - 3)
    return itf.joint_state(t, itf.ESTIMATE_NAMES, [values[k] for k in itf.ESTIMATE_NAMES], vel, acc)


def test_controller_node_answers_each_estimate_and_goes_safe(ros):
    node, env = ros
    cmds, phases, states = [], [], []
    node.create_subscription(JointState, itf.STEERING_CMD, cmds.append, itf.STREAM_QOS)
    node.create_subscription(JointState, itf.CONTROLLER_STATE, states.append, itf.STREAM_QOS)
    node.create_subscription(String, itf.PHASE, lambda m: phases.append(m.data), itf.LATCHED_QOS)
    pub = node.create_publisher(JointState, itf.ESTIMATE, itf.STREAM_QOS)
    proc = NodeProcess("controller_node", ["-p", "control.supervisor.estimate_timeout:=0.2"], env)
    try:
        assert spin_until(node, lambda: pub.get_subscription_count() > 0, 20.0)
        assert spin_until(node, lambda: phases == ["traction"], 10.0), phases
        assert _probe(node, lambda: pub.publish(_estimate_msg(0.0)), cmds)
        cmds.clear()
        for k in range(1, 11):
            pub.publish(_estimate_msg(0.01 * k))
        assert spin_until(node, lambda: len(cmds) >= 10, 10.0)
        assert [itf.stamp_ns(m.header.stamp) for m in cmds[:10]] == [
            itf.stamp_ns(itf.to_time(0.01 * k)) for k in range(1, 11)
        ]
        assert all(m.name == ["steering"] and math.isfinite(m.position[0]) for m in cmds[:10])
        assert states[-1].header.frame_id == "gu"
        i_mode = itf.CONTROLLER_NAMES.index("mode_code")
        mode = itf.mode_name(itf.CONTROLLER_MODES, states[-1].position[i_mode])
        assert mode == "figure_eight"
        # invalid estimates for longer than estimate_timeout, the line angles still good: safe
        # phase, the wing parked (steered towards safe_elevation by the angles alone)
        for k in range(11, 40):
            pub.publish(_estimate_msg(0.01 * k, valid=False))
        assert spin_until(node, lambda: "safe" in phases, 10.0), phases
        assert spin_until(node, lambda: len(cmds) >= 39, 10.0)
        parked = itf.CONTROLLER_MODES.index("park")
        assert spin_until(node, lambda: any(m.position[i_mode] == parked for m in states), 10.0)
        assert math.isfinite(cmds[-1].position[0]) and cmds[-1].position[0] != 0.0
        # the line angles lost too: nothing to steer by, neutral steering
        for k in range(40, 50):
            pub.publish(_estimate_msg(0.01 * k, valid=False, angles_ok=0.0))
        assert spin_until(node, lambda: len(cmds) >= 49, 10.0)
        assert cmds[-1].position[0] == 0.0
        # a malformed estimate is answered with the safe command, not with silence
        bad = _estimate_msg(0.50)
        bad.position = bad.position[:3]
        pub.publish(bad)
        assert spin_until(node, lambda: len(cmds) >= 50, 10.0)
        assert cmds[-1].position[0] == 0.0
        # valid again: back to traction
        pub.publish(_estimate_msg(0.51))
        assert spin_until(node, lambda: phases[-1] == "traction", 10.0), phases
        assert proc.poll() is None
    finally:
        proc.stop(signal.SIGTERM)
        out = proc.output()
    assert proc.returncode == 0, out


def test_reeling_node_torque_follows_eqn_t_mot_opt_and_the_phase(ros):
    node, env = ros
    cmds = []
    node.create_subscription(JointState, itf.MAIN_DRUM_CMD, cmds.append, itf.STREAM_QOS)
    drums = node.create_publisher(JointState, itf.DRUMS, itf.STREAM_QOS)
    phase = node.create_publisher(String, itf.PHASE, itf.LATCHED_QOS)
    proc = NodeProcess("reeling_node", [], env)
    p = SystemParams()
    try:
        assert spin_until(node, lambda: drums.get_subscription_count() > 0, 20.0)
        assert spin_until(node, lambda: node.count_subscribers(itf.PHASE) > 0, 10.0)

        def drum(t, speed, force):
            return itf.joint_state(
                t, itf.DRUM_NAMES, [60.0] * 3, [speed] * 3, [force, math.nan, math.nan]
            )

        assert _probe(node, lambda: drums.publish(drum(0.0, 1.5, 500.0)), cmds)
        cmds.clear()
        drums.publish(drum(0.01, 1.5, 500.0))
        assert spin_until(node, lambda: len(cmds) >= 1, 10.0)
        ccal = p.estimator.traction_coefficient()
        assert cmds[0].effort[0] == pytest.approx(
            optimal_torque(ccal, p.main_drum.radius, 1.5), rel=1e-9
        )
        assert itf.stamp_ns(cmds[0].header.stamp) == itf.stamp_ns(itf.to_time(0.01))
        phase.publish(String(data="retraction"))
        # the phase arrives; then reel-in: the speed reference ramps towards -2.5 m/s
        for k in range(2, 600):  # in bursts of 50, well inside the stream QoS depth
            drums.publish(drum(0.01 * k, -2.5, 100.0))
            if k % 50 == 0:
                assert spin_until(node, lambda k=k: len(cmds) >= k, 10.0), len(cmds)
        assert spin_until(node, lambda: len(cmds) >= 599, 15.0), len(cmds)
        assert cmds[-1].effort[0] == pytest.approx(p.main_drum.radius * 100.0, rel=0.05)
        # malformed: refused, answered with the last command
        drums.publish(itf.joint_state(6.0, ("main",), [60.0], [1.0], [1.0]))
        assert spin_until(node, lambda: len(cmds) >= 600, 10.0)
        assert cmds[-1].effort[0] == cmds[-2].effort[0]
        assert proc.poll() is None
    finally:
        proc.stop()
        out = proc.output()
    assert proc.returncode == 0, out


@pytest.mark.parametrize(
    "name, arg, field",
    [
        ("estimator_node", "estimator.angle_noise_std:=-1.0", "estimator.angle_noise_std"),
        ("controller_node", "control.retraction.k_theta:=2.5", "control.retraction.k_theta"),
        ("reeling_node", "control.reeling.torque_min:=900.0", "control.reeling.torque_min"),
        ("reeling_node", "lockstep:=3", "lockstep"),
        ("estimator_node", "estimator.controller_wait_wall:=-1.0", "controller_wait_wall"),
    ],
)
def test_bad_parameters_are_refused_at_start(ros, name, arg, field):
    _, env = ros
    proc = NodeProcess(name, ["-p", arg], env)
    proc.wait(timeout=30)
    out = proc.output()
    assert proc.returncode == 2, out
    assert field in out


@pytest.mark.parametrize(
    "text, field",
    [
        (None, "cannot read the schedule"),
        ("schedule:\n  wind_speed: [4.0, 6.0]\n  theta_ref: [1.0]\n", "schedule.theta_ref"),
        ("schedule:\n  wind_speed: [5.0]\n  eight_wide: [0.3]\n", "schedule.eight_wide"),
    ],
)
def test_a_bad_schedule_file_is_refused_at_start_naming_the_field(ros, tmp_path, text, field):
    _, env = ros
    path = tmp_path / "schedule.yaml"
    if text is not None:
        path.write_text(text)
    proc = NodeProcess("controller_node", ["-p", f"schedule:={path}"], env)
    proc.wait(timeout=30)
    out = proc.output()
    assert proc.returncode == 2, out
    assert field in out and "schedule" in out


def test_viz_node_draws_what_the_ground_unit_knows_in_frame_gu(ros):
    """viz_node takes the estimate, the controller's state and phase and publishes marker
    arrays in frame ``gu`` at its rate of stamp time: the tether ends at the estimated wing
    position, the target sits where the controller's state puts it, the phase is the text."""
    from visualization_msgs.msg import Marker, MarkerArray

    from kite_gu.core.frames import wing_position

    node, env = ros
    got: list[MarkerArray] = []
    node.create_subscription(MarkerArray, itf.VIZ_MARKERS, got.append, itf.VIZ_QOS)
    est = node.create_publisher(JointState, itf.ESTIMATE, itf.STREAM_QOS)
    state = node.create_publisher(JointState, itf.CONTROLLER_STATE, itf.STREAM_QOS)
    phase = node.create_publisher(String, itf.PHASE, itf.LATCHED_QOS)
    ctl = {n: math.nan for n in itf.CONTROLLER_NAMES}
    ctl.update(target_azimuth=0.3, target_elevation=0.45, theta_ref=0.4, cycle=1.0, side=1.0)
    ctl_msg = itf.joint_state(0.0, itf.CONTROLLER_NAMES, [ctl[n] for n in itf.CONTROLLER_NAMES])
    proc = NodeProcess("viz_node", ["-p", "rate:=10.0"], env)
    try:
        for pub in (est, state, phase):
            assert spin_until(node, lambda p=pub: p.get_subscription_count() > 0, 15.0)
        phase.publish(String(data="traction"))
        state.publish(ctl_msg)
        # matched both ways: probe with stamp 0 until an array comes back
        assert _probe(node, lambda: est.publish(_estimate_msg(0.0)), got)
        got.clear()
        for k in range(1, 101):  # 1 s of estimates at 100 Hz: arrays at 0.1 s of stamps
            est.publish(_estimate_msg(0.01 * k, elevation=0.6, length=80.0))
        assert spin_until(node, lambda: len(got) >= 10, 10.0), len(got)
        spin_until(node, lambda: False, 0.5)
        stamps = [itf.from_time(a.markers[0].header.stamp) for a in got]
        assert stamps == pytest.approx([0.1 * k for k in range(1, 11)], abs=1e-6)
        last = {m.ns: m for m in got[-1].markers}
        assert {m.header.frame_id for m in last.values()} == {"gu"}
        assert set(last) == {
            "tether", "wing", "heading", "wind", "window_border", "phase", "target", "theta_ref"
        }  # fmt: skip
        wing = wing_position(0.6, 0.0, 80.0)
        end = last["tether"].points[-1]
        assert [end.x, end.y, end.z] == pytest.approx(list(wing))
        t = last["target"].pose.position
        assert [t.x, t.y, t.z] == pytest.approx(list(wing_position(0.45, 0.3, 80.0)))
        assert last["phase"].text == "traction  cycle 2"
        assert last["theta_ref"].action == Marker.DELETE  # drawn in the retraction only
        assert proc.poll() is None
    finally:
        proc.stop()
        out = proc.output()
    assert proc.returncode == 0, out


def test_viz_node_refuses_a_bad_rate(ros):
    _, env = ros
    proc = NodeProcess("viz_node", ["-p", "rate:=0.0"], env)
    try:
        assert proc.wait(timeout=30.0) == 2
    finally:
        proc.kill()
    assert "rate must be > 0" in proc.output(), proc.output()
