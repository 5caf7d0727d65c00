"""Reproduce the results of the paper (``sec:results``) with the in-process loop.

Runs, in parallel processes, the experiments below with :func:`kite_gu.core.runner.run` and
writes ``claims.json`` (one entry per claim of the paper: the paper's statement and value, the
measured values, the criterion and whether it ``holds``, computed from the measurements), CSV
files of the data behind each claim and PNG figures in the style of the paper's:

1. ``sec:results`` scenario (``W0 = 5 m/s``, reel-in 2.5 m/s requested, ``r`` 150 -> 50 m,
   ``theta_ref = 1 rad``): consecutive power cycles with each retraction controller;
   ``fig:PHTH_PwrCycle``. The comparison of the controllers flies the paper's velocity-angle
   law too (reference ``pi/2``, no feed-forward: :data:`PAPER_LAW`).
2. ``fig:TrackErr_PwrCycles``: mean retraction tracking error versus the reel-in speed (flown
   as set: ``reel_in_schedule = fixed``) and versus the wind speed, one cycle per point, the
   elevation controller, the velocity-angle controller as flown and the paper's law.
3. The traction force model ``eqn:CWTFmodel`` (``ssec:Retr_Reeling``) fitted to the traction
   phases of the scenario, beside the simulator's own ``C_L`` and ``E_eq``;
   ``fig:Exp_PwrCycle_wCWTF``.
4. Power cycles in turbulent wind over many seeds.
5. Invalid settings refused with :class:`~kite_gu.core.errors.ConfigError`.
6. The LMI certificate of the flown loops (``eqn:QuadStabCrit``, :mod:`kite_gu.core.certificate`)
   and the LQ gains of ``tab:control_params_Ctrl``.
7. ``gamma^r`` against ``gamma`` (``fig:GAvsGAreg_PwrCycle_SKPdata``), the roll angle in
   retraction (``ssec:Elevation_Dynamics_Based_Retraction``), the regularization constant ``c``
   swept (``ssec:Velocity_Angle_Based_Retraction``).
8. The two experiments (``fig:Exp_PwrCycle_GAreg``, ``fig:Exp_PwrCycle_ElCtrl``) as scenario files
   (``config/scenarios/experiment1.yaml``, ``experiment2.yaml``: wind, direction, pitch, shear
   and turbulence).

No oracle: a wind option sets the simulated wind only (:func:`kite_gu.scenario.overrides`); the
``control.*`` and ``estimator.*`` parameters a run sets are the controller, the law variant, the
cycles, the requested reel-in speed and its schedule and the factor on ``c``, never a value
derived from the wind.

With ``--graph`` (``scripts/reproduce_paper.sh`` sets it) also one power cycle per retraction
controller through the node graph (``scripts/full_cycle.sh``: five processes over DDS, recorded
to a bag), each analysed from its bag (:mod:`kite_gu.analysis`: ``DIR/graph_<controller>/``,
the comparison in ``DIR/graph_compare/``), and the scenario's claims computed again from those
runs (ids ``graph.*``).

``DIR/report.md`` lists every claim: the paper's statement and value, the measured value, the
criterion and whether it holds (a claim that does not hold is shown, with its reason when
known), and embeds the figures. The runs go in parallel on ``--jobs`` processes, with a progress
bar and an estimate of the time left on stderr.

Run as ``python -m kite_gu.apps.reproduce --out DIR [--quick] [--jobs N] [--graph]`` or
``scripts/reproduce_paper.sh --out DIR [--quick] [--jobs N] [--no-graph]``. Exit code 0 whether
or not the claims hold (they are results); non-zero only when something failed to run
(including a graph run that left no bag that can be analysed).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kite_gu import scenario
from kite_gu.core import control as ctl
from kite_gu.core import laws, runner
from kite_gu.core import robust as rb
from kite_gu.core.equilibrium import max_reel_in_speed
from kite_gu.core.errors import ConfigError
from kite_gu.core.metrics import CycleMetrics, cycle_metrics
from kite_gu.core.params import SystemParams, load_params, replace_path

CONTROLLERS = ("elevation", "velocity_angle")
#: the paper's velocity-angle law (eqn:GA_Ref_Retract about pi/2, eqn:VelocityAngleCtrlLaw
#: without feed-forward) with the flown gain K_c: a variant flown for the comparisons
PAPER_LAW = "velocity_angle_paper"
PAPER_LAW_OVERRIDES = (
    ("control.retraction.velocity_angle_reference", "border"),
    ("control.retraction.velocity_angle_feedforward", "none"),
)
#: the variants of the comparisons (scenario and sweeps)
VARIANTS = (*CONTROLLERS, PAPER_LAW)
CONTROLLER_LABEL = {
    "elevation": "elevation (state feedback, eqn:K_statefeedback)",
    "velocity_angle": "regularized velocity angle (eqn:VelocityAngleCtrlLaw)",
    PAPER_LAW: "the paper's regularized velocity-angle law (reference pi/2, no feed-forward)",
}

# Paper values (sec:results, ssec:Retr_Reeling, fig:Exp_PwrCycle_wCWTF, tab:control_params_Ctrl).
PAPER_WIND_SPEED = 5.0  # W0 [m/s]
PAPER_REEL_IN_SPEED = 2.5  # [m/s]
PAPER_SWITCH_TO_RETRACTION = 73.0  # [s], "Around 73 s, the controller switches ..."
PAPER_SWITCH_TO_TRACTION = 138.0  # [s], "Around 138 s, the controller switches ..."
PAPER_C_L = 0.8
PAPER_E_EQ = (3.2, 3.7)
PAPER_K_SF = (-1.4, -4.6)  # [m/rad, m s/rad], printed sign (B = [0, -C])
PAPER_K_C = 0.28  # [m/rad] gamma_r feedback gain (retraction)
PAPER_LQ_POINT = {"theta_ref": 1.0, "r": 150.0, "r_dot": -2.5, "c_theta": 0.15}
PAPER_ROLL_MAX = math.radians(18.0)  # [rad] "the roll angle was within +-18 deg"
PAPER_C_SCALES = (0.5, 0.75, 1.0, 1.5, 2.0)  # factors on c = W_est / r of eqn:Gamma_reg

# Criteria (stated in each claim).
TRACKING_LIMIT = 0.2  # [rad] mean |theta_ref - theta| over a retraction
TIMING_TOLERANCE = 10.0  # [s] phase switch times beside the paper's
FORCE_RATIO_LIMIT = 0.5  # mean retraction force / mean traction force
FIT_TOLERANCE = 0.2  # relative, fitted C_L and E_eq versus the simulator's means
HELD_OUT_TOLERANCE = 0.1  # relative, mean model force vs measured on held-out traction data
PAPER_FIT_TOLERANCE = 0.2  # relative, fitted values versus the paper's
LQ_TOLERANCE = 0.1  # relative, LQ gains at the paper's operating point versus the table's
TURBULENCE_INTENSITY = 0.1  # relative std of each turbulence component (WindParams)
THETA_REF_CHECK = 1.0  # [rad] elevation of the maximum-reel-in-speed check
R_CHECK = 150.0  # [m] line length of the maximum-reel-in-speed check
#: gamma_r ~ gamma where the wing's tangential speed exceeds this many times the wind at the
#: wing: with c r = W the regularization moves the angle by at most asin(W / v) (pi/6 here)
FAST_SPEED_RATIO = 2.0
#: ... and the wing is static where it is below this fraction of the wind at the wing: the
#: regularization then outweighs the wing's own motion ten to one (within asin(0.1) of beta)
STATIC_SPEED_RATIO = 0.1
GAMMA_MEDIAN_LIMIT = 0.1  # [rad] median |gamma_r - gamma| in fast crosswind flight
GAMMA_P95_LIMIT = math.asin(1.0 / FAST_SPEED_RATIO)  # [rad] its 95th percentile
#: "near pi/2" at the static border position: the border region of the robustness analysis
BORDER_OFFSET_LIMIT = rb.RetractionUncertainty().phi_offset_max  # [rad]
C_SCALE_BAND = 0.05  # [rad] largest spread of the mean tracking errors over the c sweep
FORCE_DROP_MIN, FORCE_DROP_MAX = 2.0, 3.0  # "the force drops by a factor of two to three"

#: the paper's experiments as scenario files (config/scenarios/): number -> (file, figure,
#: retraction controller, the paper's fitted E_eq)
EXPERIMENTS = {
    1: ("experiment1.yaml", "fig:Exp_PwrCycle_GAreg", "velocity_angle", 3.7),
    2: ("experiment2.yaml", "fig:Exp_PwrCycle_ElCtrl", "elevation", 3.2),
}

CLAIM_IDS = tuple(
    [
        f"scenario.{c}.{k}"
        for c in CONTROLLERS
        for k in (
            "cycles_complete",
            "theta_tracking",
            "phi_past_border",
            "net_energy_positive",
            "retraction_force_ratio",
            "phase_timing",
        )
    ]
    + [
        "scenario.elevation_tracks_better",
        "tracking.reel_speed",
        "tracking.reel_speed.feasible",
        "tracking.wind_speed",
        "tracking.wind_speed.feasible",
        "loyd.force_model_fit",
        "loyd.c_l",
        "loyd.e_eq",
        "loyd.paper_values",
        "turbulence.elevation",
        "turbulence.velocity_angle",
        "bad_input.min_length",
        "bad_input.k_sf_sign",
        "bad_input.gamma_limits",
        "certificate.elevation",
        "certificate.velocity_angle",
        "lq.table_gains",
        "gamma_r.crosswind",
        "gamma_r.static",
        "roll.elevation",
        "roll.velocity_angle",
        "regularization.c_insensitive",
    ]
    + [
        f"experiment{n}.{k}"
        for n in EXPERIMENTS
        for k in ("cycles_complete", "force_drop", "net_energy_positive", "force_model_values")
    ]
    + ["experiment2.pitch_effect"]
)


@dataclass(frozen=True)
class Plan:
    """What to run: cycles of the scenario, sweep points [m/s], turbulence seeds, the factors
    on the regularization constant ``c`` and the cycles of each experiment."""

    scenario_cycles: int
    reel_speeds: tuple[float, ...]
    wind_speeds: tuple[float, ...]
    seeds: tuple[int, ...]
    turbulence_cycles: int
    c_scales: tuple[float, ...] = ()
    experiment_cycles: int = 1


FULL = Plan(
    scenario_cycles=3,
    reel_speeds=tuple(round(0.5 * k, 2) for k in range(1, 9)),  # 0.5 .. 4.0
    wind_speeds=tuple(float(w) for w in range(3, 9)),  # 3 .. 8
    seeds=tuple(range(1, 21)),
    turbulence_cycles=3,
    c_scales=PAPER_C_SCALES,
    experiment_cycles=3,
)
QUICK = Plan(
    scenario_cycles=1,
    reel_speeds=(0.5, 2.5, 4.0),
    wind_speeds=(3.0, 5.0, 8.0),
    seeds=(1, 2, 3),
    turbulence_cycles=1,
    c_scales=(0.5, 1.0, 2.0),
    experiment_cycles=1,
)


def scenario_dir() -> Path:
    """``config/scenarios/`` of the source tree this module comes from, else of the installed
    package (``share/kite_gu/config/scenarios``)."""
    for parent in Path(__file__).resolve().parents:
        cand = parent / "config" / "scenarios"
        if (cand / EXPERIMENTS[1][0]).is_file():
            return cand
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("kite_gu")) / "config" / "scenarios"


def experiment_file(n: int) -> Path:
    """The scenario file of the paper's experiment ``n`` (1 or 2)."""
    return scenario_dir() / EXPERIMENTS[n][0]


# --------------------------------------------------------------------------------------------
# Runs (executed in worker processes)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Task:
    """One unit of work: a closed-loop run, a maximum-reel-in-speed search or the certificate.

    ``key`` identifies the result: ``("scenario", variant)``, ``("reel", variant, v)``,
    ``("wind", variant, W)``, ``("turbulence", controller, seed)``, ``("vmax", W)``,
    ``("table_gain",)`` (the paper's law with the table's ``K_c``), ``("c_scale", k)``,
    ``("experiment", n)``, ``("experiment_pitch", n)`` (experiment ``n`` with the default
    pitch) or ``("certificate",)``. ``base`` is a parameter file the overrides apply to
    (default: the defaults). ``cost`` is the expected simulated time [s], used only for the
    progress estimate.
    """

    key: tuple
    overrides: tuple[tuple[str, Any], ...] = ()
    keep_series: bool = False
    cost: float = 100.0
    base: str | None = None

    def label(self) -> str:
        kind = self.key[0]
        if kind == "vmax":
            return f"max reel-in speed at W0={self.key[1]:g} m/s"
        if kind == "scenario":
            return f"scenario {self.key[1]}"
        if kind == "reel":
            return f"reel-in {self.key[2]:g} m/s {self.key[1]}"
        if kind == "wind":
            return f"wind {self.key[2]:g} m/s {self.key[1]}"
        if kind == "table_gain":
            return f"the paper's law with K_c {PAPER_K_C:g}"
        if kind == "c_scale":
            return f"c x {self.key[1]:g} velocity_angle"
        if kind == "experiment":
            return f"experiment {self.key[1]}"
        if kind == "experiment_pitch":
            return f"experiment {self.key[1]} with the default pitch"
        if kind == "certificate":
            return "LMI certificate and LQ gains"
        return f"turbulence seed {self.key[2]} {self.key[1]}"


def build_params(
    overrides: Iterable[tuple[str, Any]], base: str | Path | None = None
) -> SystemParams:
    """Parameters of the file ``base`` (default: the defaults) with ``overrides`` (dotted
    path, value) applied in order."""
    p = load_params(base) if base is not None else SystemParams()
    for path, value in overrides:
        p = replace_path(p, path, value)
    return p


def run_duration(params: SystemParams) -> float:
    """Time limit [s] of a run: generous for the configured cycles and reel-in speed."""
    c = params.control
    cycles = max(c.supervisor.cycles, 1)
    reel_in = max(abs(c.reeling.retraction_speed), 0.1)
    span = c.supervisor.max_length - c.supervisor.min_length
    return 200.0 + cycles * (150.0 + span / reel_in)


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


def _run_overrides(controller: str, cycles: int, **extra: Any) -> tuple[tuple[str, Any], ...]:
    """Overrides of one run: the scenario options' own mapping (:func:`kite_gu.scenario.overrides`,
    as ``scripts/run.sh`` and ``scripts/full_cycle.sh`` take them). ``controller`` is a
    retraction controller or :data:`PAPER_LAW` (the velocity-angle controller with
    :data:`PAPER_LAW_OVERRIDES`). ``extra``: ``reel_speed`` (requested reel-in [m/s] > 0),
    ``wind_speed`` (W0 [m/s]; the simulated wind only, never a control parameter), ``seed``
    (with turbulence :data:`TURBULENCE_INTENSITY`), ``fixed_reel_in`` (True: the requested
    speed is flown, ``control.reeling.reel_in_schedule = fixed``), ``sets`` (more overrides,
    applied last)."""
    seed = extra.get("seed")
    out = scenario.overrides(
        retraction="velocity_angle" if controller == PAPER_LAW else controller,
        cycles=cycles,
        reel_in_speed=extra.get("reel_speed"),
        wind_speed=extra.get("wind_speed"),
        turbulence=TURBULENCE_INTENSITY if seed is not None else None,
        seed=seed,
    )
    if controller == PAPER_LAW:
        out += PAPER_LAW_OVERRIDES
    if extra.get("fixed_reel_in"):
        out += (("control.reeling.reel_in_schedule", "fixed"),)
    return out + tuple(extra.get("sets", ()))


def make_tasks(plan: Plan) -> list[Task]:
    """All tasks of a plan, longest first (better packing on few cores)."""
    tasks: list[Task] = []
    for c in VARIANTS:
        tasks.append(
            Task(
                ("scenario", c),
                _run_overrides(c, plan.scenario_cycles),
                c in CONTROLLERS,
                170.0 * plan.scenario_cycles,
            )
        )
        for v in plan.reel_speeds:
            ov = _run_overrides(c, 1, reel_speed=v, fixed_reel_in=True)
            tasks.append(Task(("reel", c, v), ov, False, 120.0 + 70.0 / v))
        for w in plan.wind_speeds:
            tasks.append(Task(("wind", c, w), _run_overrides(c, 1, wind_speed=w), False, 170.0))
    for c in CONTROLLERS:
        for seed in plan.seeds:
            tasks.append(
                Task(
                    ("turbulence", c, seed),
                    _run_overrides(c, plan.turbulence_cycles, seed=seed),
                    False,
                    170.0 * plan.turbulence_cycles,
                )
            )
    gain = (("control.retraction.gain", PAPER_K_C),)
    tasks.append(Task(("table_gain",), _run_overrides(PAPER_LAW, 1, sets=gain), False, 170.0))
    for k in plan.c_scales:
        ov = _run_overrides("velocity_angle", 1, sets=(("estimator.c_scale", k),))
        tasks.append(Task(("c_scale", k), ov, False, 170.0))
    for n in EXPERIMENTS:
        base = str(experiment_file(n))
        ov = scenario.overrides(cycles=plan.experiment_cycles)
        cost = 130.0 * plan.experiment_cycles
        tasks.append(Task(("experiment", n), ov, True, cost, base))
        if n == 2:
            pitch = (("wing.base_pitch", SystemParams().wing.base_pitch),)
            tasks.append(Task(("experiment_pitch", n), ov + pitch, True, cost, base))
    tasks.append(Task(("certificate",), _run_overrides("elevation", 1), False, 60.0))
    for w in sorted(set(plan.wind_speeds) | {PAPER_WIND_SPEED}):
        tasks.append(Task(("vmax", w), (), False, 40.0))
    tasks.sort(key=lambda t: -t.cost)
    return tasks


def run_tasks(
    tasks: list[Task], jobs: int, log: Callable[[str], None], scheduler: str | None = None
) -> dict[tuple, dict]:
    """Execute ``tasks`` on ``jobs`` processes (in this process if 1), with a progress bar on
    stderr (:class:`kite_gu.analysis.progress.Progress`; the estimate of the time left weighs
    each task by its expected simulated time ``Task.cost``). ``log`` is kept for messages."""
    from kite_gu.analysis.progress import Progress, run_parallel

    results: dict[tuple, dict] = {}
    bar = Progress(sum(t.cost for t in tasks), len(tasks), prefix="[reproduce] ")

    def progress(task: Task, res: dict) -> None:
        results[task.key] = res
        status = "ERROR" if "error" in res else res.get("ended", "ok")
        bar.advance(task.cost, f"{task.label()}: {status}, {res['wall']:.1f} s")

    run_parallel(execute, tasks, jobs, lambda i, res: progress(tasks[i], res), bar, scheduler)
    return results


# --------------------------------------------------------------------------------------------
# Claims
# --------------------------------------------------------------------------------------------


def claim(
    cid: str,
    label: str,
    statement: str,
    paper_value: Any,
    criterion: str,
    measured: Any,
    holds: bool,
    summary: str,
    note: str = "",
) -> dict:
    """One ``claims.json`` entry; ``holds`` must have been computed from ``measured``."""
    return {
        "id": cid,
        "paper_label": label,
        "statement": statement,
        "paper_value": paper_value,
        "criterion": criterion,
        "measured": measured,
        "holds": bool(holds),
        "summary": summary,
        "note": note,
    }


def _fmt(values: Iterable[float], fmt: str = "{:.3f}") -> str:
    return ", ".join("nan" if v != v else fmt.format(v) for v in values)


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.remainder(a + math.pi, 2.0 * math.pi) - math.pi


def _phase_mask(series: dict, name: str, c: CycleMetrics) -> np.ndarray:
    t = series["t"]
    in_cycle = (t >= c.start) & (t < c.end) if c.complete else (t >= c.start)
    return in_cycle & (series["phase"] == runner.PHASE_CODE[name])


def border_excursion(series: dict, cycles: list[CycleMetrics], side: float) -> list[float]:
    """Per cycle, ``max side (phi - phi_W)`` over the retraction samples [rad] (true angles).

    With an unknown configured side (``'nearest'``) the side of each retraction is the sign of
    its mean ``phi - phi_W``.
    """
    out = []
    rel = _wrap(series["phi"] - series["phi_w"])
    for c in cycles:
        m = _phase_mask(series, ctl.RETRACTION, c)
        if not m.any():
            out.append(math.nan)
            continue
        s = side if side == side else (1.0 if np.mean(rel[m]) >= 0.0 else -1.0)
        out.append(float(np.max(s * rel[m])))
    return out


def reel_in_forces(series: dict, cycles: list[CycleMetrics]) -> dict:
    """Per cycle, the line force over the whole reel-in (transition and retraction) relative
    to the mean traction force: time mean, and mean per metre of line reeled in (samples
    weighted by the reel-in speed); the line reeled in in each phase [m] and the azimuth from
    the wind at the hand-over to the retraction controller (true angles) [rad]."""
    f, rd = series["force"], series["r_dot"]
    rel = np.abs(_wrap(series["phi"] - series["phi_w"]))
    dt = np.diff(series["t"], prepend=series["t"][0])
    out: dict[str, list[float]] = {
        "transition_and_retraction_ratio": [],
        "reel_in_weighted_ratio": [],
        "transition_reel_in_m": [],
        "retraction_reel_in_m": [],
        "handover_azimuth_rad": [],
    }
    for c in cycles:
        tr, re = _phase_mask(series, ctl.TRANSITION, c), _phase_mask(series, ctl.RETRACTION, c)
        both = tr | re
        ftr = c.traction_mean_force
        w = np.where(both & (rd < 0.0), -rd, 0.0)
        out["transition_and_retraction_ratio"].append(
            float(np.mean(f[both])) / ftr if both.any() and ftr > 0 else math.nan
        )
        out["reel_in_weighted_ratio"].append(
            float(np.sum(f * w) / np.sum(w)) / ftr if np.sum(w) > 0 and ftr > 0 else math.nan
        )
        out["transition_reel_in_m"].append(float(np.sum(np.where(tr & (rd < 0), -rd, 0) * dt)))
        out["retraction_reel_in_m"].append(float(np.sum(np.where(re & (rd < 0), -rd, 0) * dt)))
        i = np.flatnonzero(re)
        out["handover_azimuth_rad"].append(float(rel[i[0]]) if i.size else math.nan)
    return out


def scenario_claims(results: dict, plan: Plan) -> list[dict]:
    """Claims of the ``sec:results`` scenario, per controller, and the comparison.

    ``results`` holds ``("scenario", c)`` for both controllers; the comparison is judged
    against ``("scenario", PAPER_LAW)`` where it is there (else between the controllers as
    flown), with ``("table_gain",)`` reported beside it; ``("vmax", W0)`` names the wing's
    maximum reel-in speed in the timing claim's reason.
    """
    out = []
    n_req = plan.scenario_cycles
    mean_err = {}
    vmax = results.get(("vmax", PAPER_WIND_SPEED), {}).get("value", math.nan)
    for c in CONTROLLERS:
        r = results[("scenario", c)]
        cyc: list[CycleMetrics] = r["cycles"]
        complete = [x for x in cyc if x.complete]
        all_done = r["ended"] == "cycles" and len(complete) == n_req == len(cyc)
        name = CONTROLLER_LABEL[c]
        pre = f"scenario.{c}"
        out.append(
            claim(
                f"{pre}.cycles_complete",
                "sec:results",
                f"{n_req} consecutive power cycles fly without a crash ({name})",
                f"{n_req} cycles",
                "run ended because all cycles were flown (not a crash or the time limit), every "
                "cycle has a retraction phase",
                {
                    "ended": r["ended"],
                    "complete_cycles": len(complete),
                    "requested_cycles": n_req,
                    "t_end_s": r["t_end"],
                },
                all_done,
                f"{len(complete)}/{n_req} complete, ended '{r['ended']}'",
            )
        )
        errs = [x.retraction_tracking_error for x in cyc]
        mean_err[c] = float(np.mean(errs)) if errs else math.nan
        ok = len(errs) == n_req and all(e < TRACKING_LIMIT for e in errs)
        out.append(
            claim(
                f"{pre}.theta_tracking",
                "fig:PHTH_PwrCycle",
                f"during retraction theta tracks theta_ref = 1 rad ({name})",
                "theta_ref = 1 rad tracked",
                f"mean |theta_ref - theta| over each retraction below {TRACKING_LIMIT} rad",
                {"mean_abs_error_rad": errs},
                ok,
                f"mean |err| per cycle {_fmt(errs)} rad",
            )
        )
        exc = border_excursion(r["series"], cyc, r["side"])
        ok = len(exc) == n_req and all(e > 0.5 * math.pi for e in exc)
        out.append(
            claim(
                f"{pre}.phi_past_border",
                "sec:results",
                "phi becomes slightly larger than pi/2 due to the reel-in speed: the wing "
                f"surpasses the GU against the wind ({name})",
                "max (phi - phi_W) slightly > pi/2",
                "max side*(phi - phi_W) over each retraction > pi/2 (true angles)",
                {"max_side_phi_rel_rad": exc, "pi_over_2": 0.5 * math.pi},
                ok,
                f"max side*(phi-phi_W) {_fmt(exc)} rad (pi/2 = 1.571)",
            )
        )
        net = [x.net_energy for x in cyc]
        ok = len(net) == n_req and all(e > 0.0 for e in net) and all_done
        out.append(
            claim(
                f"{pre}.net_energy_positive",
                "sec:results",
                f"the power cycles give a positive net energy output ({name})",
                "net energy > 0",
                "net mechanical energy at the drum > 0 in every cycle (and all cycles complete)",
                {
                    "net_energy_J": net,
                    "traction_energy_J": [x.traction_energy for x in cyc],
                    "retraction_energy_J": [x.retraction_energy for x in cyc],
                },
                ok,
                f"net {_fmt([e * 1e-3 for e in net], '{:.1f}')} kJ",
            )
        )
        ratio = [x.force_ratio for x in cyc]
        ok = len(ratio) == n_req and all(q <= FORCE_RATIO_LIMIT for q in ratio)
        reel = reel_in_forces(r["series"], cyc)
        out.append(
            claim(
                f"{pre}.retraction_force_ratio",
                "sec:results",
                f"a significant drop in traction force during the retraction phase ({name})",
                "significant drop (checked as: at most half)",
                f"mean retraction force / mean traction force <= {FORCE_RATIO_LIMIT} per cycle",
                {
                    "ratio": ratio,
                    "traction_mean_force_N": [x.traction_mean_force for x in cyc],
                    "retraction_mean_force_N": [x.retraction_mean_force for x in cyc],
                    **reel,
                },
                ok,
                f"ratio per cycle {_fmt(ratio, '{:.2f}')} (transition + retraction "
                f"{_fmt(reel['transition_and_retraction_ratio'], '{:.2f}')}, per metre reeled "
                f"in {_fmt(reel['reel_in_weighted_ratio'], '{:.2f}')})",
                "the retraction phase starts when the transition hands the wing over at the "
                "border (the paper's experiments: a transient flight to the border, then the "
                "retraction controller); measured beside the criterion: the mean force over "
                "transition and retraction together, the force per metre of line reeled in over "
                "both (integral of F |r_dot| over the reel-in / its length) and the line reeled "
                "in in each phase" + ("" if ok else "; not tuned: reported as measured"),
            )
        )
        if cyc:
            c1 = cyc[0]
            t_out, t_re, t_back = c1.traction_end_time, c1.retraction_start_time, c1.end
            v_set, v_flown = c1.reel_in_speed_set, c1.reel_in_speed_mean
        else:
            t_out = t_re = t_back = v_set = v_flown = math.nan
        ok_out = abs(t_out - PAPER_SWITCH_TO_RETRACTION) <= TIMING_TOLERANCE
        ok_back = abs(t_back - PAPER_SWITCH_TO_TRACTION) <= TIMING_TOLERANCE
        ok = bool(cyc) and cyc[0].complete and ok_out and ok_back
        why = ""
        if cyc and not ok_back:
            why = (
                f"; not holding: the return to traction is {t_back - PAPER_SWITCH_TO_TRACTION:+.1f}"
                f" s from the paper's 138 s; the retraction reeled in at {v_flown:.2f} m/s "
                f"(scheduled {v_set:.2f} m/s from the wind estimate; the paper's "
                f"{PAPER_REEL_IN_SPEED:g} m/s"
                + (
                    f" is beyond this wing's maximum {vmax:.2f} m/s at W0 = "
                    f"{PAPER_WIND_SPEED:g} m/s, r = {R_CHECK:g} m"
                    if vmax == vmax
                    else " is not flown"
                )
                + ")"
            )
        out.append(
            claim(
                f"{pre}.phase_timing",
                "sec:results, fig:PHTH_PwrCycle",
                "around 73 s the controller switches from traction to retraction, around 138 s "
                f"back to traction ({name})",
                {
                    "traction_to_retraction_s": PAPER_SWITCH_TO_RETRACTION,
                    "retraction_to_traction_s": PAPER_SWITCH_TO_TRACTION,
                },
                f"first cycle: end of traction within {TIMING_TOLERANCE:g} s of 73 s and the "
                f"return to traction within {TIMING_TOLERANCE:g} s of 138 s",
                {
                    "traction_end_s": t_out,
                    "retraction_start_s": t_re,
                    "back_to_traction_s": t_back,
                    "transition_duration_s": cyc[0].transition_duration if cyc else math.nan,
                    "retraction_duration_s": cyc[0].retraction_duration if cyc else math.nan,
                    "reel_in_speed_set_m_s": v_set,
                    "reel_in_speed_flown_m_s": v_flown,
                    "max_reel_in_speed_m_s": vmax,
                },
                ok,
                f"traction end {t_out:.1f} s, retraction {t_re:.1f} s, back {t_back:.1f} s "
                f"(reel-in {v_flown:.2f} m/s)",
                "the paper's simulation names one switch traction -> retraction at 73 s; here "
                "a transition phase (flight to the border, line reeled in slowly) starts at the "
                "end of traction (compared with 73 s) and the retraction law takes over at "
                "retraction_start_s" + why,
            )
        )
    e_el, e_va = mean_err["elevation"], mean_err["velocity_angle"]
    paper = results.get(("scenario", PAPER_LAW))
    measured: dict[str, Any] = {"elevation_rad": e_el, "velocity_angle_flown_rad": e_va}
    note = ""
    if paper is not None:
        pc = paper["cycles"]
        errs = [x.retraction_tracking_error for x in pc]
        finite = [e for e in errs if e == e]
        e_pa = float(np.mean(finite)) if finite else math.nan
        n_done = sum(x.complete for x in pc)
        complete = paper["ended"] == "cycles" and n_done == n_req == len(pc)
        measured.update(
            velocity_angle_paper_law_rad=e_pa,
            paper_law_errors_rad=errs,
            paper_law_ended=paper["ended"],
            paper_law_end_phase=paper["end_phase"],
            paper_law_t_end_s=paper["t_end"],
            paper_law_complete_cycles=n_done,
        )
        table = results.get(("table_gain",))
        if table is not None:
            tc = table["cycles"]
            measured["paper_law_table_gain"] = {
                "k_c": PAPER_K_C,
                "ended": table["ended"],
                "end_phase": table["end_phase"],
                "t_end_s": table["t_end"],
                "complete_cycles": sum(x.complete for x in tc),
                "retraction_tracking_error_rad": [x.retraction_tracking_error for x in tc],
            }
            if table["crashed"]:
                note = (
                    f"the paper's law with the table's K_c = {PAPER_K_C:g} m/rad crashes here "
                    f"({table['ended']} in phase {table['end_phase']} at "
                    f"{table['t_end']:.1f} s): the comparison flies it with the flown K_c "
                    "(control.retraction.gain)"
                )
        holds = e_el < e_pa and complete
        crit = (
            "mean over the scenario's cycles of the mean retraction |theta_ref - theta|: "
            "elevation < the paper's velocity-angle law (velocity_angle_reference border = "
            "pi/2, velocity_angle_feedforward none, flown K_c), all its cycles complete; the "
            "velocity-angle controller as flown (reference about the static wing's "
            "orientation, load feed-forward) reported beside"
        )
        summary = (
            f"elevation {e_el:.3f} vs the paper's velocity-angle law {e_pa:.3f} rad (as flown "
            f"{e_va:.3f} rad)"
        )
        if not complete:
            summary += (
                f"; the paper's law: {n_done}/{n_req} cycles complete, ended '{paper['ended']}' "
                f"in phase {paper['end_phase']} at {paper['t_end']:.1f} s (its error over the "
                f"retractions it flew)"
            )
        note = "; ".join(
            x
            for x in (
                "premise changed: both controllers as flown have the bias the paper names "
                "removed (feed-forward, reference about the static orientation), so the "
                "paper's comparison is judged with the paper's velocity-angle law",
                note,
            )
            if x
        )
    else:
        holds = e_el < e_va
        crit = (
            "mean over the scenario's cycles of the mean retraction |theta_ref - theta|: "
            "elevation < velocity angle, both as flown (the paper's law is not flown here)"
        )
        summary = f"elevation {e_el:.3f} vs velocity angle {e_va:.3f} rad"
    out.append(
        claim(
            "scenario.elevation_tracks_better",
            "sec:results, fig:PHTH_PwrCycle",
            "the tracking of theta_ref during retraction is better achieved by the state "
            "feedback (elevation) controller",
            "elevation error < velocity-angle error",
            crit,
            measured,
            holds,
            summary,
            note,
        )
    )
    return out


def sweep_rows(results: dict, kind: str, xs: Sequence[float], vmax: dict) -> list[dict]:
    """Rows of a tracking-error sweep (``kind`` 'reel' or 'wind'), one per point and variant
    (:data:`VARIANTS`); ``vmax`` maps the wind speed to the wing's maximum reel-in speed.
    ``reel_in_speed`` is the requested speed, ``reel_in_speed_set`` the one the supervisor set
    (mean over the retraction) and ``reel_in_speed_flown`` the drum's measured mean."""
    rows = []
    for x in xs:
        wind = PAPER_WIND_SPEED if kind == "reel" else x
        reel = x if kind == "reel" else PAPER_REEL_IN_SPEED
        for c in VARIANTS:
            r = results[(kind, c, x)]
            cyc = r["cycles"]
            c1 = cyc[0] if cyc else None
            complete = r["ended"] == "cycles" and c1 is not None and c1.complete
            notes = list(r["notes"])
            end = ""
            if r["crashed"]:
                end = f"{r['ended']} in phase {r['end_phase']} at t={r['t_end']:.1f} s"
                if r["end_phase"] == ctl.TRACTION and r["traction_time_s"] > 0.0:
                    end += (
                        f" (the wing spent {r['traction_low_time_s']:.0f} of "
                        f"{r['traction_time_s']:.0f} s of traction below "
                        f"{r['traction_low_elevation']:.2f} rad, in or near the low-elevation "
                        "recovery: the figure-eights are not sustained at this wind speed)"
                    )
            elif not complete:
                end = f"incomplete: ended '{r['ended']}' in phase {r['end_phase']}"
            if end:
                notes.append(end)
            rows.append(
                {
                    "x": x,
                    "controller": c,
                    "error": c1.retraction_tracking_error if c1 else math.nan,
                    "ended": r["ended"],
                    "crashed": r["crashed"],
                    "complete": complete,
                    "feedforward": r["feedforward"],
                    "feedforward_refused": r["feedforward_refused"],
                    "wind_speed": wind,
                    "reel_in_speed": reel,
                    "reel_in_speed_set": c1.reel_in_speed_set if c1 else math.nan,
                    "reel_in_speed_flown": c1.reel_in_speed_mean if c1 else math.nan,
                    "max_reel_in_speed": vmax[wind],
                    "notes": "; ".join(notes),
                    "end": end,
                }
            )
    return rows


def sweep_claims(rows: list[dict], kind: str) -> list[dict]:
    """Point-by-point comparison over one sweep: the elevation controller against the paper's
    velocity-angle law (:data:`PAPER_LAW`), the velocity-angle controller as flown beside."""
    by_x: dict[float, dict[str, dict]] = {}
    for row in rows:
        by_x.setdefault(row["x"], {})[row["controller"]] = row
    unit = "m/s"
    what = "reel-in speed" if kind == "reel" else "wind speed W0"
    points = []
    for x, d in by_x.items():
        el, pa, va = d["elevation"], d[PAPER_LAW], d["velocity_angle"]
        feasible = el["reel_in_speed"] <= el["max_reel_in_speed"]
        reasons = []
        for row in (el, pa):
            if not row["complete"]:
                reasons.append(f"{row['controller']}: {row['end']}")
        if not reasons and not el["error"] < pa["error"]:
            reasons.append(
                f"elevation error {el['error']:.3f} >= the paper's velocity-angle law "
                f"{pa['error']:.3f} rad"
            )
        if not feasible:
            reasons.append(
                f"reel-in {el['reel_in_speed']:g} m/s is beyond this wing's maximum "
                f"{el['max_reel_in_speed']:.2f} m/s at W0={el['wind_speed']:g} m/s "
                f"(theta={THETA_REF_CHECK:g} rad, r={R_CHECK:g} m)"
            )
        passed = el["complete"] and pa["complete"] and el["error"] < pa["error"]
        for row in (el, pa):
            if row["feedforward_refused"]:
                reasons.append(
                    f"{row['controller']} flown without feed-forward (no equilibrium at the "
                    "design point)"
                )
        pt = {
            "x": x,
            "elevation_error": el["error"],
            "velocity_angle_paper_error": pa["error"],
            "velocity_angle_flown_error": va["error"],
            "velocity_angle_flown_complete": bool(va["complete"]),
            "reel_in_speed_requested": el["reel_in_speed"],
            "reel_in_speed_flown": {c: d[c]["reel_in_speed_flown"] for c in VARIANTS if c in d},
            "passed": bool(passed),
            "feasible": bool(feasible),
            "reasons": reasons,
        }
        points.append(pt)
    label = "fig:TrackErr_PwrCycles_Rdot" if kind == "reel" else "fig:TrackErr_PwrCycles_W0"
    if kind == "reel":
        cond = (
            f"W0 = {PAPER_WIND_SPEED:g} m/s, the reel-in speed flown as set "
            "(reel_in_schedule fixed)"
        )
    else:
        cond = "reel-in 2.5 m/s requested, flown as the wind schedule allows"
    base = f"tracking.{'reel_speed' if kind == 'reel' else 'wind_speed'}"
    feas = [p for p in points if p["feasible"]]
    out = []
    for cid, subset, scope in (
        (base, points, "every point of the sweep"),
        (
            f"{base}.feasible",
            feas,
            "the points where the requested reel-in speed is within the wing's maximum (a "
            "static border position exists at theta_ref, r = 150 m)",
        ),
    ):
        n_pass = sum(p["passed"] for p in subset)
        ok = bool(subset) and n_pass == len(subset)
        fails = [
            f"{p['x']:g} {unit}: " + "; ".join(p["reasons"]) for p in subset if not p["passed"]
        ]
        n_flown = sum(
            p["velocity_angle_flown_complete"]
            and p["elevation_error"] < p["velocity_angle_flown_error"]
            for p in subset
        )
        out.append(
            claim(
                cid,
                label,
                f"the state feedback (elevation) controller has a lower average theta tracking "
                f"error than the velocity-angle controller over the {what} ({cond}, one "
                "retraction per point)",
                "dashed (state feedback) below solid (regularized velocity angle)",
                f"elevation error < the paper's velocity-angle law's error (reference pi/2, no "
                f"feed-forward, flown K_c), both cycles complete, at {scope}; the "
                "velocity-angle controller as flown reported beside",
                {
                    "points": subset,
                    "passed": n_pass,
                    "total": len(subset),
                    "elevation_below_flown_velocity_angle": int(n_flown),
                },
                ok,
                f"{n_pass}/{len(subset)} points (against the velocity-angle law as flown: "
                f"{n_flown}/{len(subset)})",
                "; ".join(
                    x
                    for x in (
                        "premise changed: judged against the paper's velocity-angle law (the "
                        "flown one has its bias removed)"
                        + (
                            "; the reel-in speed flown as set (the wind schedule would fly "
                            "every request above its limit at the same speed)"
                            if kind == "reel"
                            else ""
                        ),
                        "failures: " + " | ".join(fails) if fails else "",
                    )
                    if x
                ),
            )
        )
    return out


def loyd_fit(series: dict, params: SystemParams) -> dict:
    """Fit ``eqn:CWTFmodel`` to traction-phase samples of ``series``, as the paper did with
    "a fraction of the data set" (``fig:Exp_PwrCycle_wCWTF``).

    The traction samples are split in time into a first half (fit) and a second half (held
    out). On the fit half: ``Ccal`` by least squares of ``F = Ccal (W^r - r_dot)^2``, ``E_eq``
    by least squares of ``|v_tangential| = E_eq (W^r - r_dot)`` (Loyd's crosswind speed
    ratio), ``C_L`` from both via :func:`kite_gu.core.laws.traction_coefficient`, and the
    simulator's means of ``C_L`` and ``E_eq = C_L/C_D,eq`` over the same samples. On the held
    out half: mean model force over mean measured force, per-sample ``R^2`` and the ratio of
    the standard deviations (the model does not follow the speed changes along a
    figure-eight, so it varies less).
    """
    idx = np.flatnonzero(series["phase"] == runner.PHASE_CODE[ctl.TRACTION])
    half = idx.size // 2
    u_all = series["wind_radial"] - series["r_dot"]
    f_all, v_all = series["force"], series["tangential_speed"]

    fi, ho = idx[:half], idx[half:]
    u, f, v = u_all[fi], f_all[fi], v_all[fi]
    x = u * u
    ccal = float(np.sum(f * x) / np.sum(x * x))
    e_fit = float(np.sum(v * u) / np.sum(u * u))
    rho, area = params.environment.air_density, params.wing.area
    c_l_fit = ccal / laws.traction_coefficient(rho, area, 1.0, e_fit)
    c_l_sim = float(np.mean(series["c_l"][fi]))
    e_sim = float(np.mean(series["e_eq"][fi]))
    big = u > 1.0

    def r2(meas: np.ndarray, model: np.ndarray) -> float:
        return float(1.0 - np.sum((meas - model) ** 2) / np.sum((meas - np.mean(meas)) ** 2))

    f_ho, model_ho = f_all[ho], ccal * u_all[ho] ** 2
    return {
        "fit_samples": int(fi.size),
        "fit_window_s": [float(series["t"][fi[0]]), float(series["t"][fi[-1]])],
        "held_out_samples": int(ho.size),
        "held_out_window_s": [float(series["t"][ho[0]]), float(series["t"][ho[-1]])],
        "ccal_fit_kg_per_m": ccal,
        "r2_fit": r2(f, ccal * x),
        "r2_held_out": r2(f_ho, model_ho),
        "held_out_mean_force_N": float(np.mean(f_ho)),
        "held_out_mean_model_N": float(np.mean(model_ho)),
        "held_out_mean_model_over_measured": float(np.mean(model_ho) / np.mean(f_ho)),
        "held_out_std_model_over_measured": float(np.std(model_ho) / np.std(f_ho)),
        "e_eq_fit": e_fit,
        "speed_ratio_median": float(np.median(v[big] / u[big])) if big.any() else math.nan,
        "c_l_fit": float(c_l_fit),
        "c_l_sim_mean": c_l_sim,
        "e_eq_sim_mean": e_sim,
        "ccal_from_sim_means_kg_per_m": laws.traction_coefficient(rho, area, c_l_sim, e_sim),
        "estimator_c_l": params.estimator.lift_coefficient,
        "estimator_e_eq": params.estimator.efficiency,
    }


def loyd_claims(fit: dict) -> list[dict]:
    """Claims of the traction force model fit (``eqn:CWTFmodel``)."""
    rel_cl = abs(fit["c_l_fit"] - fit["c_l_sim_mean"]) / fit["c_l_sim_mean"]
    rel_e = abs(fit["e_eq_fit"] - fit["e_eq_sim_mean"]) / fit["e_eq_sim_mean"]
    cl_ok = abs(fit["c_l_fit"] - PAPER_C_L) <= PAPER_FIT_TOLERANCE * PAPER_C_L
    e_lo = PAPER_E_EQ[0] * (1.0 - PAPER_FIT_TOLERANCE)
    e_hi = PAPER_E_EQ[1] * (1.0 + PAPER_FIT_TOLERANCE)
    e_ok = e_lo <= fit["e_eq_fit"] <= e_hi
    return [
        claim(
            "loyd.force_model_fit",
            "eqn:CWTFmodel, fig:Exp_PwrCycle_wCWTF",
            "the simplified traction force model corresponds well to the force during the "
            "traction phase",
            "good correspondence in traction (slight underestimate); less variability than "
            "the measurement",
            "Ccal fitted by least squares of F = Ccal (W^r - r_dot)^2 on the first half of the "
            "traction samples; on the held-out second half the mean model force is within "
            f"{HELD_OUT_TOLERANCE:.0%} of the mean measured force",
            fit,
            abs(fit["held_out_mean_model_over_measured"] - 1.0) <= HELD_OUT_TOLERANCE,
            f"Ccal {fit['ccal_fit_kg_per_m']:.2f} kg/m, held-out mean model/measured "
            f"{fit['held_out_mean_model_over_measured']:.3f}, std ratio "
            f"{fit['held_out_std_model_over_measured']:.2f}, R^2 {fit['r2_held_out']:.2f}",
            "per-sample R^2 is low: the model has no term for the force swings along each "
            "figure-eight (the paper: 'does not consider the changing wing speeds')",
        ),
        claim(
            "loyd.c_l",
            "eqn:CWTFmodel",
            "C_L estimated from the force data with the model matches the wing's lift coefficient",
            {"paper_fit": PAPER_C_L},
            f"C_L from Ccal and the fitted E_eq within {FIT_TOLERANCE:.0%} of the simulator's "
            "traction-phase mean C_L",
            {
                "c_l_fit": fit["c_l_fit"],
                "c_l_sim_mean": fit["c_l_sim_mean"],
                "relative_difference": rel_cl,
            },
            rel_cl <= FIT_TOLERANCE,
            f"fit {fit['c_l_fit']:.2f} vs sim {fit['c_l_sim_mean']:.2f} (paper 0.8)",
        ),
        claim(
            "loyd.e_eq",
            "eqn:CWTFmodel",
            "the crosswind speed ratio |v_t| / (W^r - r_dot) is about E_eq (Loyd)",
            {"paper_fit": list(PAPER_E_EQ)},
            f"least-squares E_eq within {FIT_TOLERANCE:.0%} of the simulator's traction-phase "
            "mean C_L/C_D,eq",
            {
                "e_eq_fit": fit["e_eq_fit"],
                "e_eq_sim_mean": fit["e_eq_sim_mean"],
                "relative_difference": rel_e,
            },
            rel_e <= FIT_TOLERANCE,
            f"fit {fit['e_eq_fit']:.2f} vs sim {fit['e_eq_sim_mean']:.2f} (paper 3.2-3.7)",
        ),
        claim(
            "loyd.paper_values",
            "fig:Exp_PwrCycle_wCWTF",
            "the fitted values are C_L = 0.8 and E_eq = 3.7 (velocity-angle flight) or 3.2 "
            "(elevation flight) on the prototype",
            {"c_l": PAPER_C_L, "e_eq": list(PAPER_E_EQ)},
            f"fitted C_L within {PAPER_FIT_TOLERANCE:.0%} of 0.8 and fitted E_eq in "
            f"[{e_lo:.2f}, {e_hi:.2f}] (3.2-3.7 widened by {PAPER_FIT_TOLERANCE:.0%})",
            {"c_l_fit": fit["c_l_fit"], "e_eq_fit": fit["e_eq_fit"]},
            cl_ok and e_ok,
            f"C_L {fit['c_l_fit']:.2f}, E_eq {fit['e_eq_fit']:.2f}",
            "the paper's values come from flight data of the prototype, these from the "
            "simulated wing of the default scenario",
        ),
    ]


def turbulence_rows(results: dict, plan: Plan) -> list[dict]:
    """One row per seed and controller of the turbulence runs."""
    rows = []
    for seed in plan.seeds:
        for c in CONTROLLERS:
            r = results[("turbulence", c, seed)]
            cyc = r["cycles"]
            n_complete = sum(x.complete for x in cyc)
            rows.append(
                {
                    "seed": seed,
                    "controller": c,
                    "ended": r["ended"],
                    "crashed": r["crashed"],
                    "end_phase": r["end_phase"],
                    "t_end": r["t_end"],
                    "complete_cycles": n_complete,
                    "requested_cycles": plan.turbulence_cycles,
                    "slack_samples": r["slack_samples"],
                    "min_force": r["min_force"],
                    "mean_tracking_error": float(
                        np.mean([x.retraction_tracking_error for x in cyc])
                    )
                    if cyc
                    else math.nan,
                    "feedforward": r["feedforward"],
                    "feedforward_refused": r["feedforward_refused"],
                    "cycles": cyc,
                }
            )
    return rows


def turbulence_claims(rows: list[dict], plan: Plan) -> list[dict]:
    """Every cycle completes in turbulence: no crash, lines taut."""
    out = []
    for c in CONTROLLERS:
        sel = [r for r in rows if r["controller"] == c]
        good = [
            r["ended"] == "cycles"
            and r["complete_cycles"] == plan.turbulence_cycles
            and r["slack_samples"] == 0
            for r in sel
        ]
        bad = [
            f"seed {r['seed']}: ended '{r['ended']}' in {r['end_phase']} at {r['t_end']:.1f} s, "
            f"{r['complete_cycles']}/{r['requested_cycles']} cycles, "
            f"{r['slack_samples']} slack samples"
            for r, g in zip(sel, good, strict=True)
            if not g
        ]
        slack = sum(r["slack_samples"] for r in sel)
        crashes = sum(r["crashed"] for r in sel)
        measured = {
            "seeds": len(sel),
            "seeds_all_cycles_complete": int(sum(good)),
            "crashed_runs": int(crashes),
            "slack_samples_total": int(slack),
            "min_force_N": float(min(r["min_force"] for r in sel)) if sel else math.nan,
            "per_seed": [
                {
                    k: r[k]
                    for k in (
                        "seed",
                        "ended",
                        "complete_cycles",
                        "slack_samples",
                        "min_force",
                        "mean_tracking_error",
                    )
                }
                for r in sel
            ],
        }
        out.append(
            claim(
                f"turbulence.{c}",
                "sec:results (robustness beyond the paper's calm-wind simulations)",
                f"automatic power cycles with the {CONTROLLER_LABEL[c]} retraction complete "
                f"in turbulent wind",
                "(the paper's experiments fly in natural wind; its simulations are calm)",
                f"turbulence intensity {TURBULENCE_INTENSITY:g} (relative std per component), "
                f"{len(sel)} seeds x {plan.turbulence_cycles} cycles: every run flies all "
                "cycles, no crash, line force > 0 in every sample",
                measured,
                bool(sel) and all(good),
                f"{sum(good)}/{len(sel)} seeds, {crashes} crashes, {slack} slack samples",
                " | ".join(bad),
            )
        )
    return out


def _refused(fn: Callable[[], Any]) -> tuple[bool, str]:
    try:
        fn()
    except ConfigError as exc:
        return True, str(exc)
    return False, "accepted"


def bad_input_claims() -> list[dict]:
    """Invalid settings refused on construction with a :class:`ConfigError` naming the field."""
    p = SystemParams()
    rp = p.control.retraction
    cases = {
        "bad_input.min_length": (
            "min_length >= max_length",
            "min_length",
            [
                (
                    "replace_path min_length=200 (max 150)",
                    lambda: replace_path(p, "control.supervisor.min_length", 200.0),
                ),
                (
                    "load_params min_length=150 = max_length",
                    lambda: load_params({"control": {"supervisor": {"min_length": 150.0}}}),
                ),
            ],
        ),
        "bad_input.k_sf_sign": (
            "state feedback gains of the wrong sign for k_sf_convention",
            "k_sf",
            [
                (
                    "replace_path k_sf=[1.4, 4.6] with convention 'printed'",
                    lambda: replace_path(p, "control.retraction.k_sf", (1.4, 4.6)),
                ),
                (
                    "load_params convention 'proposition1' with the printed [-1.4, -4.6]",
                    lambda: load_params(
                        {"control": {"retraction": {"k_sf_convention": "proposition1"}}}
                    ),
                ),
            ],
        ),
        "bad_input.gamma_limits": (
            "saturation limits of gamma_r_ref reversed (gamma_min > gamma_max)",
            "gamma_min",
            [
                (
                    "load_params gamma_min/gamma_max swapped",
                    lambda: load_params(
                        {
                            "control": {
                                "retraction": {"gamma_min": rp.gamma_max, "gamma_max": rp.gamma_min}
                            }
                        }
                    ),
                ),
                (
                    "replace_path gamma_min=2.5 > gamma_max",
                    lambda: replace_path(p, "control.retraction.gamma_min", 2.5),
                ),
            ],
        ),
    }
    out = []
    for cid, (what, fieldname, tries) in cases.items():
        measured = []
        for desc, fn in tries:
            refused, msg = _refused(fn)
            measured.append({"input": desc, "refused": refused, "message": msg})
        ok = all(m["refused"] and fieldname in m["message"] for m in measured)
        out.append(
            claim(
                cid,
                "tab:control_params_Ctrl, docs/parameters.md",
                f"an invalid configuration ({what}) is refused before flight",
                "(implementation requirement, not a paper result)",
                f"ConfigError on construction whose message names '{fieldname}'",
                measured,
                ok,
                "; ".join(m["message"] if m["refused"] else "ACCEPTED" for m in measured),
            )
        )
    return out


# --------------------------------------------------------------------------------------------
# The certificate and the LQ gains (eqn:QuadStabCrit, tab:control_params_Ctrl)
# --------------------------------------------------------------------------------------------

#: line lengths [m] at which the LQ gains are computed with the model's own C
LQ_MODEL_LENGTHS = (150.0, 100.0, 50.0)


def _certificate_summary(cert: dict, name: str) -> dict:
    """The details of one certificate of :func:`kite_gu.core.certificate.certify` (``name``
    ``"elevation"`` or ``"velocity_angle"``): outcome, margin, box, bounds, limiting vertices,
    and for the elevation loop the two-axis cross-check."""
    c = cert[name]
    m = cert["measurement"]
    g = m["grid"]
    out: dict[str, Any] = {
        "feasible": c["feasible"],
        "margin": c["margin"],
        "decay_rate_1_s": c["decay_rate"],
        "all_hurwitz": c["all_hurwitz"],
        "max_spectral_abscissa_1_s": max(c["spectral_abscissa"]),
        "n_vertices": c["n_vertices"],
        "n_states": c["n_states"],
        "gains": c["gains"],
        "bounds": c["bounds"],
        "limiting_reason": c["limiting_reason"],
        "limiting": [
            {
                "vertex": i,
                "label": c["vertices"][i]["label"],
                "spectral_abscissa_1_s": c["vertices"][i]["spectral_abscissa"],
                "decay_rate_1_s": c["vertices"][i].get("decay_rate", math.nan),
            }
            for i in c["limiting"]
        ],
        "box": {
            "wind_speeds_m_s": g["wind_speeds"],
            "lengths_m": g["lengths"],
            "speeds": g["speeds"],
            "requested_reel_in_m_s": [g["requested_speed_min"], g["reel_in_speed_max"]]
            if g["speeds"] == "schedule"
            else [g["reel_in_speed_min"], g["reel_in_speed_max"]],
            "reel_in_speeds_m_s": m["reel_in_speeds"],
            "static_positions": m["n_points"],
            "grid_points_without_one": len(m["missing"]),
        },
        "rho": [m["rho"]["min"], m["rho"]["max"]],
        "rho_min_at": m["rho"]["min_at"],
    }
    if name == "elevation":
        out["rho_floor"] = c.get("rho_floor", math.nan)
        for key in ("nonlinear_check", "nonlinear_check_feedforward"):
            if key in c:
                nl = c[key]
                out[key] = {
                    "n_unstable": nl["n_unstable"],
                    "n_points": nl["n_points"],
                    "unstable_wind_speeds_m_s": sorted(
                        {u["wind_speed"] for u in nl["unstable_at"]}
                    ),
                    "max_spectral_abscissa_1_s": nl["max_spectral_abscissa"],
                    "at": nl["at"],
                }
    return out


def certificate_claims(cert: dict, cert_box: dict | None = None) -> list[dict]:
    """``certificate.<controller>``: the LMI certificate (``eqn:QuadStabCrit``) of each flown
    loop over the speeds the schedule flies holds iff it is feasible; ``cert_box`` (the first
    certificate's box, from holding the line) is reported beside."""
    out = []
    for name in CONTROLLERS:
        summ = _certificate_summary(cert, name)
        measured = dict(summ)
        if cert_box is not None:
            old = _certificate_summary(cert_box, name)
            measured["box_from_zero_speed"] = {
                k: old[k] for k in ("feasible", "margin", "rho", "box", "limiting_reason")
            }
        b = summ["box"]
        v_lo, v_hi = b["reel_in_speeds_m_s"]
        box_txt = (
            f"wind at the wing {b['wind_speeds_m_s'][0]:g}-{b['wind_speeds_m_s'][-1]:g} m/s, "
            f"line {b['lengths_m'][0]:g}-{b['lengths_m'][-1]:g} m, the reel-in speeds the "
            f"schedule flies for requested {b['requested_reel_in_m_s'][0]:g}-"
            f"{b['requested_reel_in_m_s'][1]:g} m/s ({v_lo:.2f}-{v_hi:.2f} m/s, "
            f"{b['static_positions']} static positions)"
        )
        lim = "; ".join(
            f"{x['label']} (abscissa {x['spectral_abscissa_1_s']:.4f} 1/s)"
            for x in summ["limiting"]
        )
        if name == "elevation":
            g = summ["gains"]
            gains = (
                f"kappa = {g['kappa']}" if g["kappa"] is not None else f"fixed k = {g['k']}"
            ) + f", kappa_i = {g['kappa_i']:g}"
            label = "eqn:Lin_CL_Sys_Pos, eqn:QuadStabCrit"
            statement = (
                "the elevation controller is robustly stable in the presence of the uncertain, "
                "time-varying parameters Theta = [r, r_dot, C] (a common quadratic Lyapunov "
                "function over the vertices)"
            )
            nl = summ.get("nonlinear_check", {})
            nlf = summ.get("nonlinear_check_feedforward", {})
            uncovered = (
                "Not covered: the heading (azimuth) mode, which the elevation law does not "
                "steer: the nonlinear model's two-axis linearization closed with the flown law "
                f"is unstable at {nl.get('n_unstable')} of {nl.get('n_points')} static "
                f"positions of the box (W = {_fmt(nl.get('unstable_wind_speeds_m_s', []), '{:g}')}"
                " m/s)"
                + (
                    f", at {nlf['n_unstable']} with the feed-forward's force dependence"
                    if nlf
                    else ""
                )
                + "; also the time variation of C_hat (frozen in the normalized loop), the "
                "saturations, the reel-in's transients (the hand-over ramp, the overfly "
                "protection's slow-down), a wind estimate off the wind at the wing (the "
                "schedule picks the speed from the estimate) and turbulence"
            )
        else:
            g = summ["gains"]
            gains = f"K_c = {g['k_c']:g} m/rad, K_theta = {g['k_theta']:g}"
            label = "eqn:Lin_CL_Sys, eqn:QuadStabCrit"
            statement = (
                "the velocity-angle controller is robustly stable for the uncertain, "
                "time-varying parameters Theta = [K, |W_a^p|] (a common quadratic Lyapunov "
                "function over the vertices)"
            )
            uncovered = (
                "Not covered: the loop is the paper's eqn:Lin_CL_Sys (gamma_r taken for gamma "
                "at rest, the saturation of gamma_ref and the offset T left out); the flown "
                "law's reference about the static wing's orientation (which moves with the "
                "azimuth) and its load feed-forward are not in the matrix; nor the "
                "reel-in's transients, a wind estimate off the wind at the wing and turbulence"
            )
        old_txt = ""
        if cert_box is not None:
            ob = measured["box_from_zero_speed"]
            old_txt = (
                f"; over the first certificate's box (reel-in from 0 m/s): "
                f"{'feasible' if ob['feasible'] else 'NOT feasible'}, margin {ob['margin']:.3g}, "
                f"rho {ob['rho'][0]:.3f}-{ob['rho'][1]:.3f}"
            )
        out.append(
            claim(
                f"certificate.{name}",
                label,
                statement,
                "robustly stable (LMI feasible)",
                f"the LMI of eqn:QuadStabCrit with the flown gains ({gains}) is feasible over "
                f"the box measured on the nonlinear model ({box_txt}); "
                "kite_gu.core.certificate.certify",
                measured,
                bool(summ["feasible"]),
                f"{'feasible' if summ['feasible'] else 'NOT feasible'}, margin "
                f"{summ['margin']:.3g}, decay rate {summ['decay_rate_1_s']:.3g} 1/s, rho "
                f"{summ['rho'][0]:.3f}-{summ['rho'][1]:.3f}",
                f"limiting ({summ['limiting_reason']}): {lim}{old_txt}. {uncovered}",
            )
        )
    return out


def lq_table_gains() -> dict:
    """LQ gains with identity weights (:func:`kite_gu.core.robust.lq_design_at`) at the
    paper's operating point :data:`PAPER_LQ_POINT` with the printed input sign, beside the
    table's :data:`PAPER_K_SF`."""
    pt = PAPER_LQ_POINT
    k = rb.lq_design_at(pt["theta_ref"], pt["r"], pt["r_dot"], pt["c_theta"], input_sign=-1.0)
    rel = [abs(float(a) - b) / abs(b) for a, b in zip(k, PAPER_K_SF, strict=True)]
    return {
        "point": dict(pt),
        "input_sign": -1.0,
        "k_lq": [float(x) for x in k],
        "k_table": list(PAPER_K_SF),
        "relative_difference": rel,
    }


def lq_model_points(params: SystemParams) -> list[dict]:
    """The LQ gains at this model's own ``C`` where the default scenario's schedule flies:
    wind :data:`PAPER_WIND_SPEED` at the wing (the scenario's uniform wind), the reel-in speed
    the schedule sets for the requested one (:func:`kite_gu.core.robust.scheduled_reel_in_speed`)
    at each of :data:`LQ_MODEL_LENGTHS`; ``C`` measured as the certificate measures it
    (:func:`kite_gu.core.robust.measure_point`), the printed input sign; beside them the gains
    the scheduled law flies there (``-kappa / C_hat`` in the printed sign)."""
    from kite_gu.core.reel_limit import reel_in_table

    rp, reel = params.control.retraction, params.control.reeling
    table = reel_in_table(params) if reel.reel_in_schedule == "wind" else None
    req = -reel.retraction_speed
    theta_ref = params.control.theta_ref
    rows = []
    for r in LQ_MODEL_LENGTHS:
        v = rb.scheduled_reel_in_speed(params, table, PAPER_WIND_SPEED, r, req)
        pt = rb.measure_point(params, PAPER_WIND_SPEED, r, v)
        k = rb.lq_design_at(theta_ref, r, -v, pt.c_theta, input_sign=-1.0)
        rows.append(
            {
                "wind_speed_m_s": PAPER_WIND_SPEED,
                "r_m": r,
                "reel_in_speed_m_s": v,
                "phi_rel_rad": pt.phi_rel,
                "c_theta": pt.c_theta,
                "c_hat": pt.c_hat,
                "k_lq": [float(x) for x in k],
                "k_flown": [-rp.scheduled_gains[0] / pt.c_hat, -rp.scheduled_gains[1] / pt.c_hat]
                if rp.elevation_gains == "scheduled"
                else list(rp.k_sf),
            }
        )
    return rows


def lq_claims(model_points: Sequence[dict]) -> list[dict]:
    """``lq.table_gains``: LQ with identity weights at the paper's operating point gives the
    table's gains within :data:`LQ_TOLERANCE`; the LQ gains at the model's own ``C``
    (``model_points`` of :func:`lq_model_points`) are reported, not judged."""
    lq = lq_table_gains()
    ok = all(d <= LQ_TOLERANCE for d in lq["relative_difference"])
    pts = list(model_points)
    model_txt = "; ".join(
        f"r = {m['r_m']:g} m, v = {m['reel_in_speed_m_s']:.2f} m/s: C = {m['c_theta']:.4f}, "
        f"LQ [{m['k_lq'][0]:.2f}, {m['k_lq'][1]:.2f}], flown [{m['k_flown'][0]:.2f}, "
        f"{m['k_flown'][1]:.2f}]"
        for m in pts
    )
    pt = lq["point"]
    return [
        claim(
            "lq.table_gains",
            "sec:results, tab:control_params_Ctrl, eqn:UncertainLinSystem",
            "for the state feedback approach an LQ regulator with weighting matrices equal to "
            "the identity matrix was used (k_1 = -1.4, k_2 = -4.6)",
            {"k_sf": list(PAPER_K_SF)},
            f"LQ gains (identity weights) of eqn:UncertainLinSystem at theta_ref = "
            f"{pt['theta_ref']:g} rad, r = {pt['r']:g} m, r_dot = {pt['r_dot']:g} m/s, C = "
            f"{pt['c_theta']:g} (printed sign B = [0, -C]) within {LQ_TOLERANCE:.0%} of the "
            "table's, each gain",
            {**lq, "model_points": pts},
            ok,
            f"LQ [{lq['k_lq'][0]:.3f}, {lq['k_lq'][1]:.3f}] vs the table's [-1.4, -4.6] "
            f"({_fmt([100 * d for d in lq['relative_difference']], '{:.1f}')} %)",
            "the operating point is the paper's; at this model's own C (measured at the static "
            f"position, W = {PAPER_WIND_SPEED:g} m/s at the wing, the reel-in the schedule "
            f"flies; reported, not judged): {model_txt}",
        )
    ]


# --------------------------------------------------------------------------------------------
# gamma^r against gamma, roll angle, the regularization constant
# --------------------------------------------------------------------------------------------


def circular_spread(a: np.ndarray) -> float:
    """Circular standard deviation ``sqrt(-2 ln R)`` [rad] of the finite angles ``a`` (``R``
    the length of their mean unit vector; 0 for equal angles, NaN for none)."""
    a = np.asarray(a, dtype=float)
    a = a[np.isfinite(a)]
    if not a.size:
        return math.nan
    r = float(np.hypot(np.mean(np.cos(a)), np.mean(np.sin(a))))
    return math.sqrt(-2.0 * math.log(r)) if r > 0.0 else math.inf


def gamma_r_stats(series: dict, side: float) -> dict:
    """``gamma^r`` (``eqn:Gamma_reg``) against ``gamma`` (``eqn:Gamma``), both the estimator's.

    Crosswind: traction samples where the true tangential speed exceeds
    :data:`FAST_SPEED_RATIO` times the true wind speed at the wing: median and 95th percentile
    of ``|wrap(gamma_r - gamma)|`` and the share within the geometric bound
    ``asin(W / |v_t|)``. Static: the retraction samples (the wing held at the border) where the
    true tangential speed is below :data:`STATIC_SPEED_RATIO` times the wind at the wing, on the
    retraction's side ``s`` (``side``, or the sign of the mean ``phi - phi_W`` when NaN): the
    share of finite ``gamma_r``, the median and 95th percentile of ``|wrap(gamma_r - s pi/2)|``,
    the median of ``|wrap(gamma_r - beta)|`` (``eqn:beta`` at the true position and wind
    direction) and of ``|wrap(beta - s pi/2)|``, the circular spread (:func:`circular_spread`)
    of ``gamma_r`` and of ``gamma``; the same offset and spreads over all retraction samples.
    """
    ph = series["phase"]
    g, gr = series["gamma"], series["gamma_r"]
    vt, ws = series["tangential_speed"], series["wind_speed"]
    finite = np.isfinite(g) & np.isfinite(gr)
    trac = ph == runner.PHASE_CODE[ctl.TRACTION]
    fast = trac & finite & (vt > FAST_SPEED_RATIO * ws)
    d = np.abs(_wrap(gr - g))
    bound = np.arcsin(np.clip(ws / np.where(vt > 0.0, vt, np.inf), 0.0, 1.0))
    out: dict[str, Any] = {
        "speed_ratio": FAST_SPEED_RATIO,
        "traction_samples": int(np.count_nonzero(trac)),
        "crosswind_samples": int(np.count_nonzero(fast)),
        "crosswind_median_rad": float(np.median(d[fast])) if fast.any() else math.nan,
        "crosswind_p95_rad": float(np.percentile(d[fast], 95)) if fast.any() else math.nan,
        "crosswind_share_within_bound": float(np.mean(d[fast] <= bound[fast]))
        if fast.any()
        else math.nan,
    }
    retr = ph == runner.PHASE_CODE[ctl.RETRACTION]
    rel = _wrap(series["phi"] - series["phi_w"])
    s = side if side == side else (1.0 if retr.any() and np.mean(rel[retr]) >= 0.0 else -1.0)
    static = retr & (vt < STATIC_SPEED_RATIO * ws)
    beta = np.arctan2(np.sin(rel), np.sin(series["theta"]) * np.cos(rel))
    off = np.abs(_wrap(gr - s * 0.5 * math.pi))

    def med(a: np.ndarray, m: np.ndarray, q: float = 50.0) -> float:
        m = m & np.isfinite(a)
        return float(np.percentile(a[m], q)) if m.any() else math.nan

    out.update(
        side=s,
        static_speed_ratio=STATIC_SPEED_RATIO,
        retraction_samples=int(np.count_nonzero(retr)),
        static_samples=int(np.count_nonzero(static)),
        static_gamma_r_finite_share=float(np.mean(np.isfinite(gr[static])))
        if static.any()
        else 0.0,
        static_gamma_finite_share=float(np.mean(np.isfinite(g[static]))) if static.any() else 0.0,
        static_offset_median_rad=med(off, static),
        static_offset_p95_rad=med(off, static, 95.0),
        static_from_beta_median_rad=med(np.abs(_wrap(gr - beta)), static),
        static_beta_offset_median_rad=med(np.abs(_wrap(beta - s * 0.5 * math.pi)), static),
        static_gamma_r_spread_rad=circular_spread(gr[static]),
        static_gamma_spread_rad=circular_spread(g[static]),
        static_tangential_speed_median_m_s=med(vt, static),
        static_phi_rel_median_rad=med(s * rel, static),
        retraction_offset_median_rad=med(off, retr),
        retraction_gamma_r_spread_rad=circular_spread(gr[retr]),
        retraction_gamma_spread_rad=circular_spread(g[retr]),
    )
    return out


def gamma_r_claims(stats: dict[str, dict]) -> list[dict]:
    """``gamma_r.crosswind`` and ``gamma_r.static`` over the runs of ``stats`` (name ->
    :func:`gamma_r_stats`), each judged on every run."""
    runs = list(stats)
    cw_ok = [
        stats[n]["crosswind_samples"] > 0
        and stats[n]["crosswind_median_rad"] <= GAMMA_MEDIAN_LIMIT
        and stats[n]["crosswind_p95_rad"] <= GAMMA_P95_LIMIT
        for n in runs
    ]
    st_ok = [
        stats[n]["static_samples"] > 0
        and stats[n]["static_gamma_r_finite_share"] == 1.0
        and stats[n]["static_offset_median_rad"] <= BORDER_OFFSET_LIMIT
        and stats[n]["static_gamma_spread_rad"] > stats[n]["static_gamma_r_spread_rad"]
        for n in runs
    ]
    keys_cw = (
        "speed_ratio",
        "traction_samples",
        "crosswind_samples",
        "crosswind_median_rad",
        "crosswind_p95_rad",
        "crosswind_share_within_bound",
    )
    keys_st = (
        "side",
        "static_speed_ratio",
        "retraction_samples",
        "static_samples",
        "static_gamma_r_finite_share",
        "static_gamma_finite_share",
        "static_offset_median_rad",
        "static_offset_p95_rad",
        "static_from_beta_median_rad",
        "static_beta_offset_median_rad",
        "static_gamma_r_spread_rad",
        "static_gamma_spread_rad",
        "static_tangential_speed_median_m_s",
        "static_phi_rel_median_rad",
        "retraction_offset_median_rad",
        "retraction_gamma_r_spread_rad",
        "retraction_gamma_spread_rad",
    )

    def txt(n: str, fields: Sequence[tuple[str, str]]) -> str:
        return f"{n}: " + ", ".join(f"{lab} {stats[n][k]:.3f}" for k, lab in fields)

    return [
        claim(
            "gamma_r.crosswind",
            "ssec:Velocity_Angle_Based_Retraction, fig:GAvsGAreg_PwrCycle_SKPdata",
            "during the traction phase when the speed of the wing is significantly larger than "
            "the wind speed we have gamma^r ~ gamma",
            "gamma^r ~ gamma in crosswind flight",
            f"traction samples with tangential speed > {FAST_SPEED_RATIO:g} x the wind speed at "
            f"the wing (there, with c r = W, the regularization turns the angle by at most "
            f"asin(1/{FAST_SPEED_RATIO:g}) = {GAMMA_P95_LIMIT:.3f} rad): median "
            f"|wrap(gamma_r - gamma)| <= {GAMMA_MEDIAN_LIMIT:g} rad and its 95th percentile <= "
            f"{GAMMA_P95_LIMIT:.3f} rad, in the scenario of each controller (the estimator's "
            "angles, true speeds)",
            {n: {k: stats[n][k] for k in keys_cw} for n in runs},
            bool(runs) and all(cw_ok),
            " | ".join(
                txt(n, (("crosswind_median_rad", "median"), ("crosswind_p95_rad", "p95"))) + " rad"
                for n in runs
            ),
            "the paper's figure is flight data of the prototype, these the estimator's angles "
            "in the simulated scenario; the share of samples within the per-sample bound "
            "asin(W/|v_t|) is in the measured data",
        ),
        claim(
            "gamma_r.static",
            "ssec:Velocity_Angle_Based_Retraction, fig:GAvsGAreg_PwrCycle_SKPdata",
            "during the retraction phase, when the wing speed approaches zero, gamma^r still "
            "provides a reasonable value whereas gamma becomes undefined",
            "gamma^r defined (about pi/2 at the border), gamma erratic",
            "over the retraction samples where the wing is static (true tangential speed < "
            f"{STATIC_SPEED_RATIO:g} x the wind at the wing: there the regularization outweighs "
            "the wing's motion ten to one): gamma_r finite in every sample, median "
            f"|wrap(gamma_r - s pi/2)| <= {BORDER_OFFSET_LIMIT:g} rad (the border region of the "
            "robustness analysis, RetractionUncertainty.phi_offset_max; s the side), and the "
            "circular spread of gamma larger than that of gamma_r, in the scenario of each "
            "controller",
            {n: {k: stats[n][k] for k in keys_st} for n in runs},
            bool(runs) and all(st_ok),
            " | ".join(
                txt(
                    n,
                    (
                        ("static_offset_median_rad", "gamma_r - s pi/2 median"),
                        ("static_gamma_r_spread_rad", "spread gamma_r"),
                        ("static_gamma_spread_rad", "spread gamma"),
                    ),
                )
                + " rad"
                for n in runs
            ),
            "gamma = atan2(cos(theta) phi_dot, theta_dot) of the estimated rates stays finite "
            "(atan2), but at rest its direction is the rate noise's: its spread is the measure "
            "of 'undefined'. The static wing sits past the border (phi - phi_W above pi/2 while "
            "reeling in), where the wing's orientation beta (eqn:beta) is itself off pi/2: the "
            "median of |beta - s pi/2| and of |gamma_r - beta| are in the measured data, and the "
            "offset and spreads over all retraction samples (including the approach to the "
            "border)",
        ),
    ]


def roll_stats(series: dict, span: float) -> dict:
    """Roll angle ``psi = asin(delta / d_s)`` (``eqn:APP_psi_definition``, the true steering
    ``delta``, ``span`` = ``d_s`` [m]) over the retraction samples: ``max`` and 99th percentile
    of ``|psi|`` [rad], the share within :data:`PAPER_ROLL_MAX`, the samples."""
    retr = series["phase"] == runner.PHASE_CODE[ctl.RETRACTION]
    psi = np.abs(np.arcsin(np.clip(series["delta"][retr] / span, -1.0, 1.0)))
    if not psi.size:
        return {"samples": 0, "max_rad": math.nan, "p99_rad": math.nan, "share_within": math.nan}
    out = {
        "samples": int(psi.size),
        "max_rad": float(np.max(psi)),
        "p99_rad": float(np.percentile(psi, 99)),
        "share_within": float(np.mean(psi <= PAPER_ROLL_MAX)),
    }
    if "t" in series:
        # where the largest roll is: its time and how long after its retraction started
        idx = np.flatnonzero(retr)
        i = int(idx[int(np.argmax(psi))])
        start = i
        while start > 0 and retr[start - 1]:
            start -= 1
        out["max_at_s"] = float(series["t"][i])
        out["max_after_retraction_start_s"] = float(series["t"][i] - series["t"][start])
    return out


def roll_claims(stats: dict[str, dict]) -> list[dict]:
    """``roll.<controller>``: ``|psi|`` within :data:`PAPER_ROLL_MAX` over every retraction
    sample of the scenario (``stats``: controller -> :func:`roll_stats`)."""
    out = []
    for c, st in stats.items():
        ok = st["samples"] > 0 and st["max_rad"] <= PAPER_ROLL_MAX
        out.append(
            claim(
                f"roll.{c}",
                "ssec:Elevation_Dynamics_Based_Retraction, as:SmallInput, eqn:APP_psi_definition",
                "the control input psi is small: during our test flights the roll angle was "
                f"within +-18 deg ({CONTROLLER_LABEL[c]} retraction)",
                "|psi| <= 18 deg",
                "psi = asin(delta / d_s) of the true steering delta: max |psi| over every "
                f"retraction sample of the scenario <= {math.degrees(PAPER_ROLL_MAX):g} deg "
                f"({PAPER_ROLL_MAX:.4f} rad); 99th percentile reported",
                {**st, "limit_rad": PAPER_ROLL_MAX},
                ok,
                f"max {math.degrees(st['max_rad']):.1f} deg"
                + (
                    f" (at {st['max_at_s']:.1f} s, {st['max_after_retraction_start_s']:.1f} s "
                    "into its retraction)"
                    if "max_at_s" in st
                    else ""
                )
                + f", 99th percentile {math.degrees(st['p99_rad']):.1f} deg ({st['samples']} "
                "samples)",
                "the paper's bound is from its test flights, these from the simulated scenario",
            )
        )
    return out


def c_scale_rows(results: dict, plan: Plan) -> list[dict]:
    """One row per factor of the ``c`` sweep (velocity-angle controller, default scenario)."""
    rows = []
    for k in plan.c_scales:
        r = results[("c_scale", k)]
        c1 = r["cycles"][0] if r["cycles"] else None
        rows.append(
            {
                "c_scale": k,
                "ended": r["ended"],
                "end_phase": r["end_phase"],
                "complete": r["ended"] == "cycles" and c1 is not None and c1.complete,
                "error": c1.retraction_tracking_error if c1 else math.nan,
                "net_energy": c1.net_energy if c1 else math.nan,
            }
        )
    return rows


def c_scale_claims(rows: Sequence[dict]) -> list[dict]:
    """``regularization.c_insensitive``: every cycle of the sweep completes, every mean
    tracking error is below :data:`TRACKING_LIMIT` and they lie within :data:`C_SCALE_BAND`."""
    errs = [r["error"] for r in rows]
    finite = [e for e in errs if e == e]
    spread = (max(finite) - min(finite)) if finite else math.nan
    complete = bool(rows) and all(r["complete"] for r in rows)
    ok = complete and all(e < TRACKING_LIMIT for e in errs) and spread <= C_SCALE_BAND
    bad = [f"c x {r['c_scale']:g}: ended '{r['ended']}' in {r['end_phase']}" for r in rows]
    return [
        claim(
            "regularization.c_insensitive",
            "ssec:Velocity_Angle_Based_Retraction, eqn:Gamma_reg",
            "in simulations and experiments the system behavior resulted to be not sensitive to "
            "the regularization constant c",
            "not sensitive to c",
            "c = c_scale x W_est / r with c_scale in "
            f"{{{_fmt([r['c_scale'] for r in rows], '{:g}')}}}, the velocity-angle controller "
            "as flown, the default scenario, one cycle each: "
            f"every cycle completes, every mean retraction tracking error < {TRACKING_LIMIT:g} "
            f"rad, and the errors within a band of {C_SCALE_BAND:g} rad (max - min)",
            {"rows": list(rows), "spread_rad": spread, "band_rad": C_SCALE_BAND},
            ok,
            f"errors {_fmt(errs)} rad, spread {spread:.3f} rad",
            ""
            if complete
            else " | ".join(b for b, r in zip(bad, rows, strict=True) if not r["complete"]),
        )
    ]


# --------------------------------------------------------------------------------------------
# The paper's experiments (fig:Exp_PwrCycle_GAreg, fig:Exp_PwrCycle_ElCtrl) as scenarios
# --------------------------------------------------------------------------------------------


def experiment_claims(
    n: int, r: dict, fit: dict, requested_cycles: int, default_pitch: dict | None = None
) -> list[dict]:
    """Claims of experiment ``n`` (:data:`EXPERIMENTS`) from its run ``r`` (:func:`fly` with
    the series) and its force-model fit ``fit`` (:func:`loyd_fit`); for experiment 2 with
    ``default_pitch`` (the same scenario with the default wing's pitch: ``r`` and ``fit``)
    also ``experiment2.pitch_effect``."""
    fname, label, controller, paper_e = EXPERIMENTS[n]
    cyc: list[CycleMetrics] = r["cycles"]
    complete = [x for x in cyc if x.complete]
    all_done = r["ended"] == "cycles" and len(complete) == requested_cycles == len(cyc)
    pre = f"experiment{n}"
    where = (
        f"config/scenarios/{fname} (W0 {r.get('wind_speed', math.nan):g} m/s at 5 m, shear "
        "0.14, turbulence 0.1)"
    )
    out = [
        claim(
            f"{pre}.cycles_complete",
            label,
            f"autonomous power cycles with the {CONTROLLER_LABEL[controller]} retraction in "
            "the experiment's conditions",
            "power cycles flown",
            f"{where}: the run ends because all {requested_cycles} cycles were flown, every "
            "cycle has a retraction phase",
            {
                "ended": r["ended"],
                "end_phase": r["end_phase"],
                "complete_cycles": len(complete),
                "requested_cycles": requested_cycles,
                "t_end_s": r["t_end"],
                "slack_samples": r["slack_samples"],
            },
            all_done,
            f"{len(complete)}/{requested_cycles} complete, ended '{r['ended']}'",
        )
    ]
    factors = [1.0 / x.force_ratio if x.force_ratio > 0 else math.nan for x in cyc]
    within = [FORCE_DROP_MIN <= f <= FORCE_DROP_MAX for f in factors]
    ok = bool(cyc) and all(f >= FORCE_DROP_MIN for f in factors)
    out.append(
        claim(
            f"{pre}.force_drop",
            label,
            "during the retraction phase the force drops by a factor of two to three",
            "factor 2-3",
            f"mean traction force / mean retraction force (1 / force_ratio) >= "
            f"{FORCE_DROP_MIN:g} in every cycle; whether it lies within "
            f"{FORCE_DROP_MIN:g}-{FORCE_DROP_MAX:g} is reported",
            {
                "factor": factors,
                "within_two_to_three": within,
                "traction_mean_force_N": [x.traction_mean_force for x in cyc],
                "retraction_mean_force_N": [x.retraction_mean_force for x in cyc],
                "reel_in_speed_flown_m_s": [x.reel_in_speed_mean for x in cyc],
            },
            ok,
            f"factor per cycle {_fmt(factors, '{:.2f}')} (within 2-3: {sum(within)}/{len(within)})",
            "the paper states it for the elevation experiment (fig:Exp_Fmain_PwrCycle_ElCtrl); "
            "for the velocity-angle one it says 'a significant drop'",
        )
    )
    net = [x.net_energy for x in cyc]
    out.append(
        claim(
            f"{pre}.net_energy_positive",
            label,
            "a positive net energy output of the system",
            "net energy > 0",
            "net mechanical energy at the drum > 0 in every cycle (and all cycles complete)",
            {
                "net_energy_J": net,
                "traction_energy_J": [x.traction_energy for x in cyc],
                "retraction_cost_J": [x.retraction_cost for x in cyc],
                "retraction_cost_share": [x.retraction_cost_share for x in cyc],
            },
            bool(net) and all(e > 0.0 for e in net) and all_done,
            f"net {_fmt([e * 1e-3 for e in net], '{:.1f}')} kJ",
        )
    )
    cl_ok = abs(fit["c_l_fit"] - PAPER_C_L) <= PAPER_FIT_TOLERANCE * PAPER_C_L
    e_ok = abs(fit["e_eq_fit"] - paper_e) <= PAPER_FIT_TOLERANCE * paper_e
    out.append(
        claim(
            f"{pre}.force_model_values",
            "fig:Exp_PwrCycle_wCWTF",
            f"the lift coefficient and equivalent efficiency estimated using a fraction of the "
            f"data set are C_L = 0.8 and E_eq = {paper_e:g}",
            {"c_l": PAPER_C_L, "e_eq": paper_e},
            f"loyd_fit on the experiment's traction data: C_L within {PAPER_FIT_TOLERANCE:.0%} "
            f"of 0.8 and E_eq within {PAPER_FIT_TOLERANCE:.0%} of {paper_e:g}",
            {
                "c_l_fit": fit["c_l_fit"],
                "e_eq_fit": fit["e_eq_fit"],
                "c_l_sim_mean": fit["c_l_sim_mean"],
                "e_eq_sim_mean": fit["e_eq_sim_mean"],
                "base_pitch_rad": r["base_pitch"],
                "held_out_mean_model_over_measured": fit["held_out_mean_model_over_measured"],
            },
            cl_ok and e_ok,
            f"C_L {fit['c_l_fit']:.2f}, E_eq {fit['e_eq_fit']:.2f} (base pitch "
            f"{math.degrees(r['base_pitch']):.1f} deg)",
            "fitted with the true wind at the wing along the line (the paper: the anemometer's "
            "5 m wind, which under-reads a sheared wind)"
            + (
                "; the experiment's pitch was chosen so that this fit gives the paper's E_eq "
                "(config/scenarios/experiment2.yaml): E_eq here is the calibration, C_L the check"
                if n == 2
                else "; the default wing, calibrated on the default scenario's traction data"
            ),
        )
    )
    if n == 2 and default_pitch is not None:
        rd, fd = default_pitch["run"], default_pitch["fit"]
        f_hi = float(np.mean([x.traction_mean_force for x in cyc])) if cyc else math.nan
        f_lo = (
            float(np.mean([x.traction_mean_force for x in rd["cycles"]]))
            if rd["cycles"]
            else math.nan
        )
        o_hi = float(np.mean(r["border_excursion"])) if r["border_excursion"] else math.nan
        o_lo = float(np.mean(rd["border_excursion"])) if rd["border_excursion"] else math.nan
        ok = f_hi < f_lo and o_hi < o_lo and fit["e_eq_fit"] < fd["e_eq_fit"]
        out.append(
            claim(
                "experiment2.pitch_effect",
                "sec:results (fig:Exp_PHTHTraj_PwrCycle_ElCtrl)",
                "to decrease the traction force on the lines and the phi position overshoot "
                "behind the GU against the wind, the pitch angle of the wing was slightly "
                "increased, resulting in a lower efficiency of the wing",
                "lower traction force, overshoot and E_eq",
                "experiment 2 with its pitch against the same scenario with the default "
                "wing's pitch: the mean traction force (mean over the cycles), the overshoot "
                "past the border (max side (phi - phi_W) over each retraction, mean over the "
                "cycles) and the fitted E_eq are all lower",
                {
                    "base_pitch_rad": [r["base_pitch"], rd["base_pitch"]],
                    "traction_mean_force_N": [f_hi, f_lo],
                    "overshoot_rad": [o_hi, o_lo],
                    "e_eq_fit": [fit["e_eq_fit"], fd["e_eq_fit"]],
                    "c_l_fit": [fit["c_l_fit"], fd["c_l_fit"]],
                    "default_pitch_ended": rd["ended"],
                },
                ok,
                f"pitch {math.degrees(r['base_pitch']):.1f} vs {math.degrees(rd['base_pitch']):.1f}"
                f" deg: traction force {f_hi:.0f} vs {f_lo:.0f} N, overshoot {o_hi:.3f} vs "
                f"{o_lo:.3f} rad, E_eq {fit['e_eq_fit']:.2f} vs {fd['e_eq_fit']:.2f}",
                "the same wind, direction, shear, turbulence and seed; the reel-in schedule "
                "follows the wing (its table is solved for each pitch)",
            )
        )
    return out


# --------------------------------------------------------------------------------------------
# Output files
# --------------------------------------------------------------------------------------------


def _cell(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return "nan" if v != v else repr(v)
    return str(v)


def write_csv(path: Path, rows: list[dict], columns: Sequence[str]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for row in rows:
            w.writerow([_cell(row[c]) for c in columns])


def write_series_csv(path: Path, series: dict) -> None:
    """Time series, one row per control period, columns of :data:`runner.SERIES` plus the
    phase name."""
    names = [s[0] for s in runner.SERIES]
    data = np.column_stack([series[n] for n in names])
    phases = np.asarray(ctl.PHASES, dtype=object)[series["phase"].astype(int)]
    with path.open("w") as fh:
        fh.write(",".join(names + ["phase_name"]) + "\n")
        for row, ph in zip(data, phases, strict=True):
            fh.write(",".join(f"{v:.10g}" for v in row) + f",{ph}\n")


def _json_safe(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _shade_phases(ax, t: np.ndarray, phase: np.ndarray) -> None:
    colors = {
        runner.PHASE_CODE[ctl.TRANSITION]: "#fde9c4",
        runner.PHASE_CODE[ctl.RETRACTION]: "#d6e8f7",
    }
    change = np.flatnonzero(np.diff(phase)) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [len(phase)]))
    for a, b in zip(starts, ends, strict=True):
        col = colors.get(int(phase[a]))
        if col:
            ax.axvspan(t[a], t[min(b, len(t) - 1)], color=col, lw=0)


def plot_phi_theta(path: Path, series: dict, cyc: CycleMetrics, controller: str) -> None:
    """``fig:PHTH_PwrCycle``: phi (dashed) and theta (solid) over one power cycle."""
    plt = _pyplot()
    t = series["t"]
    m = (t >= cyc.start) & (t <= cyc.end)
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    _shade_phases(ax, t[m], series["phase"][m])
    ax.plot(t[m], series["theta"][m], "k-", lw=1.2, label=r"$\theta$")
    ax.plot(t[m], series["phi"][m] - series["phi_w"][m], "k--", lw=1.0, label=r"$\phi-\phi_W$")
    ax.axhline(
        series["theta_ref"][0], color="tab:red", lw=0.8, ls=":", label=r"$\theta_\mathrm{ref}$"
    )
    ax.axhline(0.5 * math.pi, color="tab:blue", lw=0.8, ls=":", label=r"$\pi/2$")
    for tp in (PAPER_SWITCH_TO_RETRACTION, PAPER_SWITCH_TO_TRACTION):
        ax.axvline(tp, color="0.5", lw=0.8, ls="-.")
    ax.set_xlabel("time [s]  (shaded: transition, retraction; dash-dot: paper's 73 s, 138 s)")
    ax.set_ylabel("angle [rad]")
    ax.set_title(f"One power cycle, {controller} retraction, W0 = 5 m/s, reel-in 2.5 m/s")
    ax.legend(loc="lower left", fontsize=8, ncol=4)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_sweep(path: Path, rows: list[dict], kind: str, vmax: dict) -> None:
    """``fig:TrackErr_PwrCycles``: solid the paper's velocity-angle law, dashed state feedback,
    dotted the velocity-angle controller as flown."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    styles = {
        PAPER_LAW: ("k-o", "regularized velocity angle (the paper's law)"),
        "elevation": ("k--s", "state feedback (elevation)"),
        "velocity_angle": (":^", "regularized velocity angle as flown"),
    }
    for c in VARIANTS:
        sel = [r for r in rows if r["controller"] == c]
        if not sel:
            continue
        x = np.array([r["x"] for r in sel])
        y = np.array([r["error"] if r["complete"] else math.nan for r in sel])
        st, lab = styles[c]
        kw = {"color": "0.45"} if c == "velocity_angle" else {}
        ax.plot(x, y, st, ms=4, mfc="white", label=lab, **kw)
        bad = [r["x"] for r in sel if not r["complete"]]
        if bad:
            ax.plot(
                bad,
                np.zeros(len(bad)),
                "rx",
                ms=8,
                clip_on=False,
                label=f"{c}: crashed / incomplete",
            )
    if kind == "reel":
        ax.axvline(
            vmax[PAPER_WIND_SPEED],
            color="tab:red",
            lw=0.8,
            ls=":",
            label="max reel-in speed (static border position)",
        )
        ax.set_xlabel("reel-in speed, flown as set [m/s]  (W0 = 5 m/s)")
    else:
        infeasible = [w for w in sorted(vmax) if vmax[w] < PAPER_REEL_IN_SPEED]
        for w in infeasible:
            if w in {r["x"] for r in rows}:
                ax.axvspan(w - 0.5, w + 0.5, color="#f7d6d6", lw=0)
        ax.set_xlabel("wind speed W0 [m/s]  (reel-in 2.5 m/s requested; red: beyond max)")
    ax.set_ylabel(r"mean $|\theta_\mathrm{ref}-\theta|$ [rad]")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_loyd(
    path: Path,
    t: np.ndarray,
    force: np.ndarray,
    model: np.ndarray,
    fit: dict,
    fitted: np.ndarray,
    title: str = "Traction force vs simplified model, one power cycle (elevation retraction)",
) -> None:
    """``fig:Exp_PwrCycle_wCWTF``: measured line force (solid) and model (dot-dashed); the
    samples the model was fitted on (``fitted``, boolean per sample) are shaded."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    edges = np.flatnonzero(np.diff(np.concatenate(([0], fitted.astype(int), [0]))))
    for k, (a, b) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        ax.axvspan(t[a], t[b - 1], color="0.9", lw=0, label="fit samples" if k == 0 else None)
    ax.plot(t, force, "k-", lw=0.8, label="line force (simulated)")
    ax.plot(
        t,
        model,
        "-.",
        color="tab:red",
        lw=1.0,
        label=f"eqn:CWTFmodel, Ccal={fit['ccal_fit_kg_per_m']:.2f} kg/m "
        f"(C_L={fit['c_l_fit']:.2f}, E_eq={fit['e_eq_fit']:.2f})",
    )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


CYCLE_COLUMNS = (
    "cycle",
    "complete",
    "traction_duration",
    "transition_duration",
    "retraction_duration",
    "traction_energy",
    "retraction_energy",
    "net_energy",
    "traction_mean_force",
    "retraction_mean_force",
    "retraction_tracking_error",
    "min_elevation",
    "max_azimuth_from_wind",
)


def write_force_model(
    out: Path,
    stem: str,
    s: dict,
    cycles: Sequence[CycleMetrics],
    fit: dict,
    title: str | None = None,
) -> list[str]:
    """``stem.csv`` and ``stem.png``: the line force and ``eqn:CWTFmodel`` with the fitted
    ``Ccal`` over the first cycle of the series ``s`` (all of it without a cycle)."""
    c1 = cycles[0] if cycles else None
    m = (s["t"] >= c1.start) & (s["t"] <= c1.end) if c1 else np.ones(s["t"].size, bool)
    model = fit["ccal_fit_kg_per_m"] * (s["wind_radial"] - s["r_dot"]) ** 2
    rows = [
        {
            "t": float(s["t"][i]),
            "phase": ctl.PHASES[int(s["phase"][i])],
            "force": float(s["force"][i]),
            "force_model": float(model[i]),
            "wind_radial": float(s["wind_radial"][i]),
            "r_dot": float(s["r_dot"][i]),
            "tangential_speed": float(s["tangential_speed"][i]),
            "c_l": float(s["c_l"][i]),
            "e_eq": float(s["e_eq"][i]),
        }
        for i in np.flatnonzero(m)
    ]
    write_csv(out / f"{stem}.csv", rows, tuple(rows[0]) if rows else ("t",))
    w0, w1 = fit["fit_window_s"]
    fitted = (s["phase"] == runner.PHASE_CODE[ctl.TRACTION]) & (s["t"] >= w0) & (s["t"] <= w1)
    kw = {"title": title} if title else {}
    plot_loyd(out / f"{stem}.png", s["t"][m], s["force"][m], model[m], fit, fitted[m], **kw)
    return [f"{stem}.csv", f"{stem}.png"]


def write_outputs(out: Path, results: dict, plan: Plan) -> tuple[list[dict], list[str]]:
    """Compute every claim and write CSV/PNG files; returns the claims and the file names."""
    files: list[str] = []
    claims: list[dict] = []
    vmax = {k[1]: r["value"] for k, r in results.items() if k[0] == "vmax"}

    # 1. scenario
    claims += scenario_claims(results, plan)
    for c in CONTROLLERS:
        r = results[("scenario", c)]
        name = f"scenario_{c}.csv"
        write_series_csv(out / name, r["series"])
        files.append(name)
        rows = [dict(x.as_dict(), controller=c) for x in r["cycles"]]
        name = f"scenario_{c}_cycles.csv"
        write_csv(
            out / name,
            rows,
            (
                "controller",
                *CYCLE_COLUMNS,
                "retraction_start_time",
                "traction_end_time",
                "start",
                "end",
            ),
        )
        files.append(name)
        if r["cycles"]:
            name = f"phi_theta_{c}.png"
            plot_phi_theta(out / name, r["series"], r["cycles"][0], c)
            files.append(name)

    # 2. tracking-error sweeps
    cols = (
        "x",
        "controller",
        "error",
        "ended",
        "crashed",
        "complete",
        "feedforward",
        "wind_speed",
        "reel_in_speed",
        "reel_in_speed_set",
        "reel_in_speed_flown",
        "max_reel_in_speed",
        "notes",
    )
    for kind, xs, stem in (
        ("reel", plan.reel_speeds, "tracking_vs_reel_speed"),
        ("wind", plan.wind_speeds, "tracking_vs_wind_speed"),
    ):
        rows = sweep_rows(results, kind, xs, vmax)
        write_csv(out / f"{stem}.csv", rows, cols)
        plot_sweep(out / f"{stem}.png", rows, kind, vmax)
        files += [f"{stem}.csv", f"{stem}.png"]
        claims += sweep_claims(rows, kind)

    # 3. traction force model
    r = results[("scenario", "elevation")]
    params = build_params(_run_overrides("elevation", plan.scenario_cycles))
    fit = loyd_fit(r["series"], params)
    claims += loyd_claims(fit)
    files += write_force_model(out, "loyd_force_model", r["series"], r["cycles"], fit)

    # 4. turbulence
    trows = turbulence_rows(results, plan)
    tcols = (
        "seed",
        "controller",
        "ended",
        "crashed",
        "end_phase",
        "t_end",
        "complete_cycles",
        "requested_cycles",
        "slack_samples",
        "min_force",
        "mean_tracking_error",
        "feedforward",
    )
    write_csv(out / "turbulence.csv", trows, tcols)
    files.append("turbulence.csv")
    for seed in plan.seeds:
        rows = [
            dict(
                x.as_dict(),
                controller=row["controller"],
                seed=seed,
                ended=row["ended"],
                slack_samples=row["slack_samples"],
                min_force=row["min_force"],
            )
            for row in trows
            if row["seed"] == seed
            for x in row["cycles"]
        ]
        name = f"turbulence_seed_{seed:02d}.csv"
        write_csv(
            out / name,
            rows,
            ("seed", "controller", "ended", "slack_samples", "min_force", *CYCLE_COLUMNS),
        )
        files.append(name)
    claims += turbulence_claims(trows, plan)

    # 5. invalid settings
    claims += bad_input_claims()

    # 6. the certificate of the flown loops, the LQ gains
    cres = results[("certificate",)]
    claims += certificate_claims(cres["certificate"], cres["certificate_box"])
    claims += lq_claims(cres["lq_model"])
    (out / "certificate.json").write_text(
        json.dumps(
            _json_safe({"schedule": cres["certificate"], "box": cres["certificate_box"]}),
            indent=1,
        )
        + "\n"
    )
    files.append("certificate.json")

    # 7. gamma_r against gamma, roll, the regularization constant
    gstats = {
        c: gamma_r_stats(results[("scenario", c)]["series"], results[("scenario", c)]["side"])
        for c in CONTROLLERS
    }
    claims += gamma_r_claims(gstats)
    rstats = {
        c: roll_stats(results[("scenario", c)]["series"], results[("scenario", c)]["wing_span"])
        for c in CONTROLLERS
    }
    claims += roll_claims(rstats)
    crows = c_scale_rows(results, plan)
    write_csv(out / "c_scale.csv", crows, tuple(crows[0]) if crows else ("c_scale",))
    files.append("c_scale.csv")
    claims += c_scale_claims(crows)

    # 8. the paper's experiments as scenarios
    for n, (fname, _, _, _) in EXPERIMENTS.items():
        r = results[("experiment", n)]
        base = experiment_file(n)
        params = build_params(scenario.overrides(cycles=plan.experiment_cycles), base)
        fit = loyd_fit(r["series"], params)
        default_pitch = None
        rp = results.get(("experiment_pitch", n))
        if rp is not None:
            pp = build_params(
                scenario.overrides(cycles=plan.experiment_cycles)
                + (("wing.base_pitch", SystemParams().wing.base_pitch),),
                base,
            )
            default_pitch = {"run": rp, "fit": loyd_fit(rp["series"], pp)}
        claims += experiment_claims(n, r, fit, plan.experiment_cycles, default_pitch)
        name = f"experiment{n}_cycles.csv"
        rows = [dict(x.as_dict(), experiment=n) for x in r["cycles"]]
        write_csv(out / name, rows, ("experiment", *CYCLE_COLUMNS, "force_ratio"))
        files.append(name)
        files += write_force_model(
            out,
            f"experiment{n}_force_model",
            r["series"],
            r["cycles"],
            fit,
            f"Experiment {n} ({fname}): line force vs eqn:CWTFmodel, cycle 1",
        )
    return claims, files


# --------------------------------------------------------------------------------------------
# Through the node graph (scripts/full_cycle.sh), analysed from the bag
# --------------------------------------------------------------------------------------------

GRAPH_CYCLES = 1
GRAPH_FIGURES = ("path.png", "angles.png", "gamma.png", "force_model.png")
_MONITOR = re.compile(r"\[monitor\] t =\s*([0-9.]+) s.*?([0-9.]+)x real time")


def find_full_cycle() -> Path | None:
    """``scripts/full_cycle.sh`` of the source tree this module comes from, if any."""
    for parent in Path(__file__).resolve().parents:
        cand = parent / "scripts" / "full_cycle.sh"
        if cand.is_file():
            return cand
    return None


def run_graph(out: Path, controller: str, script: Path, expected_s: float, bar) -> dict:
    """Fly :data:`GRAPH_CYCLES` cycle(s) with ``controller`` through the node graph
    (``script`` = ``scripts/full_cycle.sh``) into ``out/graph_<controller>/`` (replaced if it
    exists), then analyse the bag (:mod:`kite_gu.analysis`) into its ``analysis/``.

    ``bar`` (:class:`~kite_gu.analysis.progress.Progress` in sim seconds) follows the monitor's
    sim time; ``expected_s`` is the sim time the run is expected to take. Returns
    ``exit_code``, ``wall_s``, ``dir``, ``log``, and after a successful analysis ``cycles``,
    ``series`` (for :func:`scenario_claims`), ``metrics`` (``full_cycle``'s metrics.json),
    ``report``, ``analysis_dir``, ``figures``, ``unavailable``; else ``error``.
    """
    from kite_gu.analysis import report as areport
    from kite_gu.analysis.series import load_run

    d = out / f"graph_{controller}"
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    log_path = d / "full_cycle.log"
    cmd = ["bash", str(script), "--cycles", str(GRAPH_CYCLES), "--out", str(d)]
    cmd += ["--retraction", controller.replace("_", "-")]
    start_cost = bar.done_cost
    t0 = time.perf_counter()
    with (
        log_path.open("w") as log,
        subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1
        ) as proc,
    ):
        assert proc.stdout is not None
        for line in proc.stdout:
            log.write(line)
            m = _MONITOR.search(line)
            if m:
                sim_t = min(float(m.group(1)), expected_s)
                bar.set(start_cost + sim_t, f"{controller}: t = {float(m.group(1)):.0f} s sim")
        code = proc.wait()
    bar.set(start_cost + expected_s, f"{controller}: full_cycle.sh exit {code}")
    res: dict = {
        "exit_code": code,
        "wall_s": time.perf_counter() - t0,
        "dir": str(d.relative_to(out)),
        "log": str(log_path.relative_to(out)),
        "cycles": [],
    }
    bag = d / "bag"
    if not bag.exists():
        res["error"] = f"full_cycle.sh exit {code} left no bag (see {res['log']})"
        return res
    try:
        run = load_run(bag)
    except Exception as exc:  # noqa: BLE001 - reported in the report, not fatal
        res["error"] = f"the bag cannot be analysed: {exc}"
        return res
    adir = d / "analysis"
    areport.analyse_to(adir, run)
    mfile = d / "metrics.json"
    res.update(graph_result(run))
    res.update(
        metrics=json.loads(mfile.read_text()) if mfile.is_file() else {},
        report=str((adir / "report.md").relative_to(out)),
        analysis_dir=str(adir.relative_to(out)),
        figures=[f for f in GRAPH_FIGURES if (adir / f).is_file()],
        unavailable=run.unavailable,
    )
    return res


def graph_result(run) -> dict:
    """What :func:`scenario_claims` needs of a run (``cycles``, ``series``, ``ended``,
    ``t_end``, ``side``), from a bag's :class:`~kite_gu.analysis.series.Run`, and ``run``.

    The graph records on after ``done`` until its nodes are stopped: the series is cut after
    its first ``done`` sample, where the in-process loop stops, and the cycles are computed
    again on it (:func:`~kite_gu.core.metrics.cycle_metrics`), so both are measured alike.
    """
    s = run.series
    done = np.flatnonzero(s["phase"] == ctl.DONE)
    k = int(done[0]) + 1 if done.size else s["t"].size
    s = {name: v[:k] for name, v in s.items()}
    cycles = cycle_metrics(
        *(s[n] for n in ("t", "phase", "theta", "phi", "r", "force", "power", "theta_ref")),
        s["phi_w"],
        reel_in_speed=s.get("reel_in_speed"),
        reel_speed=s.get("reel_speed"),
    )
    return {
        "cycles": cycles,
        # what scenario_claims reads (phases as codes, as the in-process series has them)
        "series": {
            "t": s["t"],
            "phase": s["phase_code"],
            "phi": s["phi"],
            "phi_w": s["phi_w"],
            "force": s["force"],
            "r_dot": s["r_dot"],
        },
        "ended": "cycles" if done.size else "incomplete",
        "t_end": float(s["t"][-1]) if s["t"].size else 0.0,
        "side": {"left": 1.0, "right": -1.0}.get(run.params.control.retraction.side, math.nan),
        "run": run,
    }


def graph_claims(graph: dict, vmax: dict | None = None) -> list[dict]:
    """The scenario's claims (:func:`scenario_claims`) computed from the graph runs, with ids
    ``graph.*`` instead of ``scenario.*``; ``vmax`` (the in-process ``("vmax", W)`` results)
    names the wing's maximum reel-in speed in the timing claim's reason. The paper's
    velocity-angle law is not flown through the graph: the comparison is between the
    controllers as flown."""
    results = {("scenario", c): g for c, g in graph.items()}
    results.update(vmax or {})
    plan = Plan(GRAPH_CYCLES, (), (), (), GRAPH_CYCLES)
    out = []
    for c in scenario_claims(results, plan):
        c = dict(c)
        c["id"] = "graph." + c["id"].split(".", 1)[1]
        c["statement"] += " [through the node graph]"
        out.append(c)
    return out


def fly_graph(out: Path, script: Path, results: dict, log: Callable[[str], None]) -> dict:
    """Both controllers through the node graph, one after the other (each run is five
    processes; running them beside each other or beside the sweeps would only slow the
    lockstep down), and their comparison (``out/graph_compare/compare.md``)."""
    from kite_gu.analysis import report as areport
    from kite_gu.analysis.progress import Progress

    expected = {}
    for c in CONTROLLERS:
        cyc = results[("scenario", c)]["cycles"]
        expected[c] = cyc[0].end + 5.0 if cyc else 200.0
    log(f"node graph: {GRAPH_CYCLES} cycle per controller with {script}")
    bar = Progress(sum(expected.values()), len(CONTROLLERS), prefix="[reproduce] graph ")
    graph = {}
    for c in CONTROLLERS:
        graph[c] = run_graph(out, c, script, expected[c], bar)
        bar.done += 1
        if "error" in graph[c]:
            log(f"graph run {c}: {graph[c]['error']}")
    bar.close()
    ok = [g for g in graph.values() if "run" in g]
    if len(ok) == 2:
        base = out / "graph_compare"
        base.mkdir(exist_ok=True)
        dirs = [os.path.relpath(out / g["analysis_dir"], base) for g in ok]
        areport.write_compare(base, [g["run"] for g in ok], dirs)
    return graph


def format_claims(claims: list[dict]) -> str:
    """Fixed-width table: id, holds, short measured summary."""
    w = max(len(c["id"]) for c in claims)
    lines = [f"{'claim'.ljust(w)}  holds  measured", f"{'-' * w}  -----  --------"]
    for c in claims:
        summ = c["summary"]
        if len(summ) > 110:
            summ = summ[:107] + "..."
        lines.append(f"{c['id'].ljust(w)}  {'yes' if c['holds'] else 'NO ':5s}  {summ}")
    n = sum(c["holds"] for c in claims)
    lines.append(f"{n}/{len(claims)} claims hold")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="reproduce",
        description="Reproduce the simulation results of Zgraggen, Fagiano, Morari (sec:results) "
        "with the in-process closed loop (and with --graph through the node graph); writes "
        "report.md, claims.json, CSV and PNG files.",
    )
    ap.add_argument("--out", required=True, type=Path, help="output directory (created)")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="1 cycle per run, 3 sweep points each, 3 turbulence seeds",
    )
    ap.add_argument(
        "--jobs",
        type=int,
        default=os.cpu_count() or 1,
        help="worker processes (default: os.cpu_count())",
    )
    ap.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on the Dask cluster at ADDRESS (tcp://host:port of a `dask scheduler` whose "
        "workers have this environment); default: a local cluster of --jobs processes (none "
        "with --jobs 1)",
    )
    ap.add_argument(
        "--graph",
        action="store_true",
        help="also fly one cycle per controller through the node graph (scripts/full_cycle.sh) "
        "and analyse the bags (scripts/reproduce_paper.sh sets it)",
    )
    ap.add_argument("--no-graph", action="store_true", help="do not (overrides --graph)")
    ap.add_argument(
        "--full-cycle",
        type=Path,
        help="scripts/full_cycle.sh to use for --graph (default: the one of the source tree)",
    )
    args = ap.parse_args(argv)
    graph_script = None
    if args.graph and not args.no_graph:
        graph_script = args.full_cycle or find_full_cycle()
        if graph_script is None or not Path(graph_script).is_file():
            ap.error(f"--graph: no scripts/full_cycle.sh (got {graph_script}); pass --full-cycle")
    if args.jobs < 1:
        ap.error(f"--jobs must be >= 1, got {args.jobs}")
    t0 = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[reproduce] {msg}", file=sys.stderr, flush=True)

    plan = QUICK if args.quick else FULL
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    tasks = make_tasks(plan)
    log(f"{'quick' if args.quick else 'full'} mode: {len(tasks)} runs on {args.jobs} processes")
    results = run_tasks(tasks, args.jobs, log, args.scheduler)
    errors = {k: r["error"] for k, r in results.items() if "error" in r}
    if errors:
        for k, e in errors.items():
            log(f"error in {k}:\n{e}")
        log(f"{len(errors)} run(s) failed; no claims written")
        return 1
    graph = fly_graph(out, Path(graph_script), results, log) if graph_script else {}
    claims, files = write_outputs(out, results, plan)
    missing = set(CLAIM_IDS) - {c["id"] for c in claims}
    if missing:
        raise RuntimeError(f"claims not computed: {sorted(missing)}")
    analysed = {c: g for c, g in graph.items() if "run" in g}
    if len(analysed) == len(CONTROLLERS):
        claims += graph_claims(analysed, {k: r for k, r in results.items() if k[0] == "vmax"})
    meta = {
        "mode": "quick" if args.quick else "full",
        "plan": plan.__dict__,
        "turbulence_intensity": TURBULENCE_INTENSITY,
        "files": files,
        "runs": len(tasks),
        "jobs": args.jobs,
        "wall_time_s": time.perf_counter() - t0,
        "run_wall_time_s": {" ".join(map(str, k)): r["wall"] for k, r in results.items()},
        "graph": {
            c: {k: v for k, v in g.items() if k not in ("run", "series", "cycles")}
            for c, g in graph.items()
        },
    }
    (out / "claims.json").write_text(json.dumps(_json_safe(claims), indent=2) + "\n")
    (out / "run_info.json").write_text(json.dumps(_json_safe(meta), indent=2) + "\n")
    from kite_gu.analysis.claims_report import write_claims_report

    first = {c: (results[("scenario", c)]["cycles"] or [None])[0] for c in CONTROLLERS}
    report_path = write_claims_report(out, claims, files, meta, graph or None, first)
    print(format_claims(claims))
    print(
        f"outputs in {out}: {report_path.name}, claims.json, run_info.json and {len(files)} "
        "CSV/PNG files"
        + (f"; node-graph runs in graph_*/ ({len(analysed)} analysed)" if graph else "")
    )
    print(f"total wall time {time.perf_counter() - t0:.1f} s")
    return 0 if len(analysed) == len(graph) else 1


if __name__ == "__main__":
    sys.exit(main())
