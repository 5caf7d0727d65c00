"""Encoders and decoders of the ground unit's own topics (docs/interfaces.md), in one place.

Each topic a kite_gu node publishes has here its encoder (a message built the standard way,
and the serialized template the node patches and publishes as bytes), and each topic a node
reads has its decoder (a raw-bytes reader of the exact layout our nodes publish, and the
function that turns checked content into a core type). The wire mechanics (templates,
readers, CDR layout) are :mod:`kite_gu.ros.fastmsg`; the names and QoS are
:mod:`kite_gu.ros.interface`. No node module imports another: what two nodes share (the
estimate between estimator and controller, the drums between sim, estimator and reeling)
lives here.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from kite_gu.core.control import ControlOutput
from kite_gu.core.estimator import Estimate
from kite_gu.core.reeling import ReelingOutput
from kite_gu.core.sensors import AnemometerSample
from kite_gu.core.truth import Truth

from . import fastmsg
from . import interface as itf
from .previous_step import ControlStep
from .vocab import Phase

_NAN = math.nan


# ------------------------------------------------------------------------------ /clock
clock_ns = fastmsg.clock_ns  # the wire reading, where the launcher's monitor takes it too


def clock_wire() -> fastmsg.Wire:
    """``/clock`` template: ``encode(sec, nsec)``."""
    return fastmsg.Wire(ClockMsg(clock=Time(sec=fastmsg.SENT_SEC, nanosec=fastmsg.SENT_NSEC)))


# ------------------------------------------------------------------ ground-unit samples
#: ``/gu/line_angles`` as sim_node (and any standard publisher of the same content) lays it out
LINE_ANGLES_READER = fastmsg.JointReader(itf.LINE_ANGLE_NAMES, (2, 0, 0))
#: ``/gu/drums`` with position, velocity and effort (the load cell in ``effort[0]``)
DRUMS_READER = fastmsg.JointReader(itf.DRUM_NAMES, (3, 3, 3))


def line_angles_wire() -> fastmsg.Wire:
    """``/gu/line_angles`` template: ``encode(sec, nsec, (phi, theta))``."""
    return fastmsg.Wire(fastmsg.joint_template(itf.LINE_ANGLE_NAMES, 1), [(0, 2)])


def drums_wire() -> fastmsg.Wire:
    """``/gu/drums`` template: ``encode(sec, nsec, lengths, speeds, efforts)`` (3 each)."""
    return fastmsg.Wire(fastmsg.joint_template(itf.DRUM_NAMES, 3), [(0, 3), (3, 3), (6, 3)])


def vector_wire(frame_id: str = "gu") -> fastmsg.Wire:
    """``geometry_msgs/Vector3Stamped`` template (``/gu/wind``, ``/sim/wind``,
    ``/estimator/wind``): ``encode(sec, nsec, (x, y, z))``."""
    return fastmsg.Wire(fastmsg.vector_template(frame_id), [(0, 3)])


def anemometer_sample(msg: Vector3Stamped) -> AnemometerSample:
    """The core's anemometer sample of a ``/gu/wind`` message (horizontal speed, direction)."""
    t = itf.from_time(msg.header.stamp)
    u, v = msg.vector.x, msg.vector.y
    return AnemometerSample(t, math.hypot(u, v), math.atan2(v, u))


# --------------------------------------------------------------------------- the truth
def odom_wire() -> fastmsg.Wire:
    """``/sim/kite_odom`` template: ``encode(sec, nsec, position, velocity)``."""
    return fastmsg.Wire(fastmsg.odom_template(), [(0, 3), (3, 3)])


def sim_state_wire() -> fastmsg.Wire:
    """``/sim/state`` template: ``encode(sec, nsec, positions, velocities)`` (all names)."""
    n = len(itf.SIM_STATE_NAMES)
    return fastmsg.Wire(fastmsg.joint_template(itf.SIM_STATE_NAMES, 2), [(0, n), (n, n)])


_SIM_NAN_RATES = [_NAN] * (len(itf.SIM_STATE_NAMES) - 5)


def sim_state_values(tr: Truth, drum_radius: float) -> tuple[tuple[float, ...], list[float]]:
    """``/sim/state`` positions and velocities (``interface.SIM_STATE_NAMES``) of the truth."""
    position = (
        tr.theta,
        tr.phi,
        tr.r,
        tr.line_released,
        tr.delta,
        tr.line_force,
        tr.motor_torque,
        tr.motor_torque * tr.reel_speed / drum_radius,
        tr.apparent_wind,
        tr.alpha,
        tr.c_l,
        tr.c_l / tr.c_d_eq if tr.c_d_eq > 0.0 else _NAN,
        1.0 if tr.taut else 0.0,
    )
    rates = [tr.theta_dot, tr.phi_dot, tr.r_dot, tr.reel_speed, tr.delta_dot]
    return position, rates + _SIM_NAN_RATES


# ----------------------------------------------------------------------------- commands
def steering_cmd_wire(source: str) -> fastmsg.Wire:
    """``/gu/steering_cmd`` from ``source`` (``header.frame_id``): ``encode(sec, nsec,
    (delta_ref,))``."""
    return fastmsg.joint_wire(itf.STEERING_NAMES, source, position=1)


def main_drum_cmd_wire(source: str) -> fastmsg.Wire:
    """``/gu/main_drum_cmd`` from ``source``: ``encode(sec, nsec, (torque,))``."""
    return fastmsg.joint_wire(itf.MAIN_DRUM_NAMES, source, effort=1)


@dataclass(frozen=True, slots=True)
class Command:
    """A decoded, well-formed command: stamp [ns], value, source (``header.frame_id``;
    ``None`` when the fast reader could not read it)."""

    ns: int
    value: float
    source: str | None


def decode_command(data: bytes, names: tuple[str, ...], which: int) -> Command | str:
    """A command's stamp and value (``position[0]``: ``which = 0``, ``effort[0]``: 2), or the
    reason it is refused (wrong joint names or array lengths, a non-finite value, bytes the
    decoder does not take).

    The layout our nodes publish is read straight from the bytes; anything else (or anything
    malformed) goes through ``deserialize_message`` and ``interface.check_joint_state``, which
    word the reason.
    """
    try:
        ns, got, arrays = fastmsg.parse_joint_state(data)
    except (ValueError, struct.error, UnicodeDecodeError):
        got = None
    if got == names:
        a = arrays[which]
        if (
            len(a) == 1
            and all(len(x) < 2 for x in arrays)
            and all(math.isfinite(v) for x in arrays for v in x)
        ):
            return Command(ns, a[0], fastmsg.read_frame_id(data))
    # Malformed (or an encoding the fast parser does not read): the full decoder says why.
    try:
        msg = deserialize_message(data, JointState)
    except Exception as exc:  # noqa: BLE001 - whatever the decoder refuses
        return f"cannot decode: {exc!r}"
    c = itf.check_joint_state(msg, names, need_position=which == 0, need_effort=which == 2)
    if not c.ok:
        return c.error
    values = (c.position, c.velocity, c.effort)
    if not all(math.isfinite(v) for x in values for v in x):
        return f"non-finite value in {values}"
    return Command(itf.stamp_ns(msg.header.stamp), values[which][0], msg.header.frame_id)


# ----------------------------------------------------------------------- the estimate
_N_EST = len(itf.ESTIMATE_NAMES)
_NAN_TAIL = [_NAN] * (_N_EST - 3)


def estimate_arrays(e: Estimate) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """Position (all names), velocity and effort (the first three names) of an estimate."""
    flags = (e.valid, e.traction_valid, e.angles_ok, e.drums_ok, e.load_cell_ok, e.anemometer_ok)
    position = (
        e.phi,
        e.theta,
        e.r,
        e.gamma,
        e.gamma_r,
        e.c,
        e.phi_w,
        e.phi_w_anemometer,
        e.phi_w_traction,
        e.wind_speed_anemometer,
        e.wind_speed_traction,
        e.wind_speed,
        e.line_force,
        *(1.0 if f else 0.0 for f in flags),
        itf.rejected_mask(e.rejected),
    )
    return position, (e.phi_dot, e.theta_dot, e.r_dot), (e.phi_ddot, e.theta_ddot, e.r_ddot)


def estimate_message(e: Estimate) -> JointState:
    """``/estimator/estimate`` of an :class:`Estimate` (names ``interface.ESTIMATE_NAMES``)."""
    position, rates, accelerations = estimate_arrays(e)
    velocity = list(rates) + _NAN_TAIL
    effort = list(accelerations) + _NAN_TAIL
    msg = itf.joint_state(e.t, itf.ESTIMATE_NAMES, position, velocity, effort, itf.FRAME)
    return msg


def estimate_wire(frame_id: str = itf.FRAME) -> fastmsg.Wire:
    """``/estimator/estimate`` template (frame ``gu``): ``encode(sec, nsec,
    *estimate_arrays(e))``; decodes to :func:`estimate_message`."""
    return fastmsg.joint_wire(itf.ESTIMATE_NAMES, frame_id, position=_N_EST, velocity=3, effort=3)


def estimate_from_arrays(
    t: float, p: tuple[float, ...], v: tuple[float, ...], a: tuple[float, ...]
) -> Estimate:
    """The :class:`Estimate` of checked ``/estimator/estimate`` content (stamp ``t`` [s])."""
    return Estimate(
        t,
        p[0],
        p[1],
        p[2],
        v[0],
        v[1],
        v[2],
        a[0],
        a[1],
        a[2],
        p[3],
        p[4],
        p[5],
        p[6],
        p[7],
        p[8],
        p[9],
        p[10],
        p[11],
        p[12],
        p[14] > 0.5,
        p[15] > 0.5,
        p[16] > 0.5,
        p[17] > 0.5,
        p[18] > 0.5,
        itf.rejected_names(p[19]),
        p[13] > 0.5,
    )


def estimate_from_message(msg: JointState) -> Estimate | None:
    """Inverse of :func:`estimate_message`; ``None`` if the message is malformed."""
    c = itf.check_joint_state(
        msg, itf.ESTIMATE_NAMES, need_position=True, need_velocity=True, need_effort=True
    )
    if not c.ok:
        return None
    return estimate_from_arrays(c.t, c.position, c.velocity, c.effort)


#: Reads ``/estimator/estimate`` as :func:`estimate_message` lays it out (any ``frame_id``).
ESTIMATE_READER = fastmsg.JointReader(itf.ESTIMATE_NAMES, (_N_EST, _N_EST, _N_EST))


def estimated_wind(e: Estimate) -> tuple[float, float, float]:
    """Horizontal wind velocity at the wing [m/s] in G: the selected direction and speed."""
    speed = e.wind_speed
    return speed * math.cos(e.phi_w), speed * math.sin(e.phi_w), 0.0


def wind_message(t: float, e: Estimate) -> Vector3Stamped:
    """``/estimator/wind`` at ``t`` [s] of an estimate."""
    w = Vector3Stamped()
    w.header.stamp = itf.to_time(t)
    w.header.frame_id = "gu"
    w.vector.x, w.vector.y, w.vector.z = estimated_wind(e)
    return w


# -------------------------------------------------------------------- controller state
_N_CTL = len(itf.CONTROLLER_NAMES)


def controller_state_values(out: ControlOutput) -> tuple[float, ...]:
    """``/controller/state`` positions (``interface.CONTROLLER_NAMES``) of a control step."""
    return (
        out.delta_ref,
        out.gamma_ref,
        out.error,
        out.theta_ref,
        out.target_phi,
        out.target_theta,
        out.side,
        float(out.cycle),
        out.feedforward,
        out.k1,
        out.k2,
        float(Phase(out.phase).code),
        out.reel_in_scale,
        out.reel_in_speed,
        out.integral,
        itf.mode_code(itf.CONTROLLER_MODES, out.mode),
        out.reel_out_factor,
    )


def controller_state_message(out: ControlOutput, t: float) -> JointState:
    """``/controller/state`` at ``t`` [s] as a message (frame ``gu``; the mode as
    ``mode_code``)."""
    return itf.joint_state(
        t, itf.CONTROLLER_NAMES, controller_state_values(out), frame_id=itf.FRAME
    )


def controller_state_wire() -> fastmsg.Wire:
    """``/controller/state`` template: ``encode(sec, nsec, values)``."""
    return fastmsg.joint_wire(itf.CONTROLLER_NAMES, itf.FRAME, position=_N_CTL)


CONTROLLER_STATE_READER = fastmsg.JointReader(itf.CONTROLLER_NAMES, (_N_CTL, 0, 0))
_I_PHASE = itf.CONTROLLER_NAMES.index("phase_code")
_I_SCALE = itf.CONTROLLER_NAMES.index("reel_in_scale")
_I_SPEED = itf.CONTROLLER_NAMES.index("reel_in_speed")
_I_FACTOR = itf.CONTROLLER_NAMES.index("reel_out_factor")
_PHASES = tuple(Phase)


def control_step(data: bytes) -> ControlStep | str:
    """The :class:`~kite_gu.ros.previous_step.ControlStep` of ``/controller/state`` bytes
    (the fast reader, else the full decoder and checks), or the reason it is refused."""
    r = CONTROLLER_STATE_READER.read(data)
    if r is not None:
        sec, nsec, _, p, _, _ = r
    else:
        try:
            msg = deserialize_message(data, JointState)
        except Exception as exc:  # noqa: BLE001 - whatever the decoder refuses is malformed
            return f"cannot decode: {exc!r}"
        c = itf.check_joint_state(msg, itf.CONTROLLER_NAMES, need_position=True)
        if not c.ok:
            return c.error
        sec, nsec, p = msg.header.stamp.sec, msg.header.stamp.nanosec, c.position
    code = p[_I_PHASE]
    if not (code == code and 0 <= code < len(_PHASES) and code == int(code)):
        return f"phase_code {code!r} is not a phase"
    scale, speed = p[_I_SCALE], p[_I_SPEED]
    if not (0.0 <= scale <= 1.0 or scale != scale):  # NaN: no scaling (core/reeling.py)
        return f"reel_in_scale {scale!r} (expected 0..1)"
    if not (0.0 < speed < 20.0 or speed != speed):  # NaN: the requested speed
        return f"reel_in_speed {speed!r} (expected 0 < v < 20 m/s)"
    factor = p[_I_FACTOR]
    if not (0.0 < factor < 100.0 or factor != factor):  # NaN: the reeling's own parameter
        return f"reel_out_factor {factor!r} (expected 0 < f < 100)"
    return ControlStep(sec * 1_000_000_000 + nsec, _PHASES[int(code)], scale, speed, factor)


# ----------------------------------------------------------------------- reeling state
def reeling_state_values(out: ReelingOutput) -> tuple[float, float, float, float]:
    """``/reeling/state`` positions (``interface.REELING_NAMES``)."""
    code = itf.mode_code(itf.REELING_MODES, out.mode)
    return out.torque, out.speed_ref, out.torque_unlimited, code


def reeling_state_message(out: ReelingOutput, t: float) -> JointState:
    """``/reeling/state`` at ``t`` [s] as a message (frame ``gu``; the mode as ``mode_code``)."""
    return itf.joint_state(t, itf.REELING_NAMES, reeling_state_values(out), frame_id=itf.FRAME)


def reeling_state_wire() -> fastmsg.Wire:
    """``/reeling/state`` template: ``encode(sec, nsec, values)``."""
    return fastmsg.joint_wire(itf.REELING_NAMES, itf.FRAME, position=len(itf.REELING_NAMES))
