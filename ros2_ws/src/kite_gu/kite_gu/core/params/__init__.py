"""Typed parameter records with documented defaults, units, ranges and sources.

Every field is declared with :func:`param`, which stores its unit, a one-line description, the
allowed range and where the default comes from. One generic mechanism validates any record and
loads it from a mapping (a YAML file), so a new field needs no new checking code. Errors are
:class:`~kite_gu.core.errors.ConfigError` and name the dotted field, the bad value and what is
allowed.

Defaults are the paper's tables where it gives a value (``tab:system_params``,
``tab:control_params_Ctrl``); the choices the paper leaves open are documented in each field's
``source`` and in ``docs/model.md``.

Modules: :mod:`.schema` (the machinery: declaring, validating, loading, copying and describing
records; cross-field rules are registered with :func:`cross_rule` next to the record they
check), :mod:`.sources` (source strings), and the records by domain: :mod:`.plant` (wing,
tether, environment, actuator, drums, initial state), :mod:`.wind`, :mod:`.sensors`,
:mod:`.faults` (wind events, injected faults and the fault vocabulary), :mod:`.sim`,
:mod:`.phases` (traction, transition, retraction), :mod:`.control` (supervisor, reeling,
control), :mod:`.estimator` and :mod:`.system` (:class:`SystemParams`, :func:`load_params`).
Every public name is importable from ``kite_gu.core.params`` itself.
"""

from __future__ import annotations

from ..errors import ConfigError
from .control import ControlParams, ReelingParams, SupervisorParams
from .estimator import DIRECTION_SOURCES, EstimatorParams
from .faults import FAULT_KINDS, FAULT_TARGETS, DirectionChange, FaultSpec, Gust
from .phases import RetractionParams, TractionParams, TransitionParams
from .plant import (
    ActuatorParams,
    EnvironmentParams,
    InitialState,
    MainDrumParams,
    SteeringDrumParams,
    TetherParams,
    WingParams,
)
from .schema import (
    choice,
    cross_rule,
    from_mapping,
    param,
    record,
    replace_path,
    seq,
    sub,
    to_mapping,
    validate,
)
from .sensors import (
    AnemometerParams,
    EncoderParams,
    LineAngleSensorParams,
    LoadCellParams,
    SensorParams,
)
from .sim import SimParams
from .sources import PAPER_CTRL, PAPER_SYS
from .system import SystemParams, describe, load_params
from .wind import WindParams

__all__ = [
    "DIRECTION_SOURCES",
    "FAULT_KINDS",
    "FAULT_TARGETS",
    "PAPER_CTRL",
    "PAPER_SYS",
    "ActuatorParams",
    "AnemometerParams",
    "ConfigError",
    "ControlParams",
    "DirectionChange",
    "EncoderParams",
    "EnvironmentParams",
    "EstimatorParams",
    "FaultSpec",
    "Gust",
    "InitialState",
    "LineAngleSensorParams",
    "LoadCellParams",
    "MainDrumParams",
    "ReelingParams",
    "RetractionParams",
    "SensorParams",
    "SimParams",
    "SteeringDrumParams",
    "SupervisorParams",
    "SystemParams",
    "TetherParams",
    "TractionParams",
    "TransitionParams",
    "WindParams",
    "WingParams",
    "choice",
    "cross_rule",
    "describe",
    "from_mapping",
    "load_params",
    "param",
    "record",
    "replace_path",
    "seq",
    "sub",
    "to_mapping",
    "validate",
]
