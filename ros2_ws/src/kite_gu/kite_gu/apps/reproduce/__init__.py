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

The package, along its seams (every name is importable from ``kite_gu.apps.reproduce``):

- :mod:`.paper`: the paper's values, the criteria, the variants flown, the claim ids;
- :mod:`.plan`: what to run (:data:`QUICK`, :data:`FULL`), the tasks and their parameters;
- :mod:`.runs`: the runs in worker processes and their parallel execution;
- the claim families: :mod:`.claims_common` (the claim entry and shared measures),
  :mod:`.claims_scenario` (1), :mod:`.claims_sweeps` (2), :mod:`.claims_force_model` (3),
  :mod:`.claims_robustness` (4, 5), :mod:`.claims_stability` (6), :mod:`.claims_angles` (7),
  :mod:`.claims_experiments` (8);
- :mod:`.outputs` (claims computed and written: CSV, JSON) and :mod:`.plots` (the figures);
- :mod:`.graph_runs`: the runs through the node graph (``scripts/full_cycle.sh``) and their
  analysis;
- :mod:`.cli`: :func:`main`.
"""

from .claims_angles import (
    c_scale_claims,
    c_scale_rows,
    circular_spread,
    gamma_r_claims,
    gamma_r_stats,
    roll_claims,
    roll_stats,
)
from .claims_common import _fmt, _phase_mask, _wrap, border_excursion, claim, reel_in_forces
from .claims_experiments import experiment_claims
from .claims_force_model import loyd_claims, loyd_fit
from .claims_robustness import _refused, bad_input_claims, turbulence_claims, turbulence_rows
from .claims_scenario import scenario_claims
from .claims_stability import (
    LQ_MODEL_LENGTHS,
    _certificate_summary,
    certificate_claims,
    lq_claims,
    lq_model_points,
    lq_table_gains,
)
from .claims_sweeps import sweep_claims, sweep_rows
from .cli import main
from .graph_runs import (
    GRAPH_CYCLES,
    GRAPH_FIGURES,
    fly_graph,
    graph_claims,
    graph_result,
    run_graph,
)
from .outputs import (
    CYCLE_COLUMNS,
    _cell,
    format_claims,
    write_csv,
    write_force_model,
    write_outputs,
    write_series_csv,
)
from .paper import (
    BORDER_OFFSET_LIMIT,
    C_SCALE_BAND,
    CLAIM_IDS,
    CONTROLLER_LABEL,
    CONTROLLERS,
    EXPERIMENTS,
    FAST_SPEED_RATIO,
    FIT_TOLERANCE,
    FORCE_DROP_MAX,
    FORCE_DROP_MIN,
    FORCE_RATIO_LIMIT,
    GAMMA_MEDIAN_LIMIT,
    GAMMA_P95_LIMIT,
    HELD_OUT_TOLERANCE,
    LQ_TOLERANCE,
    PAPER_C_L,
    PAPER_C_SCALES,
    PAPER_E_EQ,
    PAPER_FIT_TOLERANCE,
    PAPER_K_C,
    PAPER_K_SF,
    PAPER_LAW,
    PAPER_LAW_OVERRIDES,
    PAPER_LQ_POINT,
    PAPER_REEL_IN_SPEED,
    PAPER_ROLL_MAX,
    PAPER_SWITCH_TO_RETRACTION,
    PAPER_SWITCH_TO_TRACTION,
    PAPER_WIND_SPEED,
    R_CHECK,
    STATIC_SPEED_RATIO,
    THETA_REF_CHECK,
    TIMING_TOLERANCE,
    TRACKING_LIMIT,
    TURBULENCE_INTENSITY,
    VARIANTS,
)
from .plan import (
    FULL,
    QUICK,
    Plan,
    Task,
    _run_overrides,
    build_params,
    experiment_file,
    make_tasks,
    run_duration,
    scenario_dir,
)
from .plots import plot_loyd, plot_phi_theta, plot_sweep
from .runs import certificate_task, execute, fly, run_tasks

__all__ = [
    "_cell",
    "_certificate_summary",
    "_fmt",
    "_phase_mask",
    "_refused",
    "_run_overrides",
    "_wrap",
    "bad_input_claims",
    "border_excursion",
    "BORDER_OFFSET_LIMIT",
    "build_params",
    "C_SCALE_BAND",
    "c_scale_claims",
    "c_scale_rows",
    "certificate_claims",
    "certificate_task",
    "circular_spread",
    "claim",
    "CLAIM_IDS",
    "CONTROLLER_LABEL",
    "CONTROLLERS",
    "CYCLE_COLUMNS",
    "execute",
    "experiment_claims",
    "experiment_file",
    "EXPERIMENTS",
    "FAST_SPEED_RATIO",
    "FIT_TOLERANCE",
    "fly",
    "fly_graph",
    "FORCE_DROP_MAX",
    "FORCE_DROP_MIN",
    "FORCE_RATIO_LIMIT",
    "format_claims",
    "FULL",
    "GAMMA_MEDIAN_LIMIT",
    "GAMMA_P95_LIMIT",
    "gamma_r_claims",
    "gamma_r_stats",
    "graph_claims",
    "GRAPH_CYCLES",
    "GRAPH_FIGURES",
    "graph_result",
    "HELD_OUT_TOLERANCE",
    "loyd_claims",
    "loyd_fit",
    "lq_claims",
    "LQ_MODEL_LENGTHS",
    "lq_model_points",
    "lq_table_gains",
    "LQ_TOLERANCE",
    "main",
    "make_tasks",
    "PAPER_C_L",
    "PAPER_C_SCALES",
    "PAPER_E_EQ",
    "PAPER_FIT_TOLERANCE",
    "PAPER_K_C",
    "PAPER_K_SF",
    "PAPER_LAW",
    "PAPER_LAW_OVERRIDES",
    "PAPER_LQ_POINT",
    "PAPER_REEL_IN_SPEED",
    "PAPER_ROLL_MAX",
    "PAPER_SWITCH_TO_RETRACTION",
    "PAPER_SWITCH_TO_TRACTION",
    "PAPER_WIND_SPEED",
    "Plan",
    "plot_loyd",
    "plot_phi_theta",
    "plot_sweep",
    "QUICK",
    "R_CHECK",
    "reel_in_forces",
    "roll_claims",
    "roll_stats",
    "run_duration",
    "run_graph",
    "run_tasks",
    "scenario_claims",
    "scenario_dir",
    "STATIC_SPEED_RATIO",
    "sweep_claims",
    "sweep_rows",
    "Task",
    "THETA_REF_CHECK",
    "TIMING_TOLERANCE",
    "TRACKING_LIMIT",
    "turbulence_claims",
    "TURBULENCE_INTENSITY",
    "turbulence_rows",
    "VARIANTS",
    "write_csv",
    "write_force_model",
    "write_outputs",
    "write_series_csv",
]
