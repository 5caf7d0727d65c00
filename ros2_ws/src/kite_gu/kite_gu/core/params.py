"""Typed parameter records with documented defaults, units, ranges and sources.

Every field is declared with :func:`param`, which stores its unit, a one-line description, the
allowed range and where the default comes from. One generic mechanism validates any record and
loads it from a mapping (a YAML file), so a new field needs no new checking code. Errors are
:class:`~kite_gu.core.errors.ConfigError` and name the dotted field, the bad value and what is
allowed.

Defaults are the paper's tables where it gives a value (``tab:system_params``,
``tab:control_params_Ctrl``); the choices the paper leaves open are documented in each field's
``source`` and in ``docs/model.md``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TypeVar

from .errors import ConfigError

T = TypeVar("T")

PAPER_SYS = "paper, tab:system_params"
PAPER_CTRL = "paper, tab:control_params_Ctrl"


def record(cls: type[T]) -> type[T]:
    """Make ``cls`` a frozen dataclass that validates itself whenever it is constructed."""

    def post_init(self: Any) -> None:
        validate(self)

    cls.__post_init__ = post_init  # type: ignore[attr-defined]
    return dataclass(frozen=True)(cls)


def param(
    default: Any,
    unit: str,
    doc: str,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    source: str = "",
) -> Any:
    """Declare a record field with its unit, description, allowed range and source."""
    meta = {"unit": unit, "doc": doc, "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open}
    meta["source"] = source
    if isinstance(default, list):
        default = tuple(default)
    return field(default=default, metadata=meta)


def choice(default: str, choices: tuple[str, ...], doc: str, source: str = "") -> Any:
    """Declare a text field that must be one of ``choices``."""
    meta = {
        "unit": "",
        "doc": f"{doc} (one of {', '.join(choices)})",
        "choices": choices,
        "source": source,
    }
    return field(default=default, metadata=meta)


def sub(cls: type) -> Any:
    """Declare a nested record field defaulting to ``cls()``."""
    return field(default_factory=cls, metadata={"record": cls})


def seq(cls: type, doc: str) -> Any:
    """Declare a field holding a tuple of ``cls`` records (empty by default)."""
    return field(default=(), metadata={"items": cls, "doc": doc, "unit": "", "source": ""})


# --------------------------------------------------------------------------------------------
# Records
# --------------------------------------------------------------------------------------------

# Aerodynamic table of a 9 m^2 surf kite (public simulator data of the reference group; C_L
# there is already scaled by 0.8), see ../shared/notes/physics-and-control.md.
_AERO_ALPHA_DEG = (-8.5, 0.0, 6.0, 10.0, 14.0, 16.0, 18.0, 20.0)
_AERO_CL = (-0.118, 0.266, 0.522, 0.670, 0.792, 0.842, 0.867, 0.826)
_AERO_CD = (0.010, 0.013, 0.048, 0.083, 0.128, 0.154, 0.181, 0.218)
_AERO_SRC = "9 m^2 surf kite, public simulator data of the reference group (C_L scaled by 0.8)"


@record
class WingParams:
    area: float = param(9.0, "m^2", "effective wing area A", 0.0, lo_open=True, source=PAPER_SYS)
    span: float = param(2.7, "m", "wing span d_s", 0.0, lo_open=True, source=PAPER_SYS)
    mass: float = param(2.45, "kg", "wing mass m", 0.0, lo_open=True, source=PAPER_SYS)
    base_pitch: float = param(
        math.radians(-3.0),
        "rad",
        "base pitch alpha_0: angle of attack = alpha_0 + Delta_alpha (-3 deg)",
        math.radians(-10.0),
        math.radians(20.0),
        source="chosen: traction angle of attack about 12 deg, below the C_L peak (docs/model.md)",
    )
    parasitic_drag: float = param(
        0.06,
        "-",
        "drag coefficient added to the table's C_D (bridle, tubes, surface)",
        0.0,
        1.0,
        source="chosen: wing efficiency C_L/C_D about 4.3 at the operating angle of attack "
        "(paper: 4-6) and E_eq about 3.5-3.7 with 100-150 m of line (paper's fits: 3.2-3.7)",
    )
    aero_alpha: tuple[float, ...] = param(
        tuple(math.radians(a) for a in _AERO_ALPHA_DEG),
        "rad",
        "angle-of-attack breakpoints of the aerodynamic table (strictly increasing)",
        source=_AERO_SRC,
    )
    aero_cl: tuple[float, ...] = param(
        _AERO_CL, "-", "lift coefficient C_L at aero_alpha", source=_AERO_SRC
    )
    aero_cd: tuple[float, ...] = param(
        _AERO_CD, "-", "wing drag coefficient C_D at aero_alpha", 0.0, source=_AERO_SRC
    )


@record
class TetherParams:
    n_lines: int = param(
        3,
        "-",
        "number of lines (main + two steering lines)",
        1,
        3,
        source="paper, sec:SystemDescription",
    )
    diameter: float = param(0.003, "m", "line diameter d_t", 0.0, lo_open=True, source=PAPER_SYS)
    density: float = param(970.0, "kg/m^3", "line material density rho_t", 0.0, source=PAPER_SYS)
    drag_coefficient: float = param(
        1.2,
        "-",
        "line drag coefficient C_D,l (lumped into C_D,eq)",
        0.0,
        3.0,
        source="chosen in the usual 1.0-1.2 range of the reference group's models",
    )
    inertia_mass_fraction: float = param(
        1.0 / 3.0,
        "-",
        "share of the line mass added to the inertia of the point mass",
        0.0,
        1.0,
        source="straight rigid line rotating about the GU: kinetic energy m_t v^2/6",
    )
    gravity_mass_fraction: float = param(
        0.5,
        "-",
        "share of the line mass added to the gravity force on the point mass",
        0.0,
        1.0,
        source="uniform straight line: its weight acts at half the line length",
    )


@record
class EnvironmentParams:
    air_density: float = param(
        1.2, "kg/m^3", "air density rho", 0.0, lo_open=True, source=PAPER_SYS
    )
    gravity: float = param(
        9.81, "m/s^2", "gravitational acceleration g", 0.0, 20.0, source="standard"
    )


@record
class ActuatorParams:
    omega_cl: float = param(
        78.0,
        "rad/s",
        "actuation loop natural frequency omega_cl",
        0.0,
        lo_open=True,
        source=PAPER_CTRL,
    )
    zeta_cl: float = param(
        0.7, "-", "actuation loop damping zeta_cl", 0.0, lo_open=True, source=PAPER_CTRL
    )
    k_delta: float = param(
        1.0,
        "-",
        "mechanical actuation ratio K_delta (delta = K_delta delta_m)",
        0.0,
        lo_open=True,
        source=PAPER_CTRL,
    )
    delta_max: float = param(
        1.0,
        "m",
        "steering position limit |delta_m|",
        0.0,
        lo_open=True,
        source="chosen: the public simulator saturates the line "
        "difference at 1 m; must stay below the span",
    )
    delta_rate_max: float = param(
        3.0,
        "m/s",
        "steering rate limit |d delta_m / dt|",
        0.0,
        lo_open=True,
        source="chosen (not given by the paper)",
    )


@record
class MainDrumParams:
    radius: float = param(
        0.16,
        "m",
        "main drum radius r_d",
        0.0,
        lo_open=True,
        source="20 kW ground station of another group (notes)",
    )
    inertia: float = param(
        0.2,
        "kg m^2",
        "inertia J of drum, gear and generator at the drum",
        0.0,
        lo_open=True,
        source="20 kW ground station of another group",
    )
    torque_max: float = param(
        480.0,
        "N m",
        "motor torque limit |T_m| (3 kN of line force)",
        0.0,
        lo_open=True,
        source="chosen for the 10 kW generator",
    )
    power_max: float = param(
        10_000.0,
        "W",
        "motor power limit |T_m omega|",
        0.0,
        lo_open=True,
        source="paper, sec:SystemDescription (10 kW)",
    )
    friction: float = param(
        0.0, "N m s/rad", "viscous friction of the drum axis", 0.0, source="neglected by default"
    )


@record
class SteeringDrumParams:
    radius: float = param(0.1, "m", "steering drum radius", 0.0, lo_open=True, source="chosen")
    power_max: float = param(
        5_000.0,
        "W",
        "rated power of each steering motor",
        0.0,
        lo_open=True,
        source="paper, sec:SystemDescription (5 kW)",
    )
    tension_fraction: float = param(
        0.0,
        "-",
        "share of the line force carried by each steering line (reported loads only)",
        0.0,
        0.3,
        hi_open=True,
        source="the point-mass model puts the whole force on the main line",
    )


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


@record
class WindParams:
    speed: float = param(
        5.0,
        "m/s",
        "mean wind speed W0 at the reference height",
        0.0,
        40.0,
        source="paper, sec:results (W0 = 5 m/s)",
    )
    direction: float = param(
        0.0,
        "rad",
        "wind direction phi_W at the reference height (the "
        "direction the wind blows towards, from e_x)",
        -math.pi,
        math.pi,
        source="paper convention, eqn:L_W",
    )
    reference_height: float = param(
        5.0,
        "m",
        "height at which speed and direction are given",
        0.1,
        1000.0,
        source="anemometer height of the prototype",
    )
    shear_exponent: float = param(
        0.0,
        "-",
        "power-law shear W(z) = W0 (z/z_ref)^a (0: the paper's uniform wind)",
        0.0,
        1.0,
        source="paper, eqn:L_W",
    )
    min_height: float = param(
        0.5, "m", "heights below this use the wind at this height", 0.01, 100.0
    )
    veer: float = param(
        0.0, "rad/m", "direction change with height above the reference", -0.05, 0.05
    )
    turbulence_intensity: float = param(
        0.0, "-", "std of each relative turbulence component", 0.0, 1.0
    )
    turbulence_time_constant: float = param(
        4.0, "s", "correlation time of the turbulence (first-order Gauss-Markov)", 0.0, lo_open=True
    )
    vertical_turbulence_ratio: float = param(
        0.5, "-", "vertical/longitudinal turbulence std", 0.0, 2.0
    )
    gusts: tuple[Gust, ...] = seq(Gust, "gust events")
    direction_changes: tuple[DirectionChange, ...] = seq(DirectionChange, "direction changes")


@record
class LineAngleSensorParams:
    noise_std: float = param(0.0035, "rad", "white noise std on phi and theta (0.2 deg)", 0.0)
    bias_phi: float = param(0.0, "rad", "constant bias on phi", -0.5, 0.5)
    bias_theta: float = param(0.0, "rad", "constant bias on theta", -0.5, 0.5)
    rate_hz: float = param(100.0, "Hz", "sample rate", 0.0, 10_000.0, lo_open=True)


@record
class EncoderParams:
    length_noise_std: float = param(0.002, "m", "white noise std on each line length", 0.0)
    speed_noise_std: float = param(0.02, "m/s", "white noise std on each line speed", 0.0)
    length_bias: float = param(0.0, "m", "constant bias on each line length", -10.0, 10.0)
    rate_hz: float = param(100.0, "Hz", "sample rate", 0.0, 10_000.0, lo_open=True)


@record
class LoadCellParams:
    noise_std: float = param(5.0, "N", "white noise std on the main line force", 0.0)
    bias: float = param(0.0, "N", "constant bias", -1000.0, 1000.0)
    rate_hz: float = param(100.0, "Hz", "sample rate", 0.0, 10_000.0, lo_open=True)


@record
class AnemometerParams:
    height: float = param(
        5.0, "m", "mounting height", 0.1, 100.0, source="paper, fig:GS1_front (about 5 m)"
    )
    speed_noise_std: float = param(0.1, "m/s", "white noise std on the speed", 0.0)
    direction_noise_std: float = param(0.03, "rad", "white noise std on the direction", 0.0)
    speed_bias: float = param(0.0, "m/s", "constant speed bias", -10.0, 10.0)
    direction_bias: float = param(0.0, "rad", "constant direction bias", -math.pi, math.pi)
    rate_hz: float = param(10.0, "Hz", "sample rate", 0.0, 1000.0, lo_open=True)


@record
class SensorParams:
    line_angle: LineAngleSensorParams = sub(LineAngleSensorParams)
    encoders: EncoderParams = sub(EncoderParams)
    load_cell: LoadCellParams = sub(LoadCellParams)
    anemometer: AnemometerParams = sub(AnemometerParams)


@record
class InitialState:
    theta: float = param(0.5, "rad", "elevation", 0.0, math.pi / 2, lo_open=True, hi_open=True)
    phi: float = param(0.0, "rad", "azimuth", -math.pi, math.pi)
    r: float = param(50.0, "m", "tether length (line released)", 1.0, 1000.0)
    theta_dot: float = param(0.0, "rad/s", "elevation rate", -10.0, 10.0)
    phi_dot: float = param(0.0, "rad/s", "azimuth rate", -10.0, 10.0)
    r_dot: float = param(0.0, "m/s", "reel-out speed", -20.0, 20.0)
    delta: float = param(0.0, "m", "initial steering position delta_m", -5.0, 5.0)


@record
class SimParams:
    step: float = param(
        0.002,
        "s",
        "fixed integration step (RK4)",
        1e-5,
        0.05,
        source="chosen: |lambda| h < 0.4 for the fastest modes (docs/model.md)",
    )
    seed: int = param(0, "-", "seed of turbulence and sensor noise", 0, 2**32 - 1)
    min_tether_length: float = param(2.0, "m", "the run ends below this line length", 0.1)
    max_elevation: float = param(
        1.50,
        "rad",
        "the run ends above this elevation (the spherical coordinates are singular at the zenith)",
        0.5,
        math.pi / 2,
        hi_open=True,
    )
    initial: InitialState = sub(InitialState)


@record
class ControlParams:
    """Controller gains of ``tab:control_params_Ctrl`` (used by the control issue)."""

    traction_gain: float = param(
        0.056, "m/rad", "gamma feedback gain K_c (traction)", 0.0, lo_open=True, source=PAPER_CTRL
    )
    retraction_gain: float = param(
        0.28,
        "m/rad",
        "gamma_r feedback gain K_c (retraction)",
        0.0,
        lo_open=True,
        source=PAPER_CTRL,
    )
    k_theta: float = param(
        -2.5,
        "-",
        "gamma_r reference gain K_theta (retraction), < 0",
        hi=0.0,
        hi_open=True,
        source=PAPER_CTRL,
    )
    k_sf: tuple[float, ...] = param(
        (-1.4, -4.6),
        "m/rad, m s/rad",
        "state feedback gains [k1, k2] as printed in the paper",
        source=PAPER_CTRL,
    )
    theta_ref: float = param(
        1.0,
        "rad",
        "elevation reference in retraction",
        0.0,
        math.pi / 2,
        lo_open=True,
        hi_open=True,
        source=PAPER_CTRL,
    )


@record
class SystemParams:
    wing: WingParams = sub(WingParams)
    tether: TetherParams = sub(TetherParams)
    environment: EnvironmentParams = sub(EnvironmentParams)
    actuator: ActuatorParams = sub(ActuatorParams)
    main_drum: MainDrumParams = sub(MainDrumParams)
    steering_drums: SteeringDrumParams = sub(SteeringDrumParams)
    wind: WindParams = sub(WindParams)
    sensors: SensorParams = sub(SensorParams)
    sim: SimParams = sub(SimParams)
    control: ControlParams = sub(ControlParams)


# --------------------------------------------------------------------------------------------
# Validation and loading
# --------------------------------------------------------------------------------------------


def _range_text(meta: Mapping[str, Any]) -> str:
    lo, hi = meta.get("lo"), meta.get("hi")
    left = "(" if meta.get("lo_open") else "["
    right = ")" if meta.get("hi_open") or hi is None else "]"
    left = "(" if lo is None else left
    return f"{left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"


def _check_number(path: str, value: Any, meta: Mapping[str, Any], want_int: bool) -> None:
    unit = meta.get("unit", "")
    kind = "an integer" if want_int else "a number"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ""
        if isinstance(value, str):
            try:
                float(value)
                hint = " (YAML reads numbers like 1e3 as text: write 1.0e3)"
            except ValueError:
                pass
        raise ConfigError(
            f"{path}: expected {kind} [{unit}], got {value!r} ({type(value).__name__}){hint}"
        )
    if want_int and not isinstance(value, int):
        raise ConfigError(f"{path}: expected an integer, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{path}: must be finite, got {value!r}")
    lo, hi = meta.get("lo"), meta.get("hi")
    below = lo is not None and (value <= lo if meta.get("lo_open") else value < lo)
    above = hi is not None and (value >= hi if meta.get("hi_open") else value > hi)
    if below or above:
        raise ConfigError(
            f"{path}: {value!r} [{unit}] is outside the allowed range {_range_text(meta)}"
        )


def _field_type(f: dataclasses.Field) -> str:
    return f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))


def validate(record: Any, path: str = "") -> None:
    """Validate a record (recursively): types, ranges, then cross-field rules."""
    for f in fields(record):
        value = getattr(record, f.name)
        p = f"{path}{f.name}"
        if "record" in f.metadata:
            if not isinstance(value, f.metadata["record"]):
                raise ConfigError(f"{p}: expected a {f.metadata['record'].__name__} record")
            continue  # a nested record validated itself when it was constructed
        if "items" in f.metadata:
            if not isinstance(value, tuple) or not all(
                isinstance(v, f.metadata["items"]) for v in value
            ):
                raise ConfigError(f"{p}: expected a list of {f.metadata['items'].__name__}")
            continue
        if "choices" in f.metadata:
            if value not in f.metadata["choices"]:
                raise ConfigError(
                    f"{p}: {value!r} is not allowed (one of {', '.join(f.metadata['choices'])})"
                )
            continue
        ftype = _field_type(f)
        if ftype.startswith("tuple"):
            if not isinstance(value, tuple) or not value:
                raise ConfigError(f"{p}: expected a non-empty list of numbers, got {value!r}")
            for i, v in enumerate(value):
                _check_number(f"{p}[{i}]", v, f.metadata, want_int=False)
        else:
            _check_number(p, value, f.metadata, want_int=(ftype == "int"))
    rule = _CROSS_RULES.get(type(record))
    if rule is not None:
        rule(record, path)


def _wing_rules(w: WingParams, path: str) -> None:
    n = len(w.aero_alpha)
    if len(w.aero_cl) != n or len(w.aero_cd) != n or n < 2:
        raise ConfigError(
            f"{path}aero_alpha/aero_cl/aero_cd: need equal lengths >= 2, got "
            f"{n}, {len(w.aero_cl)}, {len(w.aero_cd)}"
        )
    if any(b <= a for a, b in zip(w.aero_alpha, w.aero_alpha[1:], strict=False)):
        raise ConfigError(f"{path}aero_alpha: must be strictly increasing, got {w.aero_alpha}")


def _control_rules(c: ControlParams, path: str) -> None:
    if len(c.k_sf) != 2:
        raise ConfigError(f"{path}k_sf: expected two gains [k1, k2], got {c.k_sf}")


def _system_rules(s: SystemParams, path: str) -> None:
    limit = s.actuator.delta_max * s.actuator.k_delta
    if limit >= s.wing.span:
        raise ConfigError(
            f"{path}actuator.delta_max: K_delta*delta_max = {limit} m must be "
            f"below the wing span {s.wing.span} m (roll psi = asin(delta/d_s))"
        )
    if s.sim.initial.r < s.sim.min_tether_length:
        raise ConfigError(
            f"{path}sim.initial.r: {s.sim.initial.r} m is below "
            f"sim.min_tether_length {s.sim.min_tether_length} m"
        )


_CROSS_RULES = {WingParams: _wing_rules, ControlParams: _control_rules, SystemParams: _system_rules}


def _build(cls: type[T], data: Any, path: str) -> T:
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"{path.rstrip('.') or 'parameters'}: expected a mapping, got {type(data).__name__}"
        )
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(
            f"{path}{unknown[0]}: unknown parameter (known here: {', '.join(sorted(known))})"
        )
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        f = known[name]
        p = f"{path}{name}"
        if "record" in f.metadata:
            kwargs[name] = _build(f.metadata["record"], value, p + ".")
        elif "items" in f.metadata:
            if not isinstance(value, list):
                raise ConfigError(f"{p}: expected a list of mappings, got {value!r}")
            kwargs[name] = tuple(
                _build(f.metadata["items"], v, f"{p}[{i}].") for i, v in enumerate(value)
            )
        elif isinstance(value, list):
            kwargs[name] = tuple(value)
        else:
            kwargs[name] = value
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        raise ConfigError(f"{path}{exc}") from None


def from_mapping(cls: type[T], data: Mapping[str, Any] | None) -> T:
    """Build and validate a record of type ``cls`` from a (nested) mapping."""
    return _build(cls, data, "")


def load_params(source: str | Path | Mapping[str, Any] | None = None) -> SystemParams:
    """Load :class:`SystemParams` from a YAML file or a mapping; missing keys keep defaults."""
    if source is None:
        return SystemParams()
    if isinstance(source, Mapping):
        return from_mapping(SystemParams, source)
    import yaml

    path = Path(source)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read parameter file ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from None
    try:
        return from_mapping(SystemParams, data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def to_mapping(record: Any) -> dict[str, Any]:
    """Plain nested dict of a record (tuples as lists), suitable for YAML or JSON."""
    out: dict[str, Any] = {}
    for f in fields(record):
        value = getattr(record, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = to_mapping(value)
        elif isinstance(value, tuple):
            out[f.name] = [to_mapping(v) if dataclasses.is_dataclass(v) else v for v in value]
        else:
            out[f.name] = value
    return out


def replace_path(record: T, dotted: str, value: Any, _prefix: str = "") -> T:
    """Copy of ``record`` with the field at ``dotted`` (e.g. ``"wind.speed"``) set to
    ``value``, validated; errors name the whole dotted path."""
    head, _, rest = dotted.partition(".")
    if head not in {f.name for f in fields(record)}:
        raise ConfigError(f"{_prefix}{dotted}: unknown parameter")
    if rest:
        inner = replace_path(getattr(record, head), rest, value, f"{_prefix}{head}.")
        return dataclasses.replace(record, **{head: inner})
    try:
        return dataclasses.replace(
            record, **{head: tuple(value) if isinstance(value, list) else value}
        )
    except ConfigError as exc:
        raise ConfigError(f"{_prefix}{exc}") from None


def describe(record_cls: type = SystemParams, prefix: str = "") -> list[tuple[str, ...]]:
    """Rows (dotted name, default, unit, range, description, source) of every field."""
    rows: list[tuple[str, ...]] = []
    default = record_cls()
    for f in fields(record_cls):
        name = f"{prefix}{f.name}"
        if "record" in f.metadata:
            rows += describe(f.metadata["record"], name + ".")
            continue
        value = getattr(default, f.name)
        if "items" in f.metadata:
            rows.append((name, "[]", "", "", f.metadata["doc"], ""))
            rows += describe(f.metadata["items"], name + "[i].")
            continue
        if isinstance(value, str):
            shown = value
        elif isinstance(value, tuple):
            shown = "[" + ", ".join(f"{v:.4g}" for v in value) + "]"
        else:
            shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        meta = f.metadata
        rng = _range_text(meta) if meta.get("lo") is not None or meta.get("hi") is not None else ""
        rows.append((name, shown, meta["unit"], rng, meta["doc"], meta.get("source", "")))
    return rows
