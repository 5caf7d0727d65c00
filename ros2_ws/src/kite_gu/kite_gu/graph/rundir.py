"""Where a graph job writes: ``--out DIR`` if given, else a new directory per run.

A second run of a job must not fail on the first one's output, nor overwrite it. Without
``--out`` each run gets ``BASE/YYYY_MM_DD-HH_MM_SS`` (local time, the naming ``ros2 bag
record`` gives its bags), with ``_2``, ``_3``, ... appended when a run of the same second
exists. A given ``--out`` is refused when it already holds what the job would write (its bag),
so nothing recorded is ever overwritten.
"""

from __future__ import annotations

import time
from pathlib import Path

from kite_gu.core.errors import ConfigError


def stamp(now: float | None = None) -> str:
    """``YYYY_MM_DD-HH_MM_SS`` of ``now`` (default: the current time), local time."""
    return time.strftime("%Y_%m_%d-%H_%M_%S", time.localtime(now))


def output_dir(given: str | Path | None, base: str | Path, holds: str, now: float | None = None):
    """The run's directory: ``given``, or a new directory under ``base``, made here (so two
    runs started in the same second cannot both take it).

    Parameters
    ----------
    given : path or None
        ``--out``: used as it is, unless ``given/holds`` exists (``ConfigError``)
    base : path
        where the runs without ``--out`` go, one new directory each
    holds : str
        what the job writes inside (``bag``, ``replayed``): its presence marks a used directory
    now : float, optional
        the time to name a new directory by (tests)
    """
    if given is not None:
        out = Path(given)
        if (out / holds).exists():
            raise ConfigError(f"--out: {out / holds} exists; choose another --out or remove it")
        return out
    name = stamp(now)
    Path(base).mkdir(parents=True, exist_ok=True)
    k = 1
    while True:
        out = Path(base) / (name if k == 1 else f"{name}_{k}")
        try:
            out.mkdir()
        except FileExistsError:
            k += 1
            continue
        return out
