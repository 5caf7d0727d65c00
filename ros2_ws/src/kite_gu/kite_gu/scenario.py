"""The scenario options of a run and their one mapping to parameters.

The in-process run (``scripts/run.sh``, :mod:`kite_gu.apps.cycles`), the node graph
(``scripts/full_cycle.sh``, :mod:`kite_gu.graph.full_cycle`), the paper reproduction
(:mod:`kite_gu.apps.reproduce`) and the envelope sweep (:mod:`kite_gu.apps.envelope`) all
describe a run with these options; :func:`overrides` is the only place that turns them into
parameters:

=====================  ==========================================================================
option                 parameters set
=====================  ==========================================================================
``--params FILE``      the base (default: the defaults); missing keys keep their defaults
``--schedule FILE``    a settings schedule (kite_gu.core.schedule): ``control.*`` settings per
                       *estimated* wind, picked by the supervisor at each traction start; each
                       point checked with the parameters (not a parameter: the ground unit's
                       own input, ``Scenario.schedule``)
``--retraction C``     ``control.retraction.controller`` (``elevation``, ``velocity-angle``)
``--cycles N``         ``control.supervisor.cycles`` (``N >= 1``)
``--wind-speed V``     ``wind.speed`` [m/s] at ``wind.reference_height`` (the anemometer's, 5 m)
                       and nothing else: the ground unit is never told the simulated wind
``--wind-direction A`` ``wind.direction`` [rad] and ``sim.initial.phi`` (the simulated launch
                       starts downwind, as a real one does)
``--reel-in-speed V``  ``control.reeling.retraction_speed = -V`` [m/s], the *requested* reel-in
                       speed (the supervisor may fly slower, ``control.reeling.reel_in_schedule``)
``--turbulence I``     ``wind.turbulence_intensity``
``--seed S``           ``sim.seed``
``--side S``           ``control.retraction.side`` (``left``, ``right``, ``nearest``)
``--shear EXP``        ``wind.shear_exponent``
``--veer RAD_PER_M``   ``wind.veer``
``--set KEY=VALUE``    any parameter (repeatable; YAML scalars), after the options above
``--fault SPEC``       ``sim.faults`` and the wind events (repeatable; docs/faults.md); process
                       faults (``kill:``, ``stop:``) are returned for the caller to run
=====================  ==========================================================================

The result is validated as a whole (``load_params(to_mapping(params))``, the cross-field checks).
A bad value raises :class:`~kite_gu.core.errors.ConfigError` naming the option; the command-line
tools print it and exit with code 2.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from kite_gu.core.errors import ConfigError
from kite_gu.core.faults import ProcessFault, with_faults
from kite_gu.core.params import SystemParams, load_params, replace_path, to_mapping
from kite_gu.core.schedule import Schedule, load_schedule

#: ``--retraction`` values and the controller each selects
RETRACTIONS = {
    "elevation": "elevation",
    "velocity-angle": "velocity_angle",
    "velocity_angle": "velocity_angle",
}
#: ``--side`` values
SIDES = ("left", "right", "nearest")

#: The scenario options in the order :func:`overrides` applies them: keyword (the argparse
#: ``dest``), flag, and the parameters it sets (for the documentation and the tests).
OPTIONS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("retraction", "--retraction", ("control.retraction.controller",)),
    ("cycles", "--cycles", ("control.supervisor.cycles",)),
    ("wind_speed", "--wind-speed", ("wind.speed",)),
    ("wind_direction", "--wind-direction", ("wind.direction", "sim.initial.phi")),
    ("reel_in_speed", "--reel-in-speed", ("control.reeling.retraction_speed",)),
    ("turbulence", "--turbulence", ("wind.turbulence_intensity",)),
    ("seed", "--seed", ("sim.seed",)),
    ("side", "--side", ("control.retraction.side",)),
    ("shear", "--shear", ("wind.shear_exponent",)),
    ("veer", "--veer", ("wind.veer",)),
)
_FLAG = {key: flag for key, flag, _ in OPTIONS}


@dataclass(frozen=True)
class Scenario:
    """A validated run: its parameters and the process faults for a script to run."""

    params: SystemParams
    process_faults: tuple[ProcessFault, ...] = ()
    schedule: Schedule | None = None
    """the ground unit's settings per estimated wind (``--schedule``), checked with ``params``"""


# ------------------------------------------------------------------------------ the mapping
def _finite(key: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{_FLAG[key]}: expected a finite number [{unit}], got {value!r}")
    return float(value)


def _integer(key: str, value: Any, lo: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise ConfigError(f"{_FLAG[key]}: expected {what}, got {value!r}")
    return int(value)


def _option_overrides(key: str, value: Any) -> tuple[tuple[str, Any], ...]:
    """The parameters one scenario option sets (the one mapping; see the module docstring)."""
    if key == "retraction":
        if value not in RETRACTIONS:
            raise ConfigError(f"--retraction: expected elevation or velocity-angle, got {value!r}")
        return (("control.retraction.controller", RETRACTIONS[value]),)
    if key == "cycles":
        return (("control.supervisor.cycles", _integer(key, value, 1, "an integer >= 1")),)
    if key == "wind_speed":
        # the simulated world only: no control.* parameter may follow the wind
        return (("wind.speed", _finite(key, value, "m/s")),)
    if key == "wind_direction":
        a = _finite(key, value, "rad")
        return (("wind.direction", a), ("sim.initial.phi", a))
    if key == "reel_in_speed":
        v = _finite(key, value, "m/s")
        if not v > 0.0:
            raise ConfigError(f"--reel-in-speed: expected a speed > 0 [m/s], got {v:g}")
        return (("control.reeling.retraction_speed", -v),)
    if key == "turbulence":
        return (("wind.turbulence_intensity", _finite(key, value, "-")),)
    if key == "seed":
        return (("sim.seed", _integer(key, value, 0, "an integer >= 0")),)
    if key == "side":
        if value not in SIDES:
            raise ConfigError(f"--side: expected one of {', '.join(SIDES)}, got {value!r}")
        return (("control.retraction.side", value),)
    if key == "shear":
        return (("wind.shear_exponent", _finite(key, value, "-")),)
    if key == "veer":
        return (("wind.veer", _finite(key, value, "rad/m")),)
    raise ConfigError(
        f"unknown scenario option {key!r} (known: {', '.join(k for k, _, _ in OPTIONS)})"
    )


def overrides(**options: Any) -> tuple[tuple[str, Any], ...]:
    """The parameter overrides ``(dotted path, value)`` of the scenario ``options`` (keywords of
    :data:`OPTIONS`, e.g. ``wind_speed=6.0``; ``None`` leaves a parameter as it is), in the
    order of :data:`OPTIONS`.

    Raises
    ------
    ConfigError
        an unknown option or a bad value, naming the option
    """
    known = {k for k, _, _ in OPTIONS}
    if unknown := sorted(set(options) - known):
        raise ConfigError(f"unknown scenario option {unknown[0]!r} (known: {', '.join(known)})")
    out: list[tuple[str, Any]] = []
    for key, _, _ in OPTIONS:
        if options.get(key) is not None:
            out += _option_overrides(key, options[key])
    return tuple(out)


def parse_set(item: str) -> tuple[str, Any]:
    """``KEY=VALUE`` of ``--set`` as ``(key, value)``, the value parsed as a YAML scalar."""
    key, sep, text = item.partition("=")
    if not sep or not key.strip():
        raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. wind.turbulence_intensity=0.1")
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"--set {item!r}: the value is not a YAML scalar ({exc})") from None
    return key.strip(), value


def apply_sets(params: SystemParams, items: Iterable[str]) -> SystemParams:
    """``params`` with the ``--set KEY=VALUE`` items applied in order (each validated)."""
    for item in items:
        key, value = parse_set(item)
        try:
            params = replace_path(params, key, value)
        except ConfigError as exc:
            raise ConfigError(f"--set {item}: {exc}") from None
    return params


def build(
    base: str | Path | SystemParams | None = None,
    sets: Sequence[str] = (),
    faults: Sequence[str] = (),
    base_option: str = "--params",
    schedule: str | Path | None = None,
    **options: Any,
) -> Scenario:
    """The validated parameters of a scenario: ``base`` (a parameter file, parameters, or the
    defaults), the ``options`` (:func:`overrides`), then ``sets`` (``KEY=VALUE``), then the
    ``faults`` (docs/faults.md), validated as a whole. ``base_option`` names the option that
    gave ``base`` in the messages. ``schedule``: a settings schedule file
    (kite_gu.core.schedule), each of its points checked with the parameters.

    Raises
    ------
    ConfigError
        naming the option (or the parameter file) that is wrong and what is allowed
    """
    if isinstance(base, SystemParams):
        params = base
    else:
        try:
            params = load_params(base)
        except ConfigError as exc:
            raise ConfigError(f"{base_option}: {exc}") from None
    for key, _, _ in OPTIONS:
        value = options.pop(key, None)
        if value is None:
            continue
        for path, v in _option_overrides(key, value):
            try:
                params = replace_path(params, path, v)
            except ConfigError as exc:
                raise ConfigError(f"{_FLAG[key]} {value}: {exc}") from None
    if options:
        overrides(**options)  # raises, naming the unknown option
    params = apply_sets(params, sets)
    try:
        params, procs = with_faults(params, list(faults))
    except ConfigError as exc:
        raise ConfigError(f"--fault: {exc}") from None
    params = load_params(to_mapping(params))  # the cross-field checks on the whole
    sched = None
    if schedule is not None:
        try:
            sched = load_schedule(schedule, params)
        except ConfigError as exc:
            raise ConfigError(f"--schedule: {exc}") from None
    return Scenario(params, tuple(procs), sched)


# --------------------------------------------------------------------------- command line
def finite_float(text: str) -> float:
    """argparse type: a finite number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def int_at_least(lo: int):
    """argparse type: an integer >= ``lo``."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"expected an integer >= {lo}, got {text!r}")
        return v

    parse.__name__ = f"integer >= {lo}"
    return parse


def _positive(text: str) -> float:
    v = finite_float(text)
    if not v > 0.0:
        raise argparse.ArgumentTypeError(f"expected a speed > 0 [m/s], got {text!r}")
    return v


def add_arguments(
    parser: argparse.ArgumentParser, out_default: str | None = None, out_help: str | None = None
) -> None:
    """Add the scenario options (module docstring) to ``parser``; ``out_default`` is the
    default of ``--out``, ``out_help`` its help (default: names the default)."""
    g = parser.add_argument_group("scenario (the same for the in-process run and the graph)")
    g.add_argument("--params", metavar="FILE", help="parameter file (default: the defaults)")
    g.add_argument(
        "--schedule",
        metavar="FILE",
        help="settings schedule: the ground unit's settings per estimated wind speed, picked "
        "by the supervisor at each traction start (docs/optimization.md; written by "
        "scripts/optimize.sh --schedule)",
    )
    g.add_argument(
        "--retraction",
        choices=tuple(RETRACTIONS),
        metavar="{elevation,velocity-angle}",
        help="retraction controller (default: the parameter file's, elevation)",
    )
    g.add_argument(
        "--cycles", type=int_at_least(1), metavar="N", help="power cycles to fly (default: 3)"
    )
    g.add_argument(
        "--wind-speed",
        type=finite_float,
        metavar="V",
        help="wind speed W0 [m/s] at the anemometer height (wind.speed only: the controllers "
        "are not told it)",
    )
    g.add_argument(
        "--wind-direction",
        type=finite_float,
        metavar="RAD",
        help="wind direction phi_W [rad] (wind.direction; the launch starts downwind)",
    )
    g.add_argument(
        "--reel-in-speed",
        type=_positive,
        metavar="V",
        help="requested reel-in speed in retraction [m/s] > 0 (the supervisor may fly slower)",
    )
    g.add_argument(
        "--turbulence", type=finite_float, metavar="I", help="turbulence intensity (default 0)"
    )
    g.add_argument("--seed", type=int_at_least(0), metavar="S", help="seed of turbulence and noise")
    g.add_argument("--side", choices=SIDES, help="retraction side (default: left)")
    g.add_argument(
        "--shear",
        type=finite_float,
        metavar="EXP",
        help="power-law shear exponent of the simulated wind (wind.shear_exponent; 0.14 over "
        "open land)",
    )
    g.add_argument(
        "--veer",
        type=finite_float,
        metavar="RAD_PER_M",
        help="direction change of the simulated wind with height [rad/m] (wind.veer)",
    )
    g.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="sets",
        help="any parameter, e.g. --set wind.turbulence_intensity=0.1 (repeatable; applied "
        "after the options above)",
    )
    g.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="SPEC",
        dest="faults",
        help="inject a fault (repeatable; docs/faults.md), e.g. dropout:line_angles@60+5",
    )
    g.add_argument(
        "--out",
        default=out_default,
        metavar="DIR",
        help=out_help or f"output directory (default: {out_default})",
    )


def from_args(ns: argparse.Namespace) -> Scenario:
    """The :class:`Scenario` of a namespace parsed with :func:`add_arguments`.

    Raises
    ------
    ConfigError
        a bad value, naming the option
    """
    options = {key: getattr(ns, key, None) for key, _, _ in OPTIONS}
    return build(
        ns.params,
        sets=ns.sets,
        faults=ns.faults,
        schedule=getattr(ns, "schedule", None),
        **options,
    )


def requested_reel_in_speed(params: SystemParams) -> float:
    """The requested retraction reel-in speed [m/s] (> 0 reeling in) of ``params``."""
    return -params.control.reeling.retraction_speed


def params_yaml(params: SystemParams, writer: str) -> str:
    """The text of a run's ``params.yaml``: a comment naming ``writer``, then the parameters
    (:func:`~kite_gu.core.params.to_mapping`, loadable with ``load_params``)."""
    return (
        f"# Parameters of this run (kite_gu SystemParams), written by {writer}\n"
        + yaml.safe_dump(to_mapping(params), sort_keys=False, default_flow_style=None, width=100)
    )
