"""The topic contract of the ground unit (docs/interfaces.md): names, message types, joint
names, QoS, and conversions between messages and core types.

Every node imports its topic names and QoS from here, so the contract lives in one place. The
conversions check joint names and array lengths and return ``None`` (with a reason) for a
malformed message instead of raising inside a callback.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from builtin_interfaces.msg import Time
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.qos_overriding_options import QoSOverridingOptions
from sensor_msgs.msg import JointState

# ------------------------------------------------------------------------------------- topics
CLOCK = "/clock"
LINE_ANGLES = "/gu/line_angles"
DRUMS = "/gu/drums"
WIND = "/gu/wind"
#: the order sim_node publishes the samples of one step in (a lockstep replay keeps it)
SENSOR_ORDER = (LINE_ANGLES, WIND, DRUMS)
STEERING_CMD = "/gu/steering_cmd"
MAIN_DRUM_CMD = "/gu/main_drum_cmd"
PHASE = "/controller/phase"
CONTROLLER_STATE = "/controller/state"
REEL_IN_SCALE = "/controller/reel_in_scale"
REEL_IN_SPEED = "/controller/reel_in_speed"
ESTIMATE = "/estimator/estimate"
ESTIMATED_WIND = "/estimator/wind"
REELING_STATE = "/reeling/state"
SIM_ODOM = "/sim/kite_odom"
SIM_WIND = "/sim/wind"
SIM_STATE = "/sim/state"
VIZ_MARKERS = "/viz/markers"
DIAGNOSTICS = "/diagnostics"
ROSOUT = "/rosout"
PARAMETER_EVENTS = "/parameter_events"
GLOBAL_TOPICS = frozenset({CLOCK, DIAGNOSTICS, ROSOUT, PARAMETER_EVENTS})
"""the topics that stay absolute: every other name above is the one a ground unit has in the
root namespace, and the nodes use it relative (:func:`relative`), so ``--ros-args -r
__ns:=/gu2`` moves the whole unit (``/gu2/gu/line_angles``, ...)"""
GROUND_UNIT_TOPICS = (
    LINE_ANGLES,
    DRUMS,
    WIND,
    STEERING_CMD,
    MAIN_DRUM_CMD,
    PHASE,
    CONTROLLER_STATE,
    REEL_IN_SCALE,
    REEL_IN_SPEED,
    ESTIMATE,
    ESTIMATED_WIND,
    REELING_STATE,
    SIM_ODOM,
    SIM_WIND,
    SIM_STATE,
    VIZ_MARKERS,
)
"""the topics of one ground unit (moved with its namespace)"""

LINE_ANGLE_NAMES = ("azimuth", "elevation")
DRUM_NAMES = ("main", "left", "right")
STEERING_NAMES = ("steering",)
MAIN_DRUM_NAMES = ("main",)

ESTIMATE_NAMES = (
    "azimuth",  # position phi [rad], velocity phi_dot [rad/s], effort phi_ddot [rad/s^2]
    "elevation",  # theta, theta_dot, theta_ddot
    "length",  # r [m], r_dot [m/s], r_ddot [m/s^2]
    "gamma",  # position: velocity angle eqn:Gamma [rad]
    "gamma_r",  # position: regularized velocity angle eqn:Gamma_reg [rad]
    "regularization_c",  # position: c of eqn:Gamma_reg [1/s]
    "wind_direction",  # position: phi_W of the selected source [rad]
    "wind_direction_anemometer",
    "wind_direction_traction",
    "wind_speed_anemometer",  # position [m/s] at the wing height
    "wind_speed_traction",
    "wind_speed",  # position [m/s]: the wing wind the ground unit goes by (wind_speed_source)
    "line_force",  # position [N]: low-passed load cell
    "valid",  # position 1.0 / 0.0
    "traction_valid",
    "angles_ok",
    "drums_ok",
    "load_cell_ok",
    "anemometer_ok",
    "rejected",  # position: the inputs rejected in this update, bits of REJECTABLE (0: none)
)
#: the inputs the estimator may reject in an update, bit k of the estimate's ``rejected``
REJECTABLE = ("t", "angles", "drums", "load_cell", "anemometer")

CONTROLLER_NAMES = (
    "delta_ref",  # [m]
    "gamma_ref",  # [rad], NaN if no velocity-angle loop is active
    "error",  # fed-back error [rad]
    "theta_ref",  # [rad]
    "target_azimuth",  # [rad], NaN if no target
    "target_elevation",  # [rad]
    "side",  # +1 left, -1 right
    "cycle",  # completed cycles
    "feedforward",  # delta_eq [m]
    "k1",  # elevation gains in use [m/rad] (NaN outside the elevation law)
    "k2",  # [m s/rad]
    "phase_code",  # index into control.PHASES
    "reel_in_scale",  # 0-1, for the reeling: overfly protection, transition ramp
    "reel_in_speed",  # [m/s] > 0: the retraction reel-in speed scheduled from the wind
    "integral",  # [m]: integral term of the elevation law
    "mode_code",  # index into CONTROLLER_MODES: what the steering law is doing
    "reel_out_factor",  # traction torque factor a settings schedule set (NaN: no schedule)
)
#: the controller's modes within a phase, ``mode_code`` of ``/controller/state``
CONTROLLER_MODES = (
    "figure_eight",
    "launch",
    "border_target",
    "velocity_angle",
    "elevation",
    "recover_low",
    "recover_high",
    "neutral",
    "park",
)

REELING_NAMES = ("torque_cmd", "speed_ref", "torque_unlimited", "mode_code")
#: the reeling's modes, ``mode_code`` of ``/reeling/state``
REELING_MODES = (
    "optimal",
    "constant_torque",
    "transition_speed",
    "reel_in_speed",
    "hold",
    "hold_last",
)
#: the frame of the ground unit (G): every message's ``header.frame_id`` but the commands',
#: which carry their source (``<node>:<pid>``, see docs/interfaces.md)
FRAME = "gu"


def mode_code(modes: tuple[str, ...], mode: str) -> float:
    """``mode``'s index in ``modes`` (NaN for one not listed)."""
    try:
        return float(modes.index(mode))
    except ValueError:
        return math.nan


def mode_name(modes: tuple[str, ...], code: float) -> str:
    """The mode of ``code`` (``""`` for NaN or a code out of range)."""
    if code == code and 0 <= code < len(modes) and code == int(code):
        return modes[int(code)]
    return ""


def rejected_mask(rejected: tuple[str, ...]) -> float:
    """The bits of :data:`REJECTABLE` set for ``rejected`` (an unknown name sets none)."""
    return float(sum(1 << REJECTABLE.index(r) for r in set(rejected) if r in REJECTABLE))


def rejected_names(mask: float) -> tuple[str, ...]:
    """The inverse of :func:`rejected_mask`."""
    if not (mask == mask and mask >= 0):
        return ()
    m = int(mask)
    return tuple(r for k, r in enumerate(REJECTABLE) if m & (1 << k))


SIM_STATE_NAMES = (
    "elevation",  # position theta [rad], velocity theta_dot
    "azimuth",  # phi, phi_dot
    "distance",  # r, r_dot
    "line_released",  # l [m], l_dot [m/s]
    "steering",  # delta [m], delta_dot [m/s]
    "line_force",  # position [N]
    "motor_torque",  # position: applied main motor torque [N m]
    "mechanical_power",  # position: T_m l_dot / r_d [W], > 0 generated
    "apparent_wind",  # position [m/s]
    "angle_of_attack",  # position [rad]
    "lift_coefficient",
    "efficiency",  # C_L / C_D,eq
    "taut",  # 1.0 / 0.0
)


# ------------------------------------------------------------------------------ namespaces
def relative(topic: str) -> str:
    """The name a node creates ``topic`` under: relative to the node's namespace (``gu/drums``),
    the :data:`GLOBAL_TOPICS` absolute."""
    return topic if topic in GLOBAL_TOPICS else topic.lstrip("/")


def check_namespace(namespace: str) -> str:
    """``namespace`` as a fully qualified ROS namespace (``/gu2``; ``gu2`` gets its slash, ``/``
    is the root), or ``ValueError`` saying what is wrong with it."""
    ns = namespace.strip()
    if not ns.startswith("/"):
        ns = "/" + ns
    if ns != "/":
        ns = ns.rstrip("/")
        for token in ns[1:].split("/"):
            if not token or not (token[0].isalpha() or token[0] == "_"):
                raise ValueError(
                    f"namespace {namespace!r}: each part must start with a letter or '_'"
                )
            if not all(c.isalnum() or c == "_" for c in token):
                raise ValueError(
                    f"namespace {namespace!r}: only letters, digits, '_' and '/' are allowed"
                )
    return ns


def qualified(topic: str, namespace: str = "/") -> str:
    """The graph name of ``topic`` (a name of this contract) for a ground unit under
    ``namespace``: its own topics and its ``/clock`` under the namespace (a namespaced graph's
    nodes are started with :func:`namespace_args`, which remaps ``/clock`` into it, so two
    simulated units keep their clocks apart), ``/diagnostics``, ``/rosout`` and
    ``/parameter_events`` as they are."""
    if namespace == "/" or (topic in GLOBAL_TOPICS and topic != CLOCK):
        return topic
    return namespace + topic


def namespace_args(namespace: str) -> list[str]:
    """The ``--ros-args`` that put a node into the ground unit under ``namespace`` (none for
    the root): ``-r __ns:=NS -r /clock:=NS/clock``."""
    if namespace == "/":
        return []
    return ["-r", f"__ns:={namespace}", "-r", f"{CLOCK}:={qualified(CLOCK, namespace)}"]


def status_name(node: str, namespace: str = "/") -> str:
    """The name of node ``node``'s status on ``/diagnostics``: ``kite_gu`` and the node's fully
    qualified name (``kite_gu/sim_node``, ``kite_gu/gu2/sim_node``), so the units sharing the
    global topic stay apart."""
    return "kite_gu" + (namespace.rstrip("/") + "/" + node)


def unit_namespace(topic: str) -> str | None:
    """The namespace of the ground unit graph topic ``topic`` belongs to (``/`` for
    ``/gu/drums``, ``/gu2`` for ``/gu2/gu/drums`` and ``/gu2/clock``), ``None`` for any other
    topic (the global ones, a user's own)."""
    for name in (*GROUND_UNIT_TOPICS, CLOCK):
        if topic == name:
            return "/"
        if topic.endswith(name) and topic.startswith("/") and len(topic) > len(name):
            return topic[: -len(name)]
    return None


def in_unit(topic: str, namespace: str = "/") -> bool:
    """Whether graph topic ``topic`` is one a recorder of the unit under ``namespace`` takes:
    the global ones, everything under the namespace; in the root every topic but another
    unit's (one of :data:`GROUND_UNIT_TOPICS` or a ``/clock`` under a namespace)."""
    if topic in GLOBAL_TOPICS and topic != CLOCK:
        return True
    if namespace == "/":
        return unit_namespace(topic) in (None, "/")
    return topic.startswith(namespace + "/")


def local_name(topic: str, namespace: str = "/") -> str:
    """The contract name of graph topic ``topic`` of the unit under ``namespace`` (the
    namespace taken off: ``/gu2/gu/drums`` -> ``/gu/drums``); other topics as they are."""
    if namespace != "/" and topic.startswith(namespace + "/"):
        return topic[len(namespace) :]
    return topic


# ----------------------------------------------------------------------------- parameters
#: the SystemParams sections each node declares as ROS parameters (``section.leaf`` names;
#: the shipped ``config/kite_gu.params.yaml`` holds them at their defaults)
PARAM_SECTIONS: dict[str, tuple[str, ...]] = {
    "sim_node": (
        "wing",
        "tether",
        "environment",
        "actuator",
        "main_drum",
        "steering_drums",
        "wind",
        "sensors",
        "sim",
    ),
    "estimator_node": ("estimator",),
    "controller_node": ("control",),
    "reeling_node": ("control",),
}

# ---------------------------------------------------------------------------------------- QoS
#: Sensor streams and commands: reliable, deep enough that nothing is dropped in lockstep.
STREAM_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
#: The ground unit's sensor subscriptions (estimator, reeling) take the standard QoS override
#: parameters, so a hardware driver publishing best effort (the sensor-data QoS) can be met:
#: ``-p qos_overrides./gu/line_angles.subscription.reliability:=best_effort`` (also
#: ``history``, ``depth``; read at start). Without it a best-effort publisher never matches
#: the reliable subscription (docs/interfaces.md).
SENSOR_QOS_OVERRIDES = QoSOverridingOptions.with_default_policies()
#: Latched state: the phase, published on every change.
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: Latched values that may change every step and whose every change is recorded (the reel-in
#: scale and speed): transient local, the writer keeping its last 1000 changes as the streams
#: keep their samples. At depth 1 a change the next one replaced before a lagging reader had it
#: was gone from the writer's history, where no retransmission brings it back (the recorder lost
#: 77 of 354 reel-in speed changes so, the graph tests beside a busy loop, 2026-12-25). A late
#: joiner is sent the changes kept, oldest first: a depth-1 reader ends with the newest.
CHANGES_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: The live view's markers: reliable, the newest arrays kept for a viewer that joins late.
VIZ_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: /clock: reliable, volatile, as deep as the streams. Every subscriber matches it (rclpy's
#: time source takes it best effort, depth 1); the depth is the writer's history, which is
#: what a reader that lags behind still gets its samples from: at depth 10 a recorder lagging
#: on a loaded machine lost up to 201 clocks in a row (the test of a stopped recorder, 900
#: clocks: lost at depth 10, all recorded at 1000).
CLOCK_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def matching_qos(infos, depth: int) -> QoSProfile:
    """The subscription QoS that matches every publisher in ``infos`` (TopicEndpointInfo), for
    a node that takes any topic (the recorder, the Foxglove bridge): reliable only if all are,
    transient local only if all are, KEEP_LAST ``depth``."""
    profiles = [i.qos_profile for i in infos]
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = bool(profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles
    )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


@dataclass(frozen=True)
class Published:
    """A discovered topic a node that takes any topic can subscribe (the recorder, the
    Foxglove bridge)."""

    infos: list
    """its publishers (TopicEndpointInfo)"""
    msgtype: str
    cls: type


def published(node, name: str, types: list[str]) -> Published | str | None:
    """Topic ``name`` of ``types`` (as the graph lists them) with its publishers and its
    message class; ``None`` while it has no publisher (its QoS unknown: ask again at the next
    poll), or the reason it cannot be taken (several types, a class not importable)."""
    from kite_gu import bag as kbag

    infos = node.get_publishers_info_by_topic(name)
    if not infos:
        return None
    if len(types) != 1:
        return f"several types {types}"
    try:
        return Published(infos, types[0], kbag.message_class(types[0]))
    except (ImportError, AttributeError, ValueError) as exc:
        return f"type {types[0]} is not importable ({exc})"


# ------------------------------------------------------------------------------- conversions
def to_time(t: float) -> Time:
    """``builtin_interfaces/Time`` of ``t`` seconds (rounded to the nanosecond)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_time(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_ns(stamp: Time) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def joint_state(
    t: float,
    names: tuple[str, ...],
    position=(),
    velocity=(),
    effort=(),
    frame_id: str = "",
) -> JointState:
    msg = JointState()
    msg.header.stamp = to_time(t)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    msg.effort = [float(v) for v in effort]
    return msg


@dataclass(frozen=True)
class Checked:
    """A decoded JointState: stamp [s] and the arrays, or the reason it was refused."""

    t: float
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]
    error: str = ""

    @property
    def ok(self) -> bool:
        return not self.error


def check_joint_state(
    msg: JointState,
    names: tuple[str, ...],
    need_position: bool = False,
    need_velocity: bool = False,
    need_effort: bool = False,
) -> Checked:
    """Validate joint names and array lengths (NaN values are passed on for the core to judge)."""
    t = from_time(msg.header.stamp)
    if tuple(msg.name) != names:
        return Checked(t, (), (), (), f"joint names {list(msg.name)} != {list(names)}")
    n = len(names)
    arrays = {}
    for key, need in (
        ("position", need_position),
        ("velocity", need_velocity),
        ("effort", need_effort),
    ):
        values = tuple(getattr(msg, key))
        if need and len(values) != n:
            return Checked(t, (), (), (), f"{key} has {len(values)} values, expected {n}")
        if values and len(values) != n:
            return Checked(t, (), (), (), f"{key} has {len(values)} values, expected 0 or {n}")
        arrays[key] = values
    return Checked(t, arrays["position"], arrays["velocity"], arrays["effort"])


def nan_list(n: int) -> list[float]:
    return [math.nan] * n
