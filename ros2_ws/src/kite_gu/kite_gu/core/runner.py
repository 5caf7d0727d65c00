"""In-process closed loop: simulator, estimator, supervisor with controllers, and reeling.

The same parameters and the same core objects the ROS nodes use, stepped in one process at the
control rate (``control.rate``, 100 Hz by default): each period the simulator advances with the
commands computed in the previous period (as over a real network, one period of delay), the
estimator fuses the new samples, the supervisor computes the steering and the reeling law the
torque. Returns the time series and the per-cycle metrics (:mod:`kite_gu.core.metrics`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import control as ctl
from .errors import SimulationEnded
from .estimator import Estimator
from .faults import FaultInjector
from .ground_view import ground_view
from .metrics import CycleMetrics, cycle_metrics
from .params import InitialState, SystemParams
from .records import builder
from .reeling import Reeling
from .schedule import Schedule
from .simulator import Commands, Simulator

PHASE_CODE = {name: i for i, name in enumerate(ctl.PHASES)}
_make_commands = builder(Commands)  # Commands(delta_ref, motor_torque), faster (see records)

SERIES = (
    ("t", "s", "time"),
    ("phase", "-", "phase code: index into control.PHASES"),
    ("theta", "rad", "true elevation"),
    ("phi", "rad", "true azimuth"),
    ("r", "m", "true line length (wing distance)"),
    ("reel_speed", "m/s", "true reel-out speed of the main drum"),
    ("force", "N", "true line force at the wing"),
    ("motor_torque", "N m", "applied main motor torque (after limits; > 0 pulls in)"),
    ("power", "W", "mechanical power at the drum T_m l_dot / r_d (> 0 generated)"),
    ("delta", "m", "true steering delta"),
    ("delta_ref", "m", "steering reference"),
    ("torque_cmd", "N m", "torque reference"),
    ("theta_est", "rad", "estimated elevation"),
    ("phi_est", "rad", "estimated azimuth"),
    ("theta_dot_est", "rad/s", "estimated elevation rate"),
    ("gamma", "rad", "estimated velocity angle (eqn:Gamma)"),
    ("gamma_r", "rad", "estimated regularized velocity angle (eqn:Gamma_reg)"),
    ("gamma_ref", "rad", "reference of the active velocity angle loop (NaN if none)"),
    ("phi_w_est", "rad", "estimated wind direction"),
    ("phi_w", "rad", "true wind direction at the wing"),
    ("wind_speed", "m/s", "true horizontal wind speed at the wing"),
    ("wind_speed_est", "m/s", "estimated wind speed at the wing (anemometer)"),
    ("apparent_wind", "m/s", "true apparent wind speed"),
    ("theta_ref", "rad", "elevation reference"),
    ("r_dot", "m/s", "true rate of the wing distance r (> 0 reeling out)"),
    (
        "wind_radial",
        "m/s",
        "true wind at the wing along the line, W^r = W . e_r (eqn:CWTFmodel)",
    ),
    ("tangential_speed", "m/s", "true wing speed across the line r hypot(th_dot, cos(th) ph_dot)"),
    ("c_l", "-", "true lift coefficient C_L"),
    ("e_eq", "-", "true equivalent efficiency E_eq = C_L / C_D,eq"),
    ("reel_in_speed", "m/s", "retraction reel-in speed scheduled by the supervisor (> 0)"),
    ("speed_ref", "m/s", "reeling speed reference (NaN in traction's torque law)"),
    ("line_force_est", "N", "estimated (low-passed) line force"),
    ("wind_speed_wing_est", "m/s", "estimated wind speed at the wing (wind_speed_source)"),
    ("feedforward", "m", "steering feed-forward of the retraction law"),
    ("integral", "m", "integral term of the elevation law"),
)


@dataclass
class RunResult:
    """Time series (one sample per control period), per-cycle metrics and how the run ended."""

    params: SystemParams
    series: dict[str, np.ndarray]
    cycles: list[CycleMetrics]
    ended: str
    """'cycles' (all cycles flown), 'duration' (time limit) or the simulator's end reason"""
    t_end: float
    design: ctl.ElevationDesign
    info: dict = field(default_factory=dict)

    @property
    def crashed(self) -> bool:
        return self.ended not in ("cycles", "duration")

    def phase_names(self) -> np.ndarray:
        return np.asarray(ctl.PHASES, dtype=object)[self.series["phase"].astype(int)]


def run(
    params: SystemParams | None = None,
    duration: float = 600.0,
    seed: int | None = None,
    design: ctl.ElevationDesign | None = None,
    stop_when_done: bool = True,
    initial: InitialState | None = None,
    phase: str = ctl.TRACTION,
    schedule: Schedule | None = None,
) -> RunResult:
    """Fly power cycles until ``control.supervisor.cycles`` are done, ``duration`` [s] has
    passed or the simulation ends (crash, ...).

    ``schedule``: the ground unit's settings per estimated wind (kite_gu.core.schedule), read
    by the supervisor at the start of each traction phase.

    ``initial`` replaces ``sim.initial`` and ``phase`` is the supervisor's first phase (for
    example ``"retraction"`` to start at the border with the line reeling in; the wing is then on
    the left side)."""
    params = params or SystemParams()
    if not (duration > 0.0 and math.isfinite(duration)):
        raise ValueError(f"duration must be a positive number of seconds, got {duration!r}")
    dt = 1.0 / params.control.rate
    n_max = int(math.ceil(duration / dt - 1e-9))
    sim = Simulator(params, seed=seed)
    # injected faults (sim.faults, docs/faults.md), as sim_node applies them
    inj = FaultInjector(params.sim.faults, params.actuator.delta_max) if params.sim.faults else None
    t_now = 0.0
    # no oracle: the ground unit's objects see the parameters without the simulated world
    gv = ground_view(params)
    est = Estimator(gv.estimator)
    if initial is not None:
        sim.reset(initial)
    sup = ctl.Supervisor(gv, design, schedule=schedule)
    if phase not in ctl.PHASES:
        raise ValueError(f"phase must be one of {ctl.PHASES}, got {phase!r}")
    sup.reset(phase)
    reel = Reeling(gv)
    r_d = params.main_drum.radius

    names = [s[0] for s in SERIES]
    rows: list[tuple] = []
    col = {n: i for i, n in enumerate(names)}

    cmd = Commands(0.0, reel.rp.torque_min)
    speed = force = math.nan
    ended = "duration"
    done_code = PHASE_CODE[ctl.DONE]
    pc = PHASE_CODE
    # Bound once: this loop runs at the control rate.
    sim_step, est_update, sup_update, reel_update = sim.step, est.update, sup.update, reel.update
    append = rows.append
    traction = ctl.TRACTION
    cos, sin, atan2, hypot = math.cos, math.sin, math.atan2, math.hypot
    for _ in range(n_max):
        if inj is not None:
            cmd = _make_commands(*inj.commands(t_now, cmd.delta_ref, cmd.motor_torque))
        try:
            tr, meas = sim_step(cmd, dt)
        except SimulationEnded as exc:
            ended = exc.reason
            break
        if inj is not None:
            meas = inj.measurements(meas)
            t_now = tr.t
        t = tr.t
        if meas.drums is not None:
            speed = meas.drums.speeds[0]
        if meas.load_cell is not None:
            force = meas.load_cell.force
        e = est_update(t, meas, sup.phase == traction)
        out = sup_update(t, e)
        ro = reel_update(
            t, out.phase, speed, force, out.reel_in_scale, out.reel_in_speed, out.reel_out_factor
        )
        cmd = _make_commands(out.delta_ref, ro.torque)
        w = tr.wind_at_kite
        th, ph = tr.theta, tr.phi
        ct, st = cos(th), sin(th)
        code = pc[out.phase]
        append(
            (
                t,
                code,
                th,
                ph,
                tr.r,
                tr.reel_speed,
                tr.line_force,
                tr.motor_torque,
                tr.motor_torque * tr.reel_speed / r_d,
                tr.delta,
                out.delta_ref,
                ro.torque,
                e.theta,
                e.phi,
                e.theta_dot,
                e.gamma,
                e.gamma_r,
                out.gamma_ref,
                e.phi_w,
                atan2(w[1], w[0]),
                hypot(w[0], w[1]),
                e.wind_speed_anemometer,
                tr.apparent_wind,
                out.theta_ref,
                tr.r_dot,
                (w[0] * cos(ph) + w[1] * sin(ph)) * ct + w[2] * st,
                tr.r * hypot(tr.theta_dot, ct * tr.phi_dot),
                tr.c_l,
                tr.c_l / tr.c_d_eq if tr.c_d_eq > 0.0 else math.nan,
                out.reel_in_speed,
                ro.speed_ref if ro.mode != "optimal" else math.nan,
                e.line_force,
                e.wind_speed,
                out.feedforward,
                out.side * out.integral,
            )
        )
        if stop_when_done and code == done_code:
            ended = "cycles"
            break
    k = len(rows)  # a failing step records nothing: the rows end at the last valid state
    data = np.array(rows, dtype=np.float64).reshape(k, len(names))
    series = {n: data[:, i].copy() for n, i in col.items()}
    phases = np.asarray(ctl.PHASES, dtype=object)[series["phase"].astype(int)] if k else []
    cycles = cycle_metrics(
        series["t"],
        np.asarray(phases),
        series["theta"],
        series["phi"],
        series["r"],
        series["force"],
        series["power"],
        series["theta_ref"],
        series["phi_w"],
        reel_in_speed=series["reel_in_speed"],
        reel_speed=series["reel_speed"],
    )
    t_end = float(series["t"][-1]) if k else 0.0
    info = {} if schedule is None else {"schedule_log": list(sup.schedule_log)}
    return RunResult(params, series, cycles, ended, t_end, sup.design, info)
