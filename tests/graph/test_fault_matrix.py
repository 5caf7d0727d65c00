"""Every single fault of docs/faults.md, in the paper's scenario (W0 = 5 m/s at the wing,
reel-in 2.5 m/s, 150 -> 50 m), in traction and in retraction, with each retraction controller:
the in-process loop (the same FaultInjector as sim_node) completes its cycle without a crash.
The process faults (kill/stop) need the graph: tests/graph/test_faults_graph.py."""

from __future__ import annotations

import dataclasses
import os

import pytest

from kite_gu.core.faults import with_faults
from kite_gu.core.params import SystemParams
from kite_gu.core.runner import run

pytestmark = pytest.mark.slow

#: The sensor, wind and actuator faults of the table in docs/faults.md ({T}: start time).
TABLE = (
    "dropout:line_angles@{T}+1",
    "dropout:drums@{T}+3",
    "dropout:load_cell@{T}+5",
    "dropout:anemometer@{T}+10",
    "nan:line_angles@{T}+1",
    "nan:drums@{T}+1",
    "inf:load_cell@{T}+1",
    "nan:anemometer@{T}+5",
    "stuck:line_angles@{T}+1",
    "stuck:drums@{T}+2",
    "stuck:anemometer@{T}+20",
    "spike:line_angles.elevation@{T}=0.5",
    "spike:line_angles.azimuth@{T}=0.5",
    "spike:drums.speed@{T}=5",
    "spike:load_cell@{T}=2000",
    "bias:line_angles.elevation@{T}=0.05",
    "bias:line_angles.azimuth@{T}=0.05",
    "bias:anemometer.direction@{T}=0.3",
    "gust@{T}+5=0.5",
    "wind_shift@{T}=0.5",
    "wind_shift@{T}=-0.5",
    "stuck:steering@{T}+2",
    "saturate:steering@{T}+1=1",
    "saturate:steering@{T}+1=-1",
    "limit:main_drum@{T}+10=100",
)
#: Start times: mid-traction (40 s) and mid-retraction (120 s) of the first cycle.
TIMES = (40.0, 120.0)


def _params(controller: str, spec: str) -> SystemParams:
    p, procs = with_faults(SystemParams(), [spec])
    assert not procs
    c = p.control
    return dataclasses.replace(
        p,
        control=dataclasses.replace(
            c,
            supervisor=dataclasses.replace(c.supervisor, cycles=1),
            retraction=dataclasses.replace(c.retraction, controller=controller),
        ),
    )


def _cases() -> list[tuple[str, str, float]]:
    """Every fault in traction and in retraction; with KITE_FULL_MATRIX=1 with each controller
    at both times (100 runs), else each fault at both times, the controller alternating (50
    runs, each fault and each time still met by both controllers across the table)."""
    ctrls = ("elevation", "velocity_angle")
    if os.environ.get("KITE_FULL_MATRIX"):
        return [(c, s, t) for c in ctrls for s in TABLE for t in TIMES]
    return [(ctrls[(i + j) % 2], s, t) for i, s in enumerate(TABLE) for j, t in enumerate(TIMES)]


@pytest.mark.parametrize("controller, spec, t_fault", _cases())
def test_single_fault_does_not_crash_the_wing(controller, spec, t_fault):
    text = spec.format(T=f"{t_fault:g}")
    r = run(_params(controller, text), duration=400.0, seed=1)
    assert r.ended == "cycles", f"{text}: {r.ended} at t = {r.t_end:.1f} s"
    c = r.cycles[0]
    assert c.complete and c.min_elevation > 0.05, (text, c)


def test_the_matrix_can_fail():
    """Without its designed reactions the wing does crash: a line-angle dropout of 3 s at
    t = 20 s in traction (beyond the 1 s of the table) ends on the ground."""
    r = run(_params("elevation", "dropout:line_angles@20+3"), duration=400.0, seed=1)
    assert r.ended.startswith("crash"), r.ended
