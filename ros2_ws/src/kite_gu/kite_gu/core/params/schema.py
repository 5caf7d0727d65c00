"""The schema machinery of the parameter records, apart from the records themselves.

:func:`record` makes a class a frozen dataclass that validates itself on construction;
:func:`param`, :func:`choice`, :func:`sub` and :func:`seq` declare its fields with the metadata
(unit, description, range, source) that :func:`validate`, the loaders and :func:`describe` read,
so a new field needs no new checking code. A record's checks across its fields are registered
next to it with :func:`cross_rule`; :func:`validate` runs them after the field checks. Errors
are :class:`~kite_gu.core.errors.ConfigError` and name the dotted field, the bad value and what
is allowed.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

from ..errors import ConfigError

T = TypeVar("T")
Rule = Callable[[Any, str], None]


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
        "unit": "-",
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
# Validation
# --------------------------------------------------------------------------------------------

#: The cross-field rule of each record type (at most one), filled by :func:`cross_rule`.
_CROSS_RULES: dict[type, Rule] = {}


def cross_rule(cls: type) -> Callable[[Rule], Rule]:
    """Register the decorated ``rule(record, path)`` as the cross-field check of ``cls``.

    :func:`validate` runs it after the field checks of every ``cls`` record; it raises
    :class:`ConfigError` with messages starting with ``path``. Register it in the module that
    defines ``cls``, right after the class, so that no ``cls`` record is made without it.
    """

    def register(rule: Rule) -> Rule:
        if cls in _CROSS_RULES:
            raise TypeError(f"{cls.__name__} already has a cross-field rule")
        _CROSS_RULES[cls] = rule
        return rule

    return register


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


# --------------------------------------------------------------------------------------------
# Loading, copying, describing
# --------------------------------------------------------------------------------------------


class RemovedParameter(UserWarning):
    """A parameter file sets a parameter that no longer exists (see :data:`REMOVED`)."""


REMOVED = {
    "control.supervisor.max_line_force": (
        "removed: it was read by nothing; the line force the main drum holds is bounded by "
        "control.reeling.torque_max / main_drum.radius (400 N m / 0.16 m = 2.5 kN: above it the "
        "drum pays line out at torque_max); the value is ignored, delete the line"
    ),
}
"""parameters that existed once: a file that still sets one (the params.yaml of an older bag)
loads, with a warning saying why the value is ignored"""


def _build(cls: type[T], data: Any, path: str) -> T:
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"{path.rstrip('.') or 'parameters'}: expected a mapping, got {type(data).__name__}"
        )
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    for name in [n for n in unknown if f"{path}{n}" in REMOVED]:
        warnings.warn(f"{path}{name}: {REMOVED[f'{path}{name}']}", RemovedParameter, 2)
        data = {k: v for k, v in data.items() if k != name}
        unknown.remove(name)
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


def describe(record_cls: type, prefix: str = "") -> list[tuple[str, ...]]:
    """Rows (dotted name, default, unit, range, description, source) of every field of
    ``record_cls`` (recursively)."""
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
