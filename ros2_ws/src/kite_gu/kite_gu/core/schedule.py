"""The settings schedule: ground-unit settings as functions of the estimated wind speed.

A schedule (issue 14; docs/optimization.md) holds, at a few wind speeds ``W0`` (at the
anemometer height, the axis the power-cycle optimization runs on), the values of some of the
:data:`SETTINGS`; between its points they are interpolated linearly, outside them the end
point's values hold. The supervisor (:class:`kite_gu.core.control.Supervisor`) reads it at the
start of every traction phase, on the *estimated* wind (``Estimate.wind_speed_anemometer``),
never on the simulated one, and keeps the settings for the whole cycle; the reeling gets the
reel-out factor through the supervisor's output (``ControlOutput.reel_out_factor``).

The file (YAML)::

    schedule:
      wind_speed: [4.0, 5.0, 6.0]          # [m/s], strictly increasing
      reel_out_factor: [1.8, 2.4, 2.2]     # one value per wind point, any subset of SETTINGS
      max_length: [120.0, 130.0, 140.0]

Every point must give valid parameters with the base configuration it is flown with
(:func:`load_schedule` checks, naming the field and the point); a setting not in the file
keeps the base configuration's value.

Plain Python: no ROS, no clock.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .ground_view import HIDDEN_SECTIONS, ground_view, is_ground_view
from .params import ControlParams, SystemParams, from_mapping, load_params, to_mapping

SETTINGS: tuple[tuple[str, str], ...] = (
    ("reel_out_factor", "control.reeling.traction_torque_factor"),
    ("target_elevation", "control.traction.target_elevation"),
    ("eight_width", "control.traction.target_azimuth"),
    ("min_length", "control.supervisor.min_length"),
    ("max_length", "control.supervisor.max_length"),
    ("reel_in_speed", "control.reeling.retraction_speed"),
    ("theta_ref", "control.theta_ref"),
    ("reel_in_full_azimuth", "control.transition.reel_in_full_azimuth"),
)
"""(name, parameter path) of each setting a schedule may hold: the decision variables of the
power-cycle optimization (kite_gu.optimize.variables takes its paths from here)"""

PATHS: dict[str, str] = dict(SETTINGS)
AXIS = "wind_speed"
"""the schedule's axis: the estimated wind speed at the anemometer height [m/s]"""


@dataclass(frozen=True)
class Schedule:
    """Settings at wind points; :meth:`at` interpolates (see the module docstring)."""

    wind_speed: tuple[float, ...]
    """[m/s] strictly increasing, at least one point"""
    settings: tuple[tuple[str, tuple[float, ...]], ...]
    """(name of :data:`SETTINGS`, its value at each wind point), in the order of SETTINGS"""

    def weights(self, w: float) -> tuple[int, int, float]:
        """``(i, j, a)``: the setting at wind ``w`` is ``(1 - a) x[i] + a x[j]`` (clamped to
        the end points: ``i == j`` outside the schedule)."""
        ws = self.wind_speed
        if not w == w:
            raise ValueError("the wind speed is not known (NaN)")
        if w <= ws[0]:
            return 0, 0, 0.0
        if w >= ws[-1]:
            n = len(ws) - 1
            return n, n, 0.0
        j = next(k for k in range(1, len(ws)) if ws[k] > w)
        i = j - 1
        return i, j, (w - ws[i]) / (ws[j] - ws[i])

    def at(self, w: float) -> dict[str, float]:
        """``{parameter path: value}`` at the wind speed ``w`` [m/s]."""
        i, j, a = self.weights(w)
        return {PATHS[name]: (1.0 - a) * xs[i] + a * xs[j] for name, xs in self.settings}

    def describe(self, t: float, w: float) -> str:
        """One line for a pick at time ``t`` [s] on the estimated wind ``w`` [m/s]: the
        settings flown from then on, under the file's names (what ``run.sh`` prints and the
        controller node logs)."""
        i, j, a = self.weights(w)
        got = ", ".join(f"{name} {(1.0 - a) * xs[i] + a * xs[j]:.4g}" for name, xs in self.settings)
        return f"schedule at t = {t:.1f} s, estimated W0 {w:.2f} m/s: {got}"

    def point(self, k: int) -> dict[str, float]:
        """``{parameter path: value}`` at the ``k``-th wind point."""
        return {PATHS[name]: xs[k] for name, xs in self.settings}

    def to_mapping(self) -> dict[str, Any]:
        """The file's content (``{"schedule": {...}}``), as :func:`load_schedule` reads it."""
        body: dict[str, Any] = {AXIS: list(self.wind_speed)}
        body.update({name: list(xs) for name, xs in self.settings})
        return {"schedule": body}


def apply(params: SystemParams, values: Mapping[str, float]) -> SystemParams:
    """``params`` with ``{parameter path: value}`` (``control.*``) set, validated as a whole
    (ConfigError). ``params`` may be a ground view (kite_gu.core.ground_view): then the result
    is one too, and the rules between the sections are checked with the simulated world's
    defaults standing in for the hidden sections (which no rule of the ground unit's settings
    reads)."""
    data = to_mapping(params.control)
    for path, v in values.items():
        if not path.startswith("control."):
            raise ConfigError(f"{path}: a schedule sets ground-unit settings (control.*) only")
        *inner, leaf = path.split(".")[1:]
        node = data
        for part in inner:
            node = node[part]
        node[leaf] = float(v)
    try:  # all at once: a rule between two settings (min_length < max_length) sees both
        control = from_mapping(ControlParams, data)
    except ConfigError as exc:
        raise ConfigError(f"control.{exc}") from None
    if is_ground_view(params):
        own = {
            f.name: getattr(params, f.name)
            for f in dataclasses.fields(SystemParams)
            if f.name not in HIDDEN_SECTIONS
        }
        own["control"] = control
        return ground_view(SystemParams(**own))
    return load_params(to_mapping(dataclasses.replace(params, control=control)))


def load_schedule(
    source: str | Path | Mapping[str, Any], base: SystemParams | None = None
) -> Schedule:
    """Read and check a schedule (a YAML file or its mapping): every field named in an error.

    Checked: a top-level ``schedule`` mapping; ``wind_speed`` a non-empty list of finite
    numbers, strictly increasing, above 0; every other key one of :data:`SETTINGS`, a list of
    finite numbers as long as ``wind_speed``; each point's settings valid parameters with
    ``base`` (default: the defaults).
    """
    where = ""
    if not isinstance(source, Mapping):
        import yaml

        path = Path(source)
        where = f"{path}: "
        try:
            source = yaml.safe_load(path.read_text())
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read the schedule ({exc.strerror})") from None
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(source, Mapping) or set(source) != {"schedule"}:
        got = sorted(source) if isinstance(source, Mapping) else type(source).__name__
        raise ConfigError(f"{where}expected one top-level key 'schedule', got {got}")
    body = source["schedule"]
    if not isinstance(body, Mapping):
        raise ConfigError(f"{where}schedule: expected a mapping, got {type(body).__name__}")
    if AXIS not in body:
        raise ConfigError(f"{where}schedule.{AXIS}: missing (the wind speeds [m/s])")
    ws = _numbers(body[AXIS], f"{where}schedule.{AXIS}")
    if not ws:
        raise ConfigError(f"{where}schedule.{AXIS}: at least one wind speed is needed")
    for k, w in enumerate(ws):
        if not w > 0.0:
            raise ConfigError(f"{where}schedule.{AXIS}[{k}]: {w} m/s, expected > 0")
        if k and not w > ws[k - 1]:
            raise ConfigError(
                f"{where}schedule.{AXIS}[{k}]: {w} m/s after {ws[k - 1]} m/s, expected "
                "strictly increasing"
            )
    unknown = sorted(set(body) - set(PATHS) - {AXIS})
    if unknown:
        raise ConfigError(
            f"{where}schedule.{unknown[0]}: not a scheduled setting (one of {', '.join(PATHS)})"
        )
    settings = []
    for name, _ in SETTINGS:
        if name not in body:
            continue
        xs = _numbers(body[name], f"{where}schedule.{name}")
        if len(xs) != len(ws):
            raise ConfigError(f"{where}schedule.{name}: {len(xs)} values for {len(ws)} wind speeds")
        settings.append((name, tuple(xs)))
    if not settings:
        raise ConfigError(f"{where}schedule: no setting given (any of {', '.join(PATHS)})")
    sched = Schedule(tuple(ws), tuple(settings))
    base = base if base is not None else SystemParams()
    for k, w in enumerate(ws):
        try:
            apply(base, sched.point(k))
        except ConfigError as exc:
            raise ConfigError(f"{where}schedule at {AXIS}[{k}] = {w:g} m/s: {exc}") from None
    return sched


def write_schedule(sched: Schedule, path: str | Path, header: str = "") -> None:
    """Write ``sched`` as a schedule file (``header``: comment lines put first)."""
    import yaml

    text = "".join(f"# {line}\n" for line in header.splitlines())
    body = sched.to_mapping()["schedule"]
    lines = ["schedule:"]
    for key, xs in body.items():
        lines.append(f"  {key}: [{', '.join(repr(float(x)) for x in xs)}]")
    text += "\n".join(lines) + "\n"
    assert yaml.safe_load(text) == sched.to_mapping()  # what is read back is what was written
    Path(path).write_text(text)


def _numbers(value: Any, name: str) -> list[float]:
    if not isinstance(value, Sequence) or isinstance(value, (str, bytes)):
        raise ConfigError(f"{name}: expected a list of numbers, got {value!r}")
    out = []
    for k, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{name}[{k}]: expected a finite number, got {v!r}")
        out.append(float(v))
    return out
