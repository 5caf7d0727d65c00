"""The simulation run: integration step, seed, end conditions, sim_node's timing, the initial
state and the injected faults.
"""

from __future__ import annotations

import math

from .faults import FaultSpec
from .plant import InitialState
from .schema import choice, param, record, seq, sub


@record
class SimParams:
    step: float = param(
        0.002,
        "s",
        "fixed integration step (RK4)",
        1e-5,
        0.05,
        source="chosen: |lambda| h < 0.4 for the fastest modes (docs/model.md)",
    )
    seed: int = param(0, "-", "seed of turbulence and sensor noise", 0, 2**32 - 1)
    min_tether_length: float = param(2.0, "m", "the run ends below this line length", 0.1)
    max_elevation: float = param(
        1.50,
        "rad",
        "the run ends above this elevation (the spherical coordinates are singular at the zenith)",
        0.5,
        math.pi / 2,
        hi_open=True,
    )
    mode: str = choice(
        "lockstep",
        ("lockstep", "realtime"),
        "sim_node time: lockstep (wait for the commands of each step) or real time",
    )
    lockstep_deadline: float = param(
        1.0,
        "s",
        "wall-clock wait for the commands of a step before going on with the last ones",
        0.0,
        lo_open=True,
        source="chosen: far above the 0.3 ms round trip, below a stuck node's patience",
    )
    realtime_factor: float = param(
        1.0, "-", "real-time mode: sim seconds per wall second", 0.01, 100.0
    )
    viewer_rate: float = param(
        0.0,
        "Hz",
        "sim_node: rate of the viewer topics /sim/kite_odom and /sim/wind (0: every step); they "
        "go out every round(control.rate / viewer_rate)-th step (at most every step), "
        "/sim/state stays at every step",
        0.0,
        source="chosen: every step, as the analysis has always had them; 10-20 Hz is plenty "
        "for a viewer and saves two of the graph's thirteen messages per step "
        "(docs/benchmarks.md)",
    )
    startup_timeout: float = param(
        20.0,
        "s",
        "sim_node waits this long (wall) for its command publishers before starting anyway",
        0.0,
        source="discovery can take about 3 s (docs/interfaces.md)",
    )
    startup_subscribers: int = param(
        0,
        "-",
        "sim_node waits (up to startup_timeout) until /gu/drums has this many subscribers "
        "(e.g. estimator, reeling and recorder) and, if > 0, every topic it publishes has one, "
        "so nothing is lost at the start",
        0,
    )
    startup_clock_subscribers: int = param(
        0,
        "-",
        "sim_node also waits (up to startup_timeout) until /clock has this many matched "
        "subscribers (the launcher's monitor, the recorder, the controller), so whatever "
        "acts on sim time (a process fault at t) sees the run from its first step",
        0,
        source="chosen: a short lockstep run can end before a participant created just before "
        "it has discovered the simulator (discovery takes up to about 3 s)",
    )
    duration: float = param(
        0.0, "s", "sim time after which sim_node stops stepping (0: no limit)", 0.0
    )
    command_source_timeout: float = param(
        1.0,
        "s",
        "sim_node follows one command source (header.frame_id) per command topic; another "
        "source takes over only after the current one was silent this long (wall)",
        0.0,
        lo_open=True,
        source="chosen: as sim.lockstep_deadline; a restarted controller takes over, a second "
        "publisher beside a live one is ignored",
    )
    initial: InitialState = sub(InitialState)
    faults: tuple[FaultSpec, ...] = seq(FaultSpec, "injected sensor and actuator faults")
