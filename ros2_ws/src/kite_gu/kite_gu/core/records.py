"""Fast construction of the frozen, slotted dataclasses the core makes every control period.

A frozen dataclass's ``__init__`` sets each field with ``object.__setattr__`` (it must bypass
its own ``__setattr__``, which raises). For the 27 fields of a simulator ``Truth`` that is
about 4 us, as long as the rest of the truth record. :func:`builder` returns a function that
makes the same instance in a fraction of that: it fills a plain slotted twin class with
ordinary attribute stores and then assigns ``__class__``, which CPython allows between two
classes with the same instance layout (same slots, same base). The object is a genuine
instance of the dataclass, equal to ``cls(*values)``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def builder(cls: type[T]) -> Callable[..., T]:
    """``make(*values)``: ``cls(*values)`` for a frozen, slotted dataclass without
    ``__post_init__``, all fields positional in field order (defaults are not applied)."""
    if not (dataclasses.is_dataclass(cls) and cls.__dataclass_params__.frozen):  # type: ignore[attr-defined]
        raise TypeError(f"{cls.__name__} is not a frozen dataclass")
    if hasattr(cls, "__post_init__"):
        raise TypeError(f"{cls.__name__} has a __post_init__, which a builder would skip")
    names = tuple(f.name for f in dataclasses.fields(cls))
    if cls.__dict__.get("__slots__") != names or cls.__bases__ != (object,):
        raise TypeError(f"{cls.__name__} must be a slotted dataclass directly on object")
    twin = type(f"_{cls.__name__}Builder", (), {"__slots__": names})
    args = ", ".join(names)
    stores = "".join(f"    o.{n} = {n}\n" for n in names)
    src = f"def make({args}):\n    o = _new(_twin)\n{stores}    o.__class__ = _cls\n    return o\n"
    env: dict[str, Any] = {"_new": object.__new__, "_twin": twin, "_cls": cls}
    exec(src, env)  # noqa: S102 - generated from the dataclass's own field names
    make = env["make"]
    make.__qualname__ = make.__name__ = f"make_{cls.__name__}"
    make.__doc__ = f"``{cls.__name__}(*values)``, faster (see kite_gu.core.records)."
    probe = make(*([None] * len(names)))  # a layout mismatch fails here, at import
    if type(probe) is not cls:
        raise TypeError(f"could not build {cls.__name__}")
    return make
