"""The operating envelope, measured: power cycles flown in-process over a grid of winds,
directions, retraction sides, turbulence and reel-in speeds with both retraction controllers;
each cell judged against the targets and, where it fails, given a physical reason in numbers.

Grid (each axis can be restricted, e.g. ``--wind-speeds 3,5``):

- ``W0`` {3, 3.5, 4, 4.6, 5, 6, 8, 10} m/s at the 5 m anemometer (``--wind-speed``),
- both retraction controllers (``--retraction``),
- ``phi_W`` {-0.5, 0, +0.5} rad (``--wind-direction``: the launch starts downwind),
- both sides, left and right (``--side``),
- turbulence {0, 0.1} (``--turbulence``),
- requested reel-in {1.5, 2.5, 3.5} m/s (``--reel-in-speed``; the supervisor may fly slower),

all with shear (``--shear 0.14``: the 1/7 power law over open land, ``W0`` at the anemometer) and
a direction error between the anemometer and the wing: ``--veer`` is chosen so that the wind at
``--veer-height`` (110 m, about where the retraction flies) is ``--direction-error`` (0.3 rad)
off the anemometer's, ``veer = s 0.3 / (110 m - wind.reference_height)``. The sign ``s``
alternates like a chessboard over the grid: ``s = +1`` when the sum of the cell's indices along
``W0``, ``phi_W``, side, turbulence and reel-in is even, else ``-1`` (both controllers fly the
same ``s``). So every side and every direction meets both signs (with the full grid 24 cells of
each per controller), and so does every ``W0``. Each cell flies ``--cycles`` (2) cycles from a
seed that is a hash of the cell's axes (the same for both controllers), with the parameters of
:func:`kite_gu.scenario.build` (the options of ``scripts/run.sh``; ``--params``/``--set`` as
there), through :func:`kite_gu.core.runner.run`.

Targets (cycle 1; the minimum elevation also over cycle 2's traction, the relaunch from the
border, which must fly to its end): the cycle completes, net energy > 0, mean retraction force
at most 0.5 of the traction's (``force_ratio``), minimum elevation >= 0.25 rad, mean
``|theta - theta_ref|`` in retraction <= 0.06 rad (elevation controller) or 0.10 rad (velocity
angle). Also reported: ``retraction_cost_share``, mean power, the reel-in speed flown and
scheduled. A failing target gets a reason computed from the run's series and the nominal
reel-in table (:func:`kite_gu.core.reel_limit.reel_in_table`); the true wind at the wing
(series ``wind_speed``) enters the report only, never the controllers.

Outputs in ``--out``: ``envelope.csv`` (one row per cell), ``heat_<metric>.png`` (rows ``W0``,
a panel per controller and reel-in speed, columns ``phi_W`` x side x turbulence; failing cells
crossed), ``envelope.md`` and ``envelope.json`` (with the sweep's wall time). Progress and the
time left go to stderr.

    python -m kite_gu.apps.envelope --out DIR [--quick] [--jobs N] [--wind-speeds 3,5] ...

Exit code 0 when every cell ran (whether or not it passes: the results are the product), 1 when
a cell could not be run, 2 on a bad option.

The package, along its seams (every name is importable from ``kite_gu.apps.envelope``):
:mod:`.grid` (the axes, the cells and their parameters), :mod:`.judge` (the targets and
:func:`evaluate`), :mod:`.runs` (:func:`fly_cell`, :func:`run_cells`), :mod:`.outputs` (CSV,
heat maps, Markdown, JSON) and :mod:`.cli` (:func:`main`).
"""

from .cli import _controller, _finite, _list, main, parser
from .grid import (
    AXES,
    CONTROLLERS,
    CYCLES,
    DIRECTION_ERROR,
    DIRECTIONS,
    QUICK,
    REEL_IN_SPEEDS,
    SHEAR,
    SIDES,
    TURBULENCES,
    VEER_HEIGHT,
    WIND_SPEEDS,
    Cell,
    Setup,
    cell_cost,
    cell_duration,
    cell_scenario,
    make_cells,
    quick_cells,
    veer,
)
from .judge import (
    _METRIC_COLUMNS,
    CAP_LEVEL,
    CAP_SHARE,
    FORCE_RATIO_MAX,
    MIN_ELEVATION,
    TARGET_TEXT,
    TARGETS,
    TRACKING_MAX,
    Limits,
    ReelInLimit,
    _fmt,
    _nanmean,
    _phase_names,
    evaluate,
)
from .outputs import (
    CSV_COLUMNS,
    HEAT_MAPS,
    _cell_text,
    _values,
    heat_maps,
    summary,
    write_csv,
    write_markdown,
    write_outputs,
)
from .runs import _refused, fly_cell, run_cells

__all__ = [
    "_cell_text",
    "_controller",
    "_finite",
    "_fmt",
    "_list",
    "_METRIC_COLUMNS",
    "_nanmean",
    "_phase_names",
    "_refused",
    "_values",
    "AXES",
    "CAP_LEVEL",
    "CAP_SHARE",
    "Cell",
    "cell_cost",
    "cell_duration",
    "cell_scenario",
    "CONTROLLERS",
    "CSV_COLUMNS",
    "CYCLES",
    "DIRECTION_ERROR",
    "DIRECTIONS",
    "evaluate",
    "fly_cell",
    "FORCE_RATIO_MAX",
    "HEAT_MAPS",
    "heat_maps",
    "Limits",
    "main",
    "make_cells",
    "MIN_ELEVATION",
    "parser",
    "QUICK",
    "quick_cells",
    "REEL_IN_SPEEDS",
    "ReelInLimit",
    "run_cells",
    "Setup",
    "SHEAR",
    "SIDES",
    "summary",
    "TARGET_TEXT",
    "TARGETS",
    "TRACKING_MAX",
    "TURBULENCES",
    "veer",
    "VEER_HEIGHT",
    "WIND_SPEEDS",
    "write_csv",
    "write_markdown",
    "write_outputs",
]
