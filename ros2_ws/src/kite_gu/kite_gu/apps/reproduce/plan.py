"""Run planning: what to run (:class:`Plan`, the quick and the full one), the tasks of a plan
(:func:`make_tasks`) and the parameters of each run (:func:`build_params`)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kite_gu import scenario
from kite_gu.core.params import SystemParams, load_params, replace_path

from .paper import (
    CONTROLLERS,
    EXPERIMENTS,
    PAPER_C_SCALES,
    PAPER_K_C,
    PAPER_LAW,
    PAPER_LAW_OVERRIDES,
    PAPER_WIND_SPEED,
    TURBULENCE_INTENSITY,
    VARIANTS,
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
