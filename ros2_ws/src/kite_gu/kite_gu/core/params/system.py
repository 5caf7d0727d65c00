"""The whole parameter set :class:`SystemParams`, its cross-field rule, and the loaders that
build it from a YAML file or a mapping.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from .control import ControlParams
from .estimator import EstimatorParams
from .plant import (
    ActuatorParams,
    EnvironmentParams,
    MainDrumParams,
    SteeringDrumParams,
    TetherParams,
    WingParams,
)
from .schema import cross_rule, from_mapping, record, sub
from .schema import describe as _describe
from .sensors import SensorParams
from .sim import SimParams
from .wind import WindParams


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
    estimator: EstimatorParams = sub(EstimatorParams)
    control: ControlParams = sub(ControlParams)


@cross_rule(SystemParams)
def _system_rules(s: SystemParams, path: str) -> None:
    limit = s.actuator.delta_max * s.actuator.k_delta
    if limit >= s.wing.span:
        raise ConfigError(
            f"{path}actuator.delta_max: K_delta*delta_max = {limit} m must be "
            f"below the wing span {s.wing.span} m (roll psi = asin(delta/d_s))"
        )
    c = s.control
    if c.reeling.torque_max > s.main_drum.torque_max:
        raise ConfigError(
            f"{path}control.reeling.torque_max: {c.reeling.torque_max} N m exceeds the motor's "
            f"main_drum.torque_max {s.main_drum.torque_max} N m"
        )
    if c.supervisor.min_length <= s.sim.min_tether_length:
        raise ConfigError(
            f"{path}control.supervisor.min_length: {c.supervisor.min_length} m must be above "
            f"sim.min_tether_length {s.sim.min_tether_length} m"
        )
    if s.sim.initial.r < s.sim.min_tether_length:
        raise ConfigError(
            f"{path}sim.initial.r: {s.sim.initial.r} m is below "
            f"sim.min_tether_length {s.sim.min_tether_length} m"
        )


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


def describe(record_cls: type = SystemParams, prefix: str = "") -> list[tuple[str, ...]]:
    """Rows (dotted name, default, unit, range, description, source) of every field."""
    return _describe(record_cls, prefix)
