"""The runs, executed in worker processes: the closed loop (:func:`fly`), the certificate,
the maximum-reel-in-speed search, and the parallel execution of a plan's tasks."""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kite_gu.core import control as ctl
from kite_gu.core import robust as rb
from kite_gu.core import runner
from kite_gu.core.equilibrium import max_reel_in_speed
from kite_gu.core.errors import ConfigError
from kite_gu.core.params import replace_path

from .claims_common import border_excursion
from .claims_stability import lq_model_points
from .paper import R_CHECK, THETA_REF_CHECK
from .plan import Task, build_params, run_duration


def fly(
    overrides: Sequence[tuple[str, Any]],
    keep_series: bool = False,
    base: str | Path | None = None,
) -> dict:
    """Run the closed loop with ``overrides`` (on the parameter file ``base``, default the
    defaults); on a design point without equilibrium (:class:`ConfigError` from the elevation
    controller design) fly again with ``control.retraction.feedforward = 'none'`` and record
    it.

    Returns
    -------
    dict
        ``ended``, ``crashed``, ``t_end``, ``cycles`` (list of :class:`CycleMetrics`),
        ``requested_cycles``, ``feedforward``, ``feedforward_refused`` (the design point had no
        equilibrium and the run was flown without), ``notes``, ``end_phase``, ``slack_samples``
        (samples with line force <= 0), ``min_force`` [N], ``side`` (+1 left, -1 right, NaN
        if unknown), ``traction_time_s`` and ``traction_low_time_s`` (time in traction below
        ``min_elevation + recovery_margin``, ``traction_low_elevation``: where the wing is in or
        near the low-elevation recovery), ``wing_span`` [m], ``base_pitch`` [rad],
        ``wind_speed`` [m/s] and ``wind_direction`` [rad] (the simulated wind, reported only),
        ``border_excursion`` (:func:`border_excursion` per cycle) and ``series`` (if
        ``keep_series``).
    """
    params = build_params(overrides, base)
    notes: list[str] = []
    rp = params.control.retraction
    # the feed-forward the selected controller actually uses
    feedforward = rp.feedforward if rp.controller == "elevation" else rp.velocity_angle_feedforward
    refused = False
    try:
        res = runner.run(params, duration=run_duration(params))
    except ConfigError as exc:
        if feedforward == "none":
            raise
        refused = True
        notes.append(f"design point refused ({exc}); flown with feedforward 'none'")
        key = "feedforward" if rp.controller == "elevation" else "velocity_angle_feedforward"
        params = replace_path(params, f"control.retraction.{key}", "none")
        feedforward = "none"
        res = runner.run(params, duration=run_duration(params))
    if res.design.note and "no equilibrium" in res.design.note:
        notes.append(f"design: {res.design.note.strip()}")
    s = res.series
    force = s["force"]
    phases = res.phase_names()
    side_cfg = params.control.retraction.side
    side = {"left": 1.0, "right": -1.0}.get(side_cfg, math.nan)
    sup = params.control.supervisor
    trac = phases == ctl.TRACTION
    dt = np.diff(s["t"], prepend=s["t"][0]) if len(phases) else np.zeros(0)
    low = sup.min_elevation + sup.recovery_margin
    out = {
        "traction_time_s": float(np.sum(dt[trac])) if len(phases) else 0.0,
        "traction_low_time_s": float(np.sum(dt[trac & (s["theta"] < low)])) if len(phases) else 0.0,
        "traction_low_elevation": low,
        "ended": res.ended,
        "crashed": res.crashed,
        "t_end": res.t_end,
        "cycles": res.cycles,
        "requested_cycles": params.control.supervisor.cycles,
        "feedforward": feedforward,
        "feedforward_refused": refused,
        "notes": notes,
        "end_phase": str(phases[-1]) if len(phases) else "",
        "slack_samples": int(np.count_nonzero(~(force > 0.0))),
        "min_force": float(np.min(force)) if force.size else math.nan,
        "side": side,
        "wing_span": params.wing.span,
        "base_pitch": params.wing.base_pitch,
        # the simulated wind the run was flown in (reported, never given to the controllers)
        "wind_speed": params.wind.speed,
        "wind_direction": params.wind.direction,
        # the border excursion per cycle (true angles), kept without the series
        "border_excursion": border_excursion(s, res.cycles, side),
    }
    if keep_series:
        out["series"] = s
    return out


def certificate_task(overrides: Sequence[tuple[str, Any]]) -> dict:
    """The certificate of the scenario's flown loops (:func:`kite_gu.core.certificate.certify`)
    over the speeds the schedule flies and over the first certificate's box, and the LQ gains
    at the model's own ``C`` (:func:`lq_model_points`)."""
    from kite_gu.core import certificate as ce

    params = build_params(overrides)
    return {
        "certificate": ce.certify(params),
        "certificate_box": ce.certify(params, rb.OperatingBox(speeds="box")),
        "lq_model": lq_model_points(params),
    }


def execute(task: Task) -> dict:
    """Run one :class:`Task` (in a worker process); exceptions come back as ``error``."""
    t0 = time.perf_counter()
    try:
        if task.key[0] == "vmax":
            p = build_params(task.overrides)
            v = max_reel_in_speed(p, theta=THETA_REF_CHECK, r=R_CHECK, wind_speed=task.key[1])
            out: dict = {"value": v}
        elif task.key[0] == "certificate":
            out = certificate_task(task.overrides)
        else:
            out = fly(task.overrides, task.keep_series, task.base)
    except Exception:  # reported by the parent, which then exits non-zero
        out = {"error": traceback.format_exc()}
    out["wall"] = time.perf_counter() - t0
    return out


def run_tasks(
    tasks: list[Task], jobs: int, log: Callable[[str], None], scheduler: str | None = None
) -> tuple[dict[tuple, dict], dict[tuple, tuple]]:
    """Execute ``tasks`` on ``jobs`` processes (in this process if 1), with a progress bar on
    stderr (:class:`kite_gu.analysis.progress.Progress`; the estimate of the time left weighs
    each task by its expected simulated time ``Task.cost``). ``log`` is kept for messages.
    Returns the result of each task's key, and the keys of the tasks that were the same flight
    as another (:func:`distinct_flights`) with the key of the one flown."""
    from kite_gu.analysis.progress import Progress, run_parallel

    results: dict[tuple, dict] = {}
    flown, same = distinct_flights(tasks)
    bar = Progress(sum(t.cost for t in tasks), len(tasks), prefix="[reproduce] ")

    def progress(task: Task, res: dict) -> None:
        status = "ERROR" if "error" in res else res.get("ended", "ok")
        for t in (task, *same.get(task.key, ())):
            results[t.key] = res if t is task else _shared(res, t, task)
            msg = f"{res['wall']:.1f} s" if t is task else f"the flight of {task.label()}"
            bar.advance(t.cost, f"{t.label()}: {status}, {msg}")

    run_parallel(execute, flown, jobs, lambda i, res: progress(flown[i], res), bar, scheduler)
    return results, {t.key: k for k, ts in same.items() for t in ts}


def distinct_flights(tasks: list[Task]) -> tuple[list[Task], dict[tuple, list[Task]]]:
    """The tasks to execute, and per executed key the tasks that are the same flight: a
    closed-loop run is a function of its parameters alone (the seed among them), so tasks
    whose overrides give equal parameters (the quick plan's one-cycle scenarios and its
    sweeps' points at the default wind, ``c x 1``) are flown once, with the series if any of
    them keeps it."""
    import json

    from kite_gu.core.params import to_mapping

    first: dict[str, int] = {}
    flown: list[Task] = []
    same: dict[tuple, list[Task]] = {}
    for t in tasks:
        if t.key[0] in ("vmax", "certificate"):
            flown.append(t)
            continue
        ident = json.dumps(to_mapping(build_params(t.overrides, t.base)), sort_keys=True)
        if ident not in first:
            first[ident] = len(flown)
            flown.append(t)
            continue
        i = first[ident]
        if t.keep_series and not flown[i].keep_series:
            same[t.key] = [flown[i], *same.pop(flown[i].key, [])]
            flown[i] = t
        else:
            same.setdefault(flown[i].key, []).append(t)
    return flown, same


def _shared(res: dict, task: Task, flown: Task) -> dict:
    """``res`` of the flight ``flown`` as the result of ``task`` (the same parameters): wall
    time 0 (it ran nothing; ``run_info.json`` names the flight), no series unless it keeps
    one."""
    out = dict(res, wall=0.0)
    if not task.keep_series:
        out.pop("series", None)
    return out
