"""The decision variables of the power-cycle optimization and their bounds.

Each variable is one parameter of the ground unit's controllers (never of the simulated world:
what is optimized is what a real ground unit can set), with bounds (docs/optimization.md and
:func:`table` give each bound's reason; the hardware's torque and power limits are constraints
of the objective, not bounds). The optimizer works on
the unit cube: :func:`encode` and :func:`decode` map a settings vector to ``[0, 1]^n`` and back;
:func:`apply` puts a settings vector into a :class:`SystemParams` and validates the whole.

Not here, and why: the wing's pitch per phase (the paper's "active pitch strategies"). The model
has one fixed ``wing.base_pitch``, a property of the simulated wing, not a ground-unit input.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kite_gu.core.errors import ConfigError
from kite_gu.core.params import SystemParams, load_params, replace_path, to_mapping


@dataclass(frozen=True)
class Variable:
    """One decision variable: the parameter it sets and its bounds (SI units, radians)."""

    name: str
    path: str
    lower: float
    upper: float
    why: str
    """where the bounds come from"""


MIN_LINE_RANGE = 30.0
"""[m] the traction reels out at least this much line (max_length - min_length; chosen)"""
MAX_LINE_LENGTH = 200.0
"""[m] the drum's line capacity assumed here (the paper's prototype flies 50-150 m)"""

VARIABLES: tuple[Variable, ...] = (
    Variable(
        "reel_out_factor",
        "control.reeling.traction_torque_factor",
        0.4,
        2.5,
        "chosen about the law (1); whatever the factor, the torque stays within "
        "control.reeling.torque_max (below the drum's main_drum.torque_max)",
    ),
    Variable(
        "target_elevation",
        "control.traction.target_elevation",
        0.3,
        0.8,
        "chosen about the default 0.5 rad; the envelope's minimum elevation (0.25 rad) is a "
        "constraint, not a bound",
    ),
    Variable(
        "eight_width",
        "control.traction.target_azimuth",
        0.15,
        0.6,
        "half the figure-eight's width in azimuth; chosen about the default 0.3 rad (the "
        "reference group's public simulator)",
    ),
    Variable(
        "min_length",
        "control.supervisor.min_length",
        30.0,
        90.0,
        "chosen about the paper's 50 m",
    ),
    Variable(
        "max_length",
        "control.supervisor.max_length",
        80.0,
        MAX_LINE_LENGTH,
        "up to the drum's assumed line capacity (200 m; the paper's prototype flies 50-150 m)",
    ),
    Variable(
        "reel_in_speed",
        "control.reeling.retraction_speed",
        -6.0,
        -0.5,
        "the requested retraction speed (< 0: in), flown or slower (reel_in_schedule); "
        "0.5 m/s is control.reeling.min_reel_in_speed, 6 m/s chosen",
    ),
    Variable(
        "theta_ref",
        "control.theta_ref",
        0.7,
        1.3,
        "chosen about the paper's 1 rad, below the supervisor's max_elevation (1.35 rad)",
    ),
    Variable(
        "reel_in_full_azimuth",
        "control.transition.reel_in_full_azimuth",
        0.6,
        2.0,
        "where the transition's reel-in ramp reaches the retraction speed (it starts at "
        "control.transition.reel_in_start_azimuth, 0.3 rad); chosen about the default 1.4 rad",
    ),
)


def field_meta(path: str) -> Mapping[str, Any]:
    """The declared metadata (unit, range, doc) of parameter ``path`` of :class:`SystemParams`."""
    cls: Any = SystemParams
    meta: Mapping[str, Any] = {}
    for part in path.split("."):
        fields = {f.name: f for f in dataclasses.fields(cls)}
        if part not in fields:
            raise ConfigError(f"{path}: no parameter {part!r}")
        meta = fields[part].metadata
        cls = meta.get("record", None)
    return meta


def check_bounds(variables: Sequence[Variable] = VARIABLES) -> None:
    """Every variable's bounds inside the range its parameter allows (``ConfigError`` if not)."""
    for v in variables:
        meta = field_meta(v.path)
        lo, hi = meta.get("lo"), meta.get("hi")
        if not v.lower < v.upper:
            raise ConfigError(f"{v.name}: lower bound {v.lower} not below upper {v.upper}")
        if (lo is not None and v.lower < lo) or (hi is not None and v.upper > hi):
            raise ConfigError(
                f"{v.name}: bounds [{v.lower}, {v.upper}] outside {v.path}'s range [{lo}, {hi}]"
            )


def values(params: SystemParams, variables: Sequence[Variable] = VARIABLES) -> np.ndarray:
    """The settings vector of ``params``."""
    out = []
    for v in variables:
        node = params
        for part in v.path.split("."):
            node = getattr(node, part)
        out.append(float(node))
    return np.asarray(out, dtype=float)


def encode(x: Sequence[float], variables: Sequence[Variable] = VARIABLES) -> np.ndarray:
    """Settings -> the unit cube (0: lower bound, 1: upper)."""
    lo = np.array([v.lower for v in variables])
    hi = np.array([v.upper for v in variables])
    return (np.asarray(x, dtype=float) - lo) / (hi - lo)


def decode(u: Sequence[float], variables: Sequence[Variable] = VARIABLES) -> np.ndarray:
    """The unit cube -> settings (clipped to the bounds)."""
    lo = np.array([v.lower for v in variables])
    hi = np.array([v.upper for v in variables])
    return lo + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * (hi - lo)


def coupling(x: Sequence[float], variables: Sequence[Variable] = VARIABLES) -> dict[str, float]:
    """How far the settings break the rules between variables (0 where kept): the line range
    at least :data:`MIN_LINE_RANGE` [m]."""
    by = {v.name: float(xi) for v, xi in zip(variables, x, strict=True)}
    out: dict[str, float] = {}
    if "min_length" in by and "max_length" in by:
        short = MIN_LINE_RANGE - (by["max_length"] - by["min_length"])
        out["line_range"] = max(0.0, short) / MIN_LINE_RANGE
    return out


def apply(
    params: SystemParams, x: Sequence[float], variables: Sequence[Variable] = VARIABLES
) -> SystemParams:
    """``params`` with the settings ``x`` (validated as a whole; ``ConfigError`` naming the
    variable if a value is refused or out of its bounds)."""
    if len(x) != len(variables):
        raise ConfigError(f"expected {len(variables)} settings, got {len(x)}")
    for v, xi in zip(variables, x, strict=True):
        xi = float(xi)
        if not (math.isfinite(xi) and v.lower <= xi <= v.upper):
            raise ConfigError(f"{v.name} = {xi!r} outside its bounds [{v.lower}, {v.upper}]")
        try:
            params = replace_path(params, v.path, xi)
        except ConfigError as exc:
            raise ConfigError(f"{v.name}: {exc}") from None
    return load_params(to_mapping(params))


def as_dict(x: Sequence[float], variables: Sequence[Variable] = VARIABLES) -> dict[str, float]:
    """``{parameter path: value}`` of a settings vector."""
    return {v.path: float(xi) for v, xi in zip(variables, x, strict=True)}


def table(variables: Sequence[Variable] = VARIABLES) -> str:
    """The variables as a Markdown table (docs/optimization.md holds it; a test checks)."""
    rows = ["| variable | parameter | lower | upper | default | why these bounds |"]
    rows.append("|---|---|---|---|---|---|")
    x0 = values(SystemParams(), variables)
    for v, d in zip(variables, x0, strict=True):
        unit = field_meta(v.path).get("unit", "")
        unit = "" if unit in ("", "-") else f" {unit}"
        rows.append(
            f"| `{v.name}` | `{v.path}` | {v.lower:g}{unit} | {v.upper:g}{unit} | {d:g}{unit} "
            f"| {v.why} |"
        )
    return "\n".join(rows) + "\n"
