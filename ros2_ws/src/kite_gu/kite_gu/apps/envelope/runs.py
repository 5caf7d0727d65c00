"""Flying the cells: one cell in a worker process (:func:`fly_cell`), all of them in parallel
with progress (:func:`run_cells`)."""

from __future__ import annotations

import functools
import math
import time
import traceback
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

from kite_gu.core.errors import ConfigError

from .grid import Cell, Setup, cell_cost, cell_duration, cell_scenario
from .judge import _METRIC_COLUMNS, TARGETS, Limits, evaluate


def fly_cell(cell: Cell, setup: Setup) -> dict[str, Any]:
    """Fly one cell (in a worker process) and judge it; exceptions come back as ``error``."""
    from kite_gu.core import runner
    from kite_gu.core.ground_view import ground_view
    from kite_gu.core.reel_limit import reel_in_table

    t0 = time.perf_counter()
    row: dict[str, Any] = {**asdict(cell), "seed": cell.seed}
    try:
        sc = cell_scenario(cell, setup)
        params = sc.params
        row["veer"] = params.wind.veer
        try:
            res = runner.run(params, duration=setup.duration or cell_duration(params))
        except ConfigError as exc:  # the design refused the point
            row.update(_refused(cell, str(exc)))
        else:
            table = reel_in_table(ground_view(params))
            row.update(evaluate(res.series, res.cycles, Limits.of(params), table, res.ended))
    except Exception:  # reported by the parent, which then exits non-zero
        row["error"] = traceback.format_exc()
    row["wall_s"] = time.perf_counter() - t0
    return row


def _refused(cell: Cell, why: str) -> dict[str, Any]:
    out: dict[str, Any] = {k: math.nan for k in _METRIC_COLUMNS}
    out.update({f"pass_{k}": False for k in TARGETS})
    out.update(ended="refused", complete=False, t_end=0.0)
    out["pass"] = False
    out["reasons"] = {k: f"refused at start: {why}" for k in TARGETS}
    out["reason"] = f"refused at start: {why}"
    return out


# --------------------------------------------------------------------------------- running
def run_cells(
    cells: list[Cell],
    setup: Setup,
    jobs: int,
    log: Callable[[str], None] | None = None,
    scheduler: str | None = None,
) -> list[dict]:
    """Fly ``cells`` on ``jobs`` processes (in this one if 1) with a progress bar and the time
    left on stderr; rows in the order of ``cells``."""
    from kite_gu.analysis.progress import Progress, run_parallel

    costs = [cell_cost(c, setup) for c in cells]
    bar = Progress(sum(costs) or 1.0, len(cells), prefix="[envelope] ")
    rows: dict[int, dict] = {}

    def done(i: int, row: dict) -> None:
        rows[i] = row
        status = "ERROR" if "error" in row else ("pass" if row.get("pass") else "fail")
        bar.advance(costs[i], f"{cells[i].label()}: {status}, {row['wall_s']:.1f} s")
        if "error" in row and log:
            log(f"{cells[i].label()}: {row['error']}")

    order = sorted(range(len(cells)), key=lambda i: -costs[i])  # longest first
    run_parallel(
        functools.partial(fly_cell, setup=setup),
        [cells[i] for i in order],
        jobs,
        lambda k, row: done(order[k], row),
        bar,
        scheduler=scheduler,
    )
    return [rows[i] for i in range(len(cells))]
