"""One evaluation of a settings vector: the mean cycle power and the constraints it keeps.

The objective is the mean mechanical power over whole cycles, net of the retraction: the sum
of the complete cycles' net energies (traction out, transition and retraction in,
:class:`kite_gu.core.metrics.CycleMetrics`) over the sum of their durations, pooled over the
turbulence seeds, so a setting is not tuned to one gust pattern. The constraints (each a
violation >= 0, 0 where kept):

* ``complete``: every cycle flown completes (share of the cycles that did not);
* ``min_elevation``: the wing never below :data:`kite_gu.apps.envelope.judge.MIN_ELEVATION`
  (the envelope's bound), relative shortfall;
* ``torque``, ``power``: the drum within ``main_drum.torque_max`` and ``main_drum.power_max``
  (relative excess of the largest value);
* ``slack``: the time the line force is at most :data:`SLACK_FORCE` (the line not taut),
  beyond :data:`SLACK_ALLOWED` per cycle flown, relative to that allowance (the default
  settings in turbulence 0.1 have 0.6-0.8 s of it in two cycles, in moments of the
  retraction's low force, which the loop rides out);
* ``line_range``: :func:`kite_gu.optimize.variables.coupling`.

:func:`fly` runs one seed (a picklable job for the sweep runner), :func:`combine` pools the
seeds of one setting into an :class:`Evaluation` whose :attr:`~Evaluation.score` the optimizer
minimizes: ``-power`` when every constraint holds, else :data:`PENALTY` times (1 + the summed
violations), worse than any feasible setting.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kite_gu import scenario
from kite_gu.core.metrics import CycleMetrics
from kite_gu.core.params import SystemParams

from . import variables as var

SLACK_FORCE = 1.0
"""[N] a line force at or below this counts as a slack line"""
SLACK_ALLOWED = 1.0
"""[s] of slack line allowed per cycle"""
PENALTY = 1.0e5
"""[W] the score of an infeasible setting starts here (a 10 kW drum never nets this much)"""
CYCLE_TIME_LIMIT = 400.0
"""[s] of sim time each flown cycle may take before the run is cut (then it is incomplete)"""
CONSTRAINTS = ("complete", "min_elevation", "torque", "power", "slack", "line_range")
LIMIT_TOLERANCE = 1e-9
"""relative: a peak of drum torque or power within this share over its limit is the limit. The
reeling caps the drum at its power limit (kite_gu.core.reel_limit), so a capped reel-out
peaks at the limit itself, computed to a rounding error over it (2.2e-16 seen at W0 = 8, 9
and 10 m/s); without the tolerance every power-capped flight counted as infeasible"""
LIMITS = ("torque", "power")
"""the constraints :data:`LIMIT_TOLERANCE` applies to"""


def _limit(v: float) -> float:
    """A drum limit's violation with :data:`LIMIT_TOLERANCE` applied (also to the rows of a
    journal written before it, in :func:`combine`)."""
    return v if v > LIMIT_TOLERANCE else 0.0


def _min_elevation() -> float:
    from kite_gu.apps.envelope.judge import MIN_ELEVATION  # the envelope's, one definition

    return MIN_ELEVATION


@dataclass(frozen=True)
class Job:
    """One seed of one setting: what :func:`fly` runs."""

    base: SystemParams
    """the scenario's parameters (wind, turbulence intensity, cycles); the seed and the settings
    are applied on top"""
    x: tuple[float, ...]
    seed: int
    variables: tuple[var.Variable, ...] = var.VARIABLES


def cycle_energy(cycles: Sequence[CycleMetrics]) -> tuple[float, float, int]:
    """``(net energy [J], duration [s], count)`` of the complete cycles."""
    done = [c for c in cycles if c.complete]
    return (
        float(sum(c.net_energy for c in done)),
        float(sum(c.end - c.start for c in done)),
        len(done),
    )


def violations(
    series: dict[str, np.ndarray],
    cycles: Sequence[CycleMetrics],
    wanted: int,
    params: SystemParams,
) -> dict[str, float]:
    """The constraints' violations of one run (see the module docstring)."""
    _, _, n_done = cycle_energy(cycles)
    out = {"complete": (wanted - min(n_done, wanted)) / wanted if wanted > 0 else 0.0}
    theta = np.asarray(series["theta"], dtype=float)
    floor = _min_elevation()
    low = float(np.min(theta)) if theta.size else -math.inf
    out["min_elevation"] = max(0.0, floor - low) / floor
    torque = np.abs(np.asarray(series["motor_torque"], dtype=float))
    power = np.abs(np.asarray(series["power"], dtype=float))
    torque, power = torque[np.isfinite(torque)], power[np.isfinite(power)]
    tmax, pmax = params.main_drum.torque_max, params.main_drum.power_max
    out["torque"] = _limit(max(0.0, float(np.max(torque, initial=0.0)) / tmax - 1.0))
    out["power"] = _limit(max(0.0, float(np.max(power, initial=0.0)) / pmax - 1.0))
    force = np.asarray(series["force"], dtype=float)
    dt = 1.0 / params.control.rate
    allowed = SLACK_ALLOWED * max(wanted, 1)
    slack = float(np.count_nonzero(force <= SLACK_FORCE)) * dt
    out["slack"] = max(0.0, slack - allowed) / allowed
    return out


def prepare(job: Job) -> float:
    """Solve the reel-in table ``job``'s setting flies with (cached on disk, seconds to solve,
    the same for all its seeds): run once per setting before its seeds, so the workers do not
    solve it side by side. Returns the wall time [s]; a refused setting does nothing."""
    from kite_gu.core.control import solve_table

    t0 = time.perf_counter()
    try:
        params = var.apply(
            scenario.build(job.base, seed=int(job.seed)).params, job.x, job.variables
        )
    except Exception:  # noqa: BLE001 - refused: fly() reports it
        return 0.0
    solve_table(params)
    return time.perf_counter() - t0


def fly(job: Job) -> dict[str, Any]:
    """Fly one seed of one setting in-process; the row :func:`combine` pools."""
    from kite_gu.core import runner

    t0 = time.perf_counter()
    x = tuple(float(v) for v in job.x)
    wanted = job.base.control.supervisor.cycles
    row: dict[str, Any] = {"x": list(x), "seed": int(job.seed)}
    try:
        params = var.apply(scenario.build(job.base, seed=int(job.seed)).params, x, job.variables)
    except Exception as exc:  # noqa: BLE001 - a refused setting is an infeasible one
        row.update(refused=str(exc), energy=0.0, duration=0.0, cycles=0, ended="refused")
        row["violations"] = {"complete": 1.0, **var.coupling(x, job.variables)}
        row["wall_s"] = time.perf_counter() - t0
        return row
    res = runner.run(params, duration=CYCLE_TIME_LIMIT * max(wanted, 1))
    energy, duration, n = cycle_energy(res.cycles)
    v = violations(res.series, res.cycles, wanted, params)
    v.update(var.coupling(x, job.variables))
    row.update(energy=energy, duration=duration, cycles=n, ended=res.ended, violations=v)
    row["traction_energy"] = float(sum(c.traction_energy for c in res.cycles if c.complete))
    row["retraction_cost"] = float(sum(c.retraction_cost for c in res.cycles if c.complete))
    row["min_elevation"] = float(np.min(res.series["theta"])) if res.series["t"].size else math.nan
    row["wall_s"] = time.perf_counter() - t0
    return row


@dataclass
class Evaluation:
    """A setting over its seeds."""

    x: tuple[float, ...]
    power: float
    """[W] net energy of the complete cycles over their duration, pooled over the seeds (NaN:
    no complete cycle)"""
    feasible: bool
    violations: dict[str, float]
    """summed over the seeds"""
    rows: list[dict[str, Any]] = field(default_factory=list)

    @property
    def score(self) -> float:
        """What the optimizer minimizes."""
        if self.feasible and math.isfinite(self.power):
            return -self.power
        return PENALTY * (1.0 + sum(self.violations.values()))

    def why(self) -> str:
        """The violated constraints, in numbers (empty when feasible)."""
        bad = {k: v for k, v in self.violations.items() if v > 0.0}
        return ", ".join(f"{k} {v:.3g}" for k, v in sorted(bad.items()))


def combine(x: Sequence[float], rows: Sequence[dict[str, Any]]) -> Evaluation:
    """Pool the seeds' rows of setting ``x``."""
    energy = sum(r["energy"] for r in rows)
    duration = sum(r["duration"] for r in rows)
    total: dict[str, float] = {}
    for r in rows:
        for k, v in r["violations"].items():
            total[k] = total.get(k, 0.0) + (_limit(float(v)) if k in LIMITS else float(v))
    feasible = bool(rows) and all(v <= 0.0 for v in total.values())
    power = energy / duration if duration > 0.0 else math.nan
    return Evaluation(tuple(float(v) for v in x), power, feasible, total, list(rows))
