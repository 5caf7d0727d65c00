"""What the ground unit may know: the parameters its estimator, supervisor, controllers and
reeling are built from (no oracle).

A real ground unit knows its own hardware (drums, actuator, the wing and lines it flies: the
nominal model the paper designs with) and its own settings (``control``, ``estimator``). It does
not know the wind at the wing, how its sensors err, or anything of the simulation. The
simulated world lives in ``SystemParams.wind``, ``.sensors`` and ``.sim``; :func:`ground_view`
returns the parameters with those three sections replaced by :class:`Hidden` placeholders, so a
controller that reads any simulated-world value fails at once with :class:`OracleError`, in the
in-process runner as in the nodes. The sections stay in one file with the rest because a run
is configured as a whole (and validated as a whole).

Where a design needs a wind (the equilibrium solver behind the elevation controller's tables
and the reel-in speed limit), it says which one with :func:`design_plant`: the nominal model in
a uniform wind of a speed the *design* chooses, blowing along ``e_x`` (only azimuths relative to
the wind enter the results).
"""

from __future__ import annotations

import dataclasses

from .params import SystemParams, WindParams

#: sections of SystemParams that describe the simulated world, not the ground unit
HIDDEN_SECTIONS = ("wind", "sensors", "sim")


class OracleError(RuntimeError):
    """Ground-unit code read a parameter of the simulated world (the sim's wind, sensor errors,
    faults or state): the principle "no oracle" is broken."""


class Hidden:
    """Placeholder of a hidden section: any attribute read raises :class:`OracleError`."""

    __slots__ = ("_section",)

    def __init__(self, section: str):
        object.__setattr__(self, "_section", section)

    def __getattr__(self, name: str):
        section = object.__getattribute__(self, "_section")
        raise OracleError(
            f"ground-unit code read {section}.{name}: the {section!r} parameters describe the "
            "simulated world, which the estimator, controllers, supervisor and reeling must not "
            "see (kite_gu.core.ground_view)"
        )

    def __setattr__(self, name: str, value) -> None:
        raise OracleError(f"{object.__getattribute__(self, '_section')} is hidden")

    def __repr__(self) -> str:
        return f"Hidden({object.__getattribute__(self, '_section')!r})"

    def __reduce__(self):
        return (Hidden, (object.__getattribute__(self, "_section"),))


def ground_view(params: SystemParams) -> SystemParams:
    """``params`` with the simulated world hidden (see the module docstring).

    The result is a :class:`SystemParams` whose ``wind``, ``sensors`` and ``sim`` are
    :class:`Hidden`; it is built without validation (``params`` was validated when it was made),
    and ``dataclasses.replace`` on it fails, as it would have to read the hidden sections.
    A view passed in again is returned as it is.
    """
    if all(isinstance(getattr(params, s), Hidden) for s in HIDDEN_SECTIONS):
        return params
    view = object.__new__(SystemParams)
    for f in dataclasses.fields(SystemParams):
        value = Hidden(f.name) if f.name in HIDDEN_SECTIONS else getattr(params, f.name)
        object.__setattr__(view, f.name, value)
    return view


def is_ground_view(params: SystemParams) -> bool:
    """True if the simulated-world sections of ``params`` are hidden."""
    return all(isinstance(getattr(params, s), Hidden) for s in HIDDEN_SECTIONS)


def design_plant(params: SystemParams, wind_speed: float) -> SystemParams:
    """The nominal plant for design work: the ground unit's own sections of ``params`` (a view
    or full parameters) in a uniform, steady wind of ``wind_speed`` [m/s] along ``e_x``, default
    sensors and simulation settings. Nothing of the simulated world is read."""
    kwargs = {
        f.name: getattr(params, f.name)
        for f in dataclasses.fields(SystemParams)
        if f.name not in HIDDEN_SECTIONS
    }
    return SystemParams(wind=WindParams(speed=float(wind_speed)), **kwargs)
