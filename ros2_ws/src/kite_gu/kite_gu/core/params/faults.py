"""Wind events and injected faults (docs/faults.md): :class:`Gust`, :class:`DirectionChange`,
:class:`FaultSpec` and the fault vocabulary that :mod:`kite_gu.core.faults` parses and injects.
"""

from __future__ import annotations

import math

from ..errors import ConfigError
from .schema import choice, cross_rule, param, record


@record
class Gust:
    t_start: float = param(0.0, "s", "gust start time", 0.0)
    duration: float = param(5.0, "s", "time at full amplitude", 0.0)
    rise_time: float = param(1.0, "s", "1-cos ramp time up and down", 0.0)
    speed_gain: float = param(
        0.5, "-", "relative speed change at full amplitude (+0.5 = +50 %)", -1.0, 5.0
    )
    direction_change: float = param(
        0.0, "rad", "direction change during the gust", -math.pi, math.pi
    )


@record
class DirectionChange:
    t_start: float = param(0.0, "s", "time the change starts", 0.0)
    ramp_time: float = param(0.0, "s", "linear ramp duration (0: a step)", 0.0)
    change: float = param(0.0, "rad", "lasting change of the wind direction", -math.pi, math.pi)


# The names of the fault syntax (docs/faults.md), defined here once: FaultSpec checks them,
# kite_gu.core.faults parses and injects with them.

#: The sensor streams a fault may act on (the fields of sensors.Measurements), each with the
#: fields a target ``stream.field`` names and the sample attribute each field is. A stream of
#: one field (the load cell's force) is named whole only.
STREAM_FIELDS: dict[str, dict[str, str]] = {
    "line_angles": {"azimuth": "phi", "elevation": "theta"},
    "drums": {"length": "lengths", "speed": "speeds"},
    "load_cell": {"force": "force"},
    "anemometer": {"speed": "speed", "direction": "direction"},
}
#: Kinds of a fault of a sensor stream (or of one field of it).
SENSOR_FAULTS = ("dropout", "nan", "inf", "stuck", "spike", "bias")
#: The actuators a fault may act on, each with the kinds that apply to it.
ACTUATOR_FAULTS: dict[str, tuple[str, ...]] = {
    "steering": ("stuck", "saturate"),
    "main_drum": ("limit",),
}
#: Kinds that act on a whole stream, not on one field of it.
WHOLE_STREAM_FAULTS = ("dropout", "stuck")
#: Kinds that take a VALUE (:attr:`FaultSpec.value`).
VALUE_FAULTS = ("spike", "bias", "saturate", "limit")
#: Kinds that last to the end of the run when no DURATION is given.
LASTING_FAULTS = ("bias", "limit")

#: Fault kinds sim_node injects (docs/faults.md); wind events are gusts/direction changes.
FAULT_KINDS = tuple(
    dict.fromkeys(SENSOR_FAULTS + tuple(k for kinds in ACTUATOR_FAULTS.values() for k in kinds))
)
#: What a fault acts on: a sensor stream, one field of it, or an actuator.
FAULT_TARGETS = tuple(
    target
    for stream, names in STREAM_FIELDS.items()
    for target in (stream, *(f"{stream}.{name}" for name in names if len(names) > 1))
) + tuple(ACTUATOR_FAULTS)


@record
class FaultSpec:
    """One injected fault (docs/faults.md): ``kind`` acting on ``target`` from ``start`` for
    ``duration`` seconds of sim time, with ``value`` where the kind needs one."""

    kind: str = choice("dropout", FAULT_KINDS, "what goes wrong")
    target: str = choice("line_angles", FAULT_TARGETS, "the sensor stream (or field) or actuator")
    start: float = param(0.0, "s", "sim time the fault begins", 0.0)
    duration: float = param(
        1.0, "s", "how long it lasts (1e9: to the end); a spike hits at least one sample", 0.0
    )
    value: float = param(
        0.0,
        "-",
        "spike/bias: offset added (SI unit of the field); saturate: sign of the stop (+1/-1); "
        "limit: torque bound [N m]",
    )


@cross_rule(FaultSpec)
def _fault_rules(f: FaultSpec, path: str) -> None:
    allowed = ACTUATOR_FAULTS.get(f.target, SENSOR_FAULTS)
    if f.kind not in allowed:
        raise ConfigError(
            f"{path}kind: {f.kind!r} does not apply to {f.target!r} (allowed: {', '.join(allowed)})"
        )
    if f.kind in WHOLE_STREAM_FAULTS and "." in f.target:
        raise ConfigError(f"{path}target: {f.kind} acts on a whole stream, not {f.target!r}")
    if f.kind == "saturate" and f.value not in (1.0, -1.0):
        raise ConfigError(f"{path}value: saturate needs +1 or -1 (the stop), got {f.value!r}")
    if f.kind == "limit" and not f.value > 0.0:
        raise ConfigError(f"{path}value: limit needs a torque bound > 0 N m, got {f.value!r}")
