"""Which reel-in speeds the wing can be held at, per wind speed: the table behind the
retraction's reel-in speed schedule.

Reeling in adds an outward apparent wind that pushes a static wing upwind past the border of
the wind window; beyond a maximum speed no static position at ``theta_ref`` exists (the angle of
attack collapses before the forces balance, docs/model.md). That maximum depends on the wind at
the wing and a little on the line length. :func:`reel_in_table` tabulates it once with the
equilibrium solver on the nominal plant (:func:`~kite_gu.core.ground_view.design_plant`: the
ground unit's wing, lines and drum in a uniform wind), together with where the static wing sits
(its azimuth from the wind) at fractions of that speed. :class:`ReelInTable` interpolates both
online, from the *estimated* wind speed and the measured line length; the supervisor picks the
reel-in speed from it (``control.reeling.reel_in_margin``).

Solving takes a few seconds (about 0.3 s per wind speed and length), so the table is kept per
process and on disk (``$KITE_CACHE_DIR``, else ``$XDG_CACHE_HOME/kite_gu``, else
``~/.cache/kite_gu``), keyed by a hash of every input; a cache that cannot be written is not
an error.
"""

from __future__ import annotations

import bisect
import hashlib
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from .ground_view import HIDDEN_SECTIONS, design_plant
from .params import SystemParams, to_mapping

#: wind speeds at the wing of the table [m/s]; beyond them the end values hold
WIND_GRID = (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 16.0, 20.0)
#: fractions of the maximum reel-in speed at which the static azimuth is tabulated
FRACTIONS = (0.0, 0.25, 0.5, 0.75, 0.9, 1.0)
#: bump when the solver or the table's meaning changes (invalidates the disk cache)
TABLE_VERSION = 1


@dataclass(frozen=True)
class ReelInTable:
    """Maximum reel-in speed [m/s] and static azimuth from the wind [rad] (left side) at
    ``theta`` over ``wind_speeds`` x ``lengths``; ``azimuth[i][j][k]`` at the reel-in speed
    ``FRACTIONS[k] * max_speed[i][j]`` (NaN where no static position exists)."""

    theta: float
    wind_speeds: tuple[float, ...]
    lengths: tuple[float, ...]
    max_speed: tuple[tuple[float, ...], ...]
    azimuth: tuple[tuple[tuple[float, ...], ...], ...]
    _speeds_at: dict = field(default_factory=dict, compare=False, repr=False)

    def _cell(self, xs: tuple[float, ...], x: float) -> tuple[int, float]:
        """Lower index and weight of ``x`` in the grid ``xs`` (held at the ends)."""
        if x <= xs[0] or len(xs) == 1:
            return 0, 0.0
        if x >= xs[-1]:
            return len(xs) - 2, 1.0
        i = bisect.bisect_right(xs, x) - 1
        return i, (x - xs[i]) / (xs[i + 1] - xs[i])

    def max_reel_in(self, wind_speed: float, r: float) -> float:
        """Largest reel-in speed [m/s] with a static position at ``theta``, at the wind speed
        at the wing ``wind_speed`` [m/s] and line length ``r`` [m] (bilinear; 0 below the
        lowest wind of the table, NaN for a non-finite input)."""
        if not (math.isfinite(wind_speed) and math.isfinite(r)):
            return math.nan
        if wind_speed < self.wind_speeds[0]:
            return 0.0
        i, a = self._cell(self.wind_speeds, wind_speed)
        j, b = self._cell(self.lengths, r)
        v = self.max_speed
        i1, j1 = min(i + 1, len(self.wind_speeds) - 1), min(j + 1, len(self.lengths) - 1)
        lo = v[i][j] + b * (v[i][j1] - v[i][j])
        hi = v[i1][j] + b * (v[i1][j1] - v[i1][j])
        return lo + a * (hi - lo)

    def speed_for_azimuth(self, wind_speed: float, r: float, azimuth: float) -> float:
        """Largest reel-in speed [m/s] whose static wing at ``theta`` sits at most ``azimuth``
        [rad] from the wind (bilinear over the nodes; each node walks its curve from the
        slowest speed up to where the static azimuth first passes ``azimuth``, interpolating
        that step; speeds without a static position do not limit). 0 below the lowest wind
        of the table, NaN for a non-finite input."""
        if not (math.isfinite(wind_speed) and math.isfinite(r) and math.isfinite(azimuth)):
            return math.nan
        if wind_speed < self.wind_speeds[0]:
            return 0.0
        grid = self._speeds_at.get(azimuth)
        if grid is None:
            grid = tuple(
                tuple(_speed_at(vmax, az, azimuth) for vmax, az in zip(vrow, arow, strict=True))
                for vrow, arow in zip(self.max_speed, self.azimuth, strict=True)
            )
            self._speeds_at[azimuth] = grid
        i, a = self._cell(self.wind_speeds, wind_speed)
        j, b = self._cell(self.lengths, r)
        i1, j1 = min(i + 1, len(self.wind_speeds) - 1), min(j + 1, len(self.lengths) - 1)
        lo = grid[i][j] + b * (grid[i][j1] - grid[i][j])
        hi = grid[i1][j] + b * (grid[i1][j1] - grid[i1][j])
        return lo + a * (hi - lo)

    def static_azimuth(self, wind_speed: float, r: float, speed: float) -> float:
        """Azimuth from the wind [rad] (left side, ``> 0``) of the static wing at ``theta``
        reeled in at ``speed`` [m/s] (at most the maximum), NaN where the table has none."""
        if not (math.isfinite(wind_speed) and math.isfinite(r) and math.isfinite(speed)):
            return math.nan
        i, a = self._cell(self.wind_speeds, wind_speed)
        j, b = self._cell(self.lengths, r)
        i1, j1 = min(i + 1, len(self.wind_speeds) - 1), min(j + 1, len(self.lengths) - 1)
        total = weight = 0.0
        for ii, wa in ((i, 1.0 - a), (i1, a)):
            for jj, wb in ((j, 1.0 - b), (j1, b)):
                w = wa * wb
                if w == 0.0:
                    continue
                vmax = self.max_speed[ii][jj]
                az = self.azimuth[ii][jj]
                if not vmax > 0.0:
                    return math.nan
                f = min(max(speed / vmax, 0.0), 1.0)
                k, c = self._cell(FRACTIONS, f)
                z = az[k] + c * (az[min(k + 1, len(FRACTIONS) - 1)] - az[k])
                if z != z:
                    return math.nan
                total += w * z
                weight += w
        return total / weight if weight > 0.0 else math.nan


def scheduled_speed(
    table: ReelInTable,
    requested: float,
    wind_speed: float,
    r: float,
    margin: float,
    max_static_azimuth: float,
    min_speed: float,
) -> float:
    """The retraction reel-in speed [m/s, > 0] the schedule flies (``control.reeling``, the one
    definition the supervisor and the robustness certificate use)::

        v = min(requested, margin * v_max(W, r), v(static azimuth = max_static_azimuth))
        v = min(requested, max(v, min_speed))

    at the (estimated) wind speed at the wing ``wind_speed`` [m/s] and line length ``r`` [m];
    NaN where the table has no value for these inputs."""
    vmax = table.max_reel_in(wind_speed, r)
    if vmax != vmax:
        return math.nan
    v = min(requested, margin * vmax)
    v_az = table.speed_for_azimuth(wind_speed, r, max_static_azimuth)
    if v_az == v_az:
        v = min(v, v_az)
    return min(requested, max(v, min_speed))


def _speed_at(vmax: float, azimuths: tuple[float, ...], limit: float) -> float:
    """Largest speed on one node's curve (``azimuths`` at ``FRACTIONS * vmax``) before the
    static azimuth first exceeds ``limit`` [m/s]."""
    if not vmax > 0.0:
        return 0.0
    prev_f, prev_z = None, None
    for f, z in zip(FRACTIONS, azimuths, strict=True):
        if z != z:
            continue  # no static position at this speed: no limit from it
        if z > limit:
            if prev_f is None:
                return 0.0
            return vmax * (prev_f + (f - prev_f) * (limit - prev_z) / (z - prev_z))
        prev_f, prev_z = f, z
    return vmax


def _inputs(params: SystemParams, theta: float, lengths: tuple[float, ...]) -> dict:
    ground = {
        f: to_mapping(getattr(params, f))
        for f in ("wing", "tether", "environment", "actuator", "main_drum", "steering_drums")
    }
    assert not set(ground) & set(HIDDEN_SECTIONS)
    return {
        "version": TABLE_VERSION,
        # floats: ``max_length: 80`` and ``80.0`` are one table (the solver computes in floats)
        "theta": float(theta),
        "lengths": [float(r) for r in lengths],
        "winds": list(WIND_GRID),
        "fractions": list(FRACTIONS),
        "ground": ground,
    }


def _cache_dir() -> Path:
    if os.environ.get("KITE_CACHE_DIR"):
        return Path(os.environ["KITE_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "kite_gu"


_MEMO: dict[str, ReelInTable] = {}


def table_lengths(params: SystemParams) -> tuple[float, ...]:
    """Line lengths of the table: the supervisor's range and its middle [m]."""
    sup = params.control.supervisor
    return (sup.min_length, 0.5 * (sup.min_length + sup.max_length), sup.max_length)


def reel_in_table(params: SystemParams) -> ReelInTable:
    """The table for the ground unit's wing at ``control.theta_ref`` (see the module docstring);
    ``params`` may be a :func:`~kite_gu.core.ground_view.ground_view`."""
    theta = params.control.theta_ref
    lengths = table_lengths(params)
    inputs = _inputs(params, theta, lengths)
    key = hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()[:24]
    if key in _MEMO:
        return _MEMO[key]
    path = _cache_dir() / f"reel_in_table_{key}.json"
    table = None
    try:
        data = json.loads(path.read_text())
        if data.get("inputs") == inputs:
            table = ReelInTable(
                theta,
                tuple(WIND_GRID),
                lengths,
                tuple(tuple(row) for row in data["max_speed"]),
                tuple(
                    tuple(tuple(math.nan if z is None else z for z in c) for c in row)
                    for row in data["azimuth"]
                ),
            )
    except (OSError, ValueError, KeyError, TypeError):
        table = None
    if table is None:
        table = _solve(params, theta, lengths)
        _write(path, inputs, table)
    _MEMO[key] = table
    return table


def _solve(params: SystemParams, theta: float, lengths: tuple[float, ...]) -> ReelInTable:
    # here, not at the top: a node that reads a cached table (the controller through
    # kite_gu.core.control, and every node through the phase vocabulary) does not load the
    # compiled model
    from .equilibrium import NoEquilibrium, max_reel_in_speed, steering_for_elevation

    vmax_rows, az_rows = [], []
    for w in WIND_GRID:
        plant = design_plant(params, w)
        vrow, arow = [], []
        for r in lengths:
            vmax = max_reel_in_speed(plant, theta, r, w, upper=1.2 * w + 1.0)
            vrow.append(vmax)
            azs = []
            for f in FRACTIONS:
                if not vmax > 0.0:
                    azs.append(math.nan)
                    continue
                try:
                    eq = steering_for_elevation(plant, theta, r, -f * vmax, w)
                    azs.append(float(eq.phi - plant.wind.direction))
                except NoEquilibrium:
                    azs.append(math.nan)
            arow.append(tuple(azs))
        vmax_rows.append(tuple(vrow))
        az_rows.append(tuple(arow))
    return ReelInTable(theta, tuple(WIND_GRID), lengths, tuple(vmax_rows), tuple(az_rows))


def _write(path: Path, inputs: dict, table: ReelInTable) -> None:
    data = {
        "inputs": inputs,
        "max_speed": [list(row) for row in table.max_speed],
        "azimuth": [[[None if z != z else z for z in c] for c in row] for row in table.azimuth],
    }
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            json.dump(data, fh)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only home: the table is solved again next time
