"""Fault injection: the text syntax of a fault, and what a fault does to the samples and
commands passing between the simulated ground unit and its controllers (docs/faults.md).

Plain Python: time is an argument, nothing here reads a clock. sim_node and the in-process
runner wrap the simulator with the same :class:`FaultInjector`, so a fault does the same in
both. Wind faults are wind events of the wind model (``wind.gusts``,
``wind.direction_changes``); process faults (a node killed or stopped) are carried out by
``scripts/full_cycle.sh`` and only parsed here.

Syntax (times in seconds of sim time unless noted; ``[...]`` optional)::

    KIND:TARGET@START[+DURATION][=VALUE]   sensor or actuator fault (FaultSpec)
    gust@START[+DURATION][=GAIN]           wind speed step x(1 + GAIN), default +50 % for 5 s
    wind_shift@START[+RAMP]=ANGLE          lasting change of the wind direction [rad]
    kill:NODE@START[+RESTART]              SIGKILL NODE (estimator, controller or reeling
                                           node), restart it RESTART s (wall) later
                                           (default 2 s; +0: never)
    stop:NODE@START+DURATION               SIGSTOP NODE, SIGCONT DURATION s (wall) later

Sensor kinds ``dropout``, ``nan``, ``inf``, ``stuck``, ``spike``, ``bias`` act on
``line_angles[.azimuth|.elevation]``, ``drums[.length|.speed]``, ``load_cell``,
``anemometer[.speed|.direction]``; actuator kinds ``stuck`` and ``saturate`` (VALUE +1 or -1)
on ``steering``, ``limit`` (VALUE: torque bound [N m]) on ``main_drum``. A missing DURATION
means 1 s (a spike: one sample; a bias, a limit: to the end of the run).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

from .errors import ConfigError
from .params import DirectionChange, FaultSpec, Gust, SystemParams
from .params.faults import ACTUATOR_FAULTS, LASTING_FAULTS, STREAM_FIELDS, VALUE_FAULTS
from .sensors import Measurements

#: Nodes a process fault may name: any may be stopped; the controllers may be killed and
#: restarted (a killed sim_node would take the simulated world with it, a killed recorder is
#: the bag-recovery case of docs/faults.md).
NODES = ("sim_node", "estimator_node", "controller_node", "reeling_node", "recorder_node")
KILLABLE = ("estimator_node", "controller_node", "reeling_node")
FOREVER = 1e9  # [s] duration of a lasting fault
SPIKE_DURATION = 1e-6  # [s] a spike without a duration hits the first sample at or after START

_SPEC = re.compile(
    r"^(?P<kind>[a-z_]+)(?::(?P<target>[a-z_.]+))?@(?P<start>[^+=]+)"
    r"(?:\+(?P<duration>[^=]+))?(?:=(?P<value>.+))?$"
)


@dataclass(frozen=True)
class ProcessFault:
    """A node killed (``kill``) or stopped (``stop``) at sim time ``start``; ``duration`` is
    the wall time until its restart or SIGCONT (``kill`` with 0: never restarted)."""

    kind: str
    node: str
    start: float
    duration: float

    def text(self) -> str:
        return f"{self.kind}:{self.node}@{self.start:g}+{self.duration:g}"


Fault = FaultSpec | Gust | DirectionChange | ProcessFault


def _number(text: str | None, what: str, spec: str, default: float | None = None) -> float:
    if text is None:
        if default is None:
            raise ConfigError(f"fault {spec!r}: {what} is missing")
        return default
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(f"fault {spec!r}: {what} must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise ConfigError(f"fault {spec!r}: {what} must be finite, got {text!r}")
    return v


def parse_fault(spec: str) -> Fault:
    """One fault from its text (module docstring); :class:`ConfigError` naming what is wrong."""
    text = spec.strip()
    m = _SPEC.match(text)
    if m is None:
        raise ConfigError(
            f"fault {spec!r}: expected KIND:TARGET@START[+DURATION][=VALUE], gust@START..., "
            "wind_shift@START...=ANGLE, kill:NODE@START or stop:NODE@START+DURATION "
            "(docs/faults.md)"
        )
    kind, target = m["kind"], m["target"]
    start = _number(m["start"], "START", spec)
    if start < 0.0:
        raise ConfigError(f"fault {spec!r}: START must be >= 0 s, got {start:g}")
    if kind == "gust":
        if target:
            raise ConfigError(f"fault {spec!r}: a gust has no target")
        duration = _number(m["duration"], "DURATION", spec, 5.0)
        gain = _number(m["value"], "GAIN", spec, 0.5)
        # a step (no 1-cos ramp); the wind is held over each control period anyway
        return Gust(t_start=start, duration=duration, rise_time=0.0, speed_gain=gain)
    if kind == "wind_shift":
        if target:
            raise ConfigError(f"fault {spec!r}: a wind shift has no target")
        ramp = _number(m["duration"], "RAMP", spec, 0.0)
        return DirectionChange(
            t_start=start, ramp_time=ramp, change=_number(m["value"], "ANGLE", spec)
        )
    if kind in ("kill", "stop"):
        nodes = KILLABLE if kind == "kill" else NODES
        if target not in nodes:
            raise ConfigError(f"fault {spec!r}: NODE must be one of {', '.join(nodes)}")
        if m["value"] is not None:
            raise ConfigError(f"fault {spec!r}: {kind} takes no =VALUE")
        duration = _number(m["duration"], "DURATION", spec, 2.0 if kind == "kill" else None)
        if duration < 0.0 or (kind == "stop" and duration <= 0.0):
            raise ConfigError(f"fault {spec!r}: DURATION must be > 0 s, got {duration:g}")
        return ProcessFault(kind, target, start, duration)
    if not target:
        raise ConfigError(f"fault {spec!r}: {kind} needs a target (KIND:TARGET@START)")
    lasting = kind in LASTING_FAULTS
    default_d = FOREVER if lasting else SPIKE_DURATION if kind == "spike" else 1.0
    duration = _number(m["duration"], "DURATION", spec, default_d)
    needs_value = kind in VALUE_FAULTS
    if not needs_value and m["value"] is not None:
        raise ConfigError(f"fault {spec!r}: {kind} takes no =VALUE")
    value = _number(m["value"], "VALUE", spec) if needs_value else 0.0
    try:
        return FaultSpec(kind=kind, target=target, start=start, duration=duration, value=value)
    except ConfigError as exc:
        raise ConfigError(f"fault {spec!r}: {exc}") from None


def fault_text(f: Fault) -> str:
    """The text form of a parsed fault (parse_fault(fault_text(f)) == f)."""
    if isinstance(f, ProcessFault):
        return f.text()
    if isinstance(f, Gust):
        return f"gust@{f.t_start:g}+{f.duration:g}={f.speed_gain:g}"
    if isinstance(f, DirectionChange):
        return f"wind_shift@{f.t_start:g}+{f.ramp_time:g}={f.change:g}"
    value = f"={f.value:g}" if f.kind in VALUE_FAULTS else ""
    return f"{f.kind}:{f.target}@{f.start:g}+{f.duration:g}{value}"


def with_faults(params: SystemParams, specs: list[str]) -> tuple[SystemParams, list[ProcessFault]]:
    """``params`` with the sensor/actuator faults of ``specs`` added to ``sim.faults`` and the
    wind faults to the wind events; the process faults are returned for the caller to run."""
    sim_faults = list(params.sim.faults)
    gusts = list(params.wind.gusts)
    changes = list(params.wind.direction_changes)
    procs: list[ProcessFault] = []
    for spec in specs:
        f = parse_fault(spec)
        if isinstance(f, FaultSpec):
            sim_faults.append(f)
        elif isinstance(f, Gust):
            gusts.append(f)
        elif isinstance(f, DirectionChange):
            changes.append(f)
        else:
            procs.append(f)
    wind = dataclasses.replace(params.wind, gusts=tuple(gusts), direction_changes=tuple(changes))
    sim = dataclasses.replace(params.sim, faults=tuple(sim_faults))
    return dataclasses.replace(params, wind=wind, sim=sim), procs


# --------------------------------------------------------------------------------- injection
def _shift(value, add: float):
    if isinstance(value, tuple):
        return tuple(v + add for v in value)
    return value + add


def _const(value, c: float):
    if isinstance(value, tuple):
        return tuple(c for _ in value)
    return c


class FaultInjector:
    """Applies :attr:`SimParams.faults` to the samples leaving the simulator and to the
    commands entering it. A fault is active for samples stamped (or steps starting) in
    ``[start, start + duration)``, a spike for at least the first sample at or after
    ``start``."""

    def __init__(self, faults: tuple[FaultSpec, ...], delta_max: float) -> None:
        self.faults = tuple(faults)
        self._texts = [fault_text(f) for f in self.faults]  # sim_node asks every step
        self.delta_max = delta_max
        self._sensor = [f for f in self.faults if f.target not in ACTUATOR_FAULTS]
        self._steering = [f for f in self.faults if f.target == "steering"]
        self._drum = [f for f in self.faults if f.target == "main_drum"]
        self._last: dict[str, object] = {}  # last sample per stream before any fault
        self._held: dict[int, object] = {}  # stuck: the value held, per fault
        self._spiked: set[int] = set()  # spikes that hit their sample
        self._stuck_delta: dict[int, float] = {}
        self._last_delta = 0.0

    @staticmethod
    def _active(f: FaultSpec, t: float) -> bool:
        return f.start <= t < f.start + f.duration

    def active(self, t: float) -> list[str]:
        """Text of the faults active at ``t``."""
        return [
            text for f, text in zip(self.faults, self._texts, strict=True) if self._active(f, t)
        ]

    # ------------------------------------------------------------------------------ samples
    def measurements(self, meas: Measurements) -> Measurements:
        """The samples as the controllers see them (``None`` where a dropout removed one)."""
        if not self._sensor:
            return meas
        out = {}
        for stream in STREAM_FIELDS:
            sample = getattr(meas, stream)
            out[stream] = None if sample is None else self._sample(stream, sample)
        return Measurements(**out)

    def _sample(self, stream: str, s):
        raw = s
        for i, f in enumerate(self._sensor):
            name, _, field = f.target.partition(".")
            if name != stream:
                continue
            t = s.stamp
            hit = self._active(f, t)
            if f.kind == "spike" and not hit and t >= f.start and i not in self._spiked:
                hit = True  # the first sample after a spike shorter than the sample period
            if not hit:
                continue
            if f.kind == "dropout":
                self._last[stream] = raw
                return None
            if f.kind == "stuck":
                held = self._held.setdefault(i, self._last.get(stream, raw))
                s = dataclasses.replace(held, stamp=t)
                continue
            fields = [STREAM_FIELDS[stream][field]] if field else STREAM_FIELDS[stream].values()
            change = {}
            for attr in fields:
                v = getattr(s, attr)
                if f.kind == "nan":
                    change[attr] = _const(v, math.nan)
                elif f.kind == "inf":
                    change[attr] = _const(v, math.inf)
                else:  # spike, bias
                    change[attr] = _shift(v, f.value)
            if f.kind == "spike":
                self._spiked.add(i)
            s = dataclasses.replace(s, **change)
        self._last[stream] = raw
        return s

    # ----------------------------------------------------------------------------- commands
    def commands(self, t: float, delta_ref: float, torque: float) -> tuple[float, float]:
        """The steering reference and drum torque the actuators act on over the step that
        starts at ``t``."""
        for i, f in enumerate(self._steering):
            if not self._active(f, t):
                continue
            if f.kind == "stuck":
                delta_ref = self._stuck_delta.setdefault(i, self._last_delta)
            else:  # saturate
                delta_ref = f.value * self.delta_max
        for f in self._drum:
            if self._active(f, t):
                torque = max(-f.value, min(f.value, torque))
        self._last_delta = delta_ref
        return delta_ref, torque
